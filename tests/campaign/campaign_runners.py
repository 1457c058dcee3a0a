"""Runners that fail on purpose, importable by the workers (their folder is on their path)."""

from __future__ import annotations

import os

import rattle6d


def failing_runner(scenario, seed, nominal):
    """Raises in the info-aware runs of seed 1."""
    if seed == 1 and not nominal:
        raise RuntimeError("injected failure\nsecond line")
    return rattle6d.run(scenario, seed=seed, nominal=nominal)


def crashing_runner(scenario, seed, nominal):
    """Kills its worker process in the nominal run of seed 1 with gamma0 = 5."""
    if seed == 1 and nominal and scenario.local_planner.gamma.gamma0 == 5.0:
        os._exit(3)
    return rattle6d.run(scenario, seed=seed, nominal=nominal)
