"""Atomic writes for the figures and replays (:mod:`rattle6d.files`)."""

from rattle6d.exceptions import VizError
from rattle6d.files import write_atomic, write_text_atomic

__all__ = ["VizError", "write_atomic", "write_text_atomic"]
