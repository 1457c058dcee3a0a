"""Online inertial-parameter estimation (EKF), Fisher information and Cramér-Rao bound."""

from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.estimation.crlb import Efficiency, crlb, efficiency
from rattle6d.estimation.ekf import EkfCounters, Estimate, ParameterEkf, UpdateReport
from rattle6d.estimation.fisher import FisherModel, fisher_information, twist_of_states
from rattle6d.estimation.settings import EkfSettings, NoiseModel
from rattle6d.estimation.twist_model import TwistModel

__all__ = [
    "Efficiency",
    "EkfCounters",
    "EkfSettings",
    "Estimate",
    "FisherModel",
    "NoiseModel",
    "ParameterCoordinates",
    "ParameterEkf",
    "TwistModel",
    "UpdateReport",
    "crlb",
    "efficiency",
    "fisher_information",
    "twist_of_states",
]
