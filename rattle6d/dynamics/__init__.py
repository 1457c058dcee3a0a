"""Symbolic (CasADi) dynamics of the composite free-flyer."""

from rattle6d.dynamics.free_flyer import FreeFlyerDynamics
from rattle6d.dynamics.state import state_from_pin, state_to_pin

__all__ = ["FreeFlyerDynamics", "state_from_pin", "state_to_pin"]
