"""RunResult: the summary of a RATTLE run and its files (summary, log, figures, scene)."""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rattle6d.files import write_folder_atomic, write_json_atomic
from rattle6d.loop.precision import precision_targets, time_to_precision
from rattle6d.loop.trace import LoopOutcome
from rattle6d.scenario import Scenario


@dataclass
class RunResult:
    """One run's outcome.

    Attributes:
        status: ``"reached"``, ``"timeout"``, ``"collision"`` or ``"no_global_plan"``.
        summary: The ``summary.json`` content.
        outcome: Raw loop outcome (trace, counters, estimate, plans).
        scenario: The scenario that was run.
        seed: Seed of the run.
    """

    status: str
    summary: dict
    outcome: LoopOutcome
    scenario: Scenario
    seed: int

    @property
    def reached_goal(self) -> bool:
        """Whether the goal region was reached."""
        return self.status == "reached"

    def run_log(self):
        """The time series as a :class:`rattle6d.viz.RunLog`."""
        from rattle6d.viz import RunLog

        tr, o = self.outcome.trace, self.outcome
        plans = tr.local_plans
        n1 = max((len(p) for p in plans), default=1)
        local = np.full((len(plans), n1, 3), np.nan)
        for i, p in enumerate(plans):
            local[i, : len(p)] = p
        gp = tr.global_plans[-1] if tr.global_plans else np.zeros((0, 3))
        gplan = o.global_plan
        dense = gp
        if getattr(gplan, "solved", False):
            dim = gplan.dim
            pts = gplan.sample(0.25)[1][:, :dim]  # the curved edges, finely sampled
            dense = np.column_stack([pts, np.zeros((len(pts), 3 - dim))]) if dim == 2 else pts
        k = len(tr.t_s)
        nx, nu = o.robot.mode.nx, o.robot.mode.nu
        p = len(o.param_names)

        def arr(rows, width):
            return np.asarray(rows, dtype=float).reshape(k, width) if k else np.zeros((0, width))

        return RunLog(
            mode=o.robot.mode.name,
            scenario_name=self.scenario.name,
            param_names=o.param_names,
            t_s=np.asarray(tr.t_s, dtype=float),
            x_true=arr(tr.x_true, nx),
            x_meas=arr(tr.x_meas, nx),
            u_cmd=arr(tr.u_cmd, nu),
            theta_true=arr(tr.theta_true, p),
            theta_est=arr(tr.theta_est, p),
            theta_std=arr(tr.theta_std, p),
            global_plan_positions=dense,
            global_waypoints=gp,
            local_plans=local,
            local_plan_t0_s=np.asarray(tr.local_plan_t0_s, dtype=float),
            info_aware=bool(self.summary["info_aware"]),
            gamma=np.asarray(tr.gamma, dtype=float),
        )

    def write(self, out_dir: Path | str, figures: bool = True) -> Path:
        """Write summary.json, log.npz, estimates.png, trajectory.png and scene.html.

        The folder is replaced as a whole (:func:`rattle6d.files.write_folder_atomic`):
        after any interruption it holds either the earlier run or this one, complete.
        """
        from rattle6d.viz import build_scene_html, plot_estimates, plot_trajectory

        log = self.run_log()

        def fill(folder: Path) -> None:
            log.save_npz(folder / "log.npz")
            if figures:
                robot = self.outcome.robot
                plot_estimates(log, folder / "estimates.png")
                plot_trajectory(log, self.scenario, robot, folder / "trajectory.png")
                build_scene_html(log, self.scenario, robot, folder / "scene.html")
            write_json_atomic(folder / "summary.json", self.summary)

        return write_folder_atomic(out_dir, fill)


def summarise(outcome: LoopOutcome, scenario: Scenario, seed: int, nominal: bool) -> dict:
    """The ``summary.json`` object of a run (SI units, parameters keyed by name)."""
    tr, c = outcome.trace, outcome.counters
    est = outcome.estimate
    names = outcome.param_names
    values = dict(est.as_dict())
    theta_true = (
        dict(zip(names, map(float, tr.theta_true[-1]), strict=True)) if tr.theta_true else {}
    )
    u = np.asarray(tr.u_cmd, dtype=float)
    nlin = outcome.robot.mode.n_lin
    dt = 1.0 / scenario.controller.rate_hz
    fuel = float(np.sum(np.linalg.norm(u[:, :nlin], axis=1)) * dt) if len(u) else 0.0
    nees = est_nees(outcome)
    targets = precision_targets(theta_true, scenario.run.precision_fraction) if theta_true else {}
    reached = (
        time_to_precision(np.asarray(tr.t_s, dtype=float), np.asarray(tr.theta_std), names, targets)
        if targets
        else {}
    )
    t_all = max(reached.values()) if reached and None not in reached.values() else None
    return {
        "scenario": scenario.name,
        "scenario_file": str(Path(scenario.source).resolve()) if scenario.source else None,
        "overrides": list(scenario.overrides),
        "seed": seed,
        "status": outcome.status,
        "reached_goal": outcome.status == "reached",
        "time_to_goal_s": outcome.time_to_goal_s,
        "sim_time_s": outcome.sim_time_s,
        "fuel_Ns": fuel,
        "info_aware": not nominal,
        "theta_true": theta_true,
        "theta_est": {n: v[0] for n, v in values.items()},
        "theta_std": {n: v[1] for n, v in values.items()},
        "nees": nees,
        "crlb_efficiency": outcome.crlb_efficiency,
        "precision_target_std": targets,
        "time_to_precision_s": reached,
        # every parameter at its target (None while any is not), and the fuel spent by then
        "time_to_precision_all_s": t_all,
        "fuel_to_precision_Ns": (
            None if t_all is None else _fuel_until(tr.t_s, u[:, :nlin], dt, t_all)
        ),
        "min_clearance_m": float(np.min(tr.clearance_m)) if tr.clearance_m else None,
        "wall_time_s": outcome.wall_time_s,
        "setup_s": outcome.setup_s,
        "loop_s": outcome.loop_s,
        # simulated time per wall time of the closed loop (no setup, no post-processing) ...
        "real_time_factor": outcome.sim_time_s / max(outcome.loop_s, 1e-9),
        # ... and of the whole run, setup included
        "real_time_factor_with_setup": outcome.sim_time_s / max(outcome.wall_time_s, 1e-9),
        "local_plan_ms": _stats(c.local_plan_ms),
        "nmpc_ms": _stats(c.nmpc_ms),
        "fallbacks": {
            "local_plan": c.local_fallbacks,
            "local_plan_deadline": c.local_deadline_misses,
            "nmpc": c.nmpc_fallbacks,
            "nmpc_late": c.nmpc_late,
            "global_replans": c.global_replans,
            "global_replan_failures": c.global_failures,
            "rejected_measurements": c.rejected_measurements,
            "skipped_measurements": c.skipped_measurements,
            "payload_changes": c.payload_changes,
            "early_model_updates": c.early_model_updates,
            "implausible_estimates": c.implausible_estimates,
        },
        "localization": {
            "outages": c.sensor_outages,
            "hold_s": c.hold_s,
            "max_stale_s": c.max_stale_s,
        },
        "events": [{"time_s": t, "event": what} for t, what in c.events],
        "estimator_counters": _counters(est),
    }


def _fuel_until(t_s: list[float], force: np.ndarray, dt_s: float, until_s: float) -> float:
    """Integral of the force norm over the control steps that end by ``until_s`` [N s]."""
    done = np.asarray(t_s, dtype=float) <= until_s + 1e-9
    return float(np.sum(np.linalg.norm(force[done], axis=1)) * dt_s)


def est_nees(outcome: LoopOutcome) -> float | None:
    """NEES of the final estimate against the truth (None when not finite)."""
    return float(outcome.nees) if np.isfinite(outcome.nees) else None


def _counters(est) -> dict:
    c = est.counters
    return {k: int(v) for k, v in vars(c).items() if isinstance(v, int | np.integer)}


def _stats(values: list[float]) -> dict:
    if not values:
        return {"median": None, "p95": None, "max": None, "n": 0}
    a = np.asarray(values, dtype=float)
    return {
        "median": float(np.median(a)),
        "p95": float(np.percentile(a, 95)),
        "max": float(a.max()),
        "n": len(a),
    }


def default_out_dir(scenario: Scenario, seed: int, nominal: bool) -> Path:
    """``runs/<scenario>-<seed>`` (``-nominal`` appended for the baseline)."""
    return Path("runs") / f"{scenario.name}-{seed}{'-nominal' if nominal else ''}"


def scratch_dir() -> Path:
    """A temporary folder (tests)."""
    return Path(tempfile.mkdtemp(prefix="rattle6d-"))
