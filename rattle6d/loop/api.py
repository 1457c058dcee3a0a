"""The public entry point of the RATTLE loop: :func:`run`."""

from __future__ import annotations

from rattle6d.loop.result import RunResult, summarise
from rattle6d.scenario import Scenario


def run(
    scenario: Scenario, seed: int = 0, nominal: bool = False, progress=None, inject=None
) -> RunResult:
    """Run RATTLE end to end on a scenario.

    Args:
        scenario: A parsed scenario (:func:`rattle6d.load_scenario`).
        seed: Seed of the simulator noise and the global planner.
        nominal: ``True`` for the baseline: gamma = 0 everywhere.
        progress: Optional callback ``(time_s, planned_end_s, phase, estimate)`` per
            control step (:class:`rattle6d.cli.progress.RunProgress` draws a bar).
        inject: Test hook making a layer fail (see :func:`rattle6d.loop.rattle.run_loop`).

    Returns:
        The :class:`RunResult` (call ``.write(out_dir)`` for the files).
    """
    from rattle6d.loop.rattle import run_loop

    outcome = run_loop(scenario, seed=seed, nominal=nominal, progress=progress, inject=inject)
    return RunResult(
        outcome.status, summarise(outcome, scenario, seed, nominal), outcome, scenario, seed
    )
