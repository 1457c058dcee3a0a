"""Scenario layer: one TOML file -> a frozen Scenario holding each layer's own settings."""

from rattle6d.scenario.loader import load_scenario, parse_scenario, with_clutter_seed
from rattle6d.scenario.scenario import SECTIONS, Scenario

__all__ = ["SECTIONS", "Scenario", "load_scenario", "parse_scenario", "with_clutter_seed"]
