"""How the loop's NMPC tracking weights were chosen: closed-loop tracking error and fuel.

Runs the full loop (``rattle6d.run``) on a scenario with the controller's weights
overridden (``controller.weights.*``), info-aware and nominal, over seeds, and
reports the RMS / max distance of the true CM0 from the local plan it tracks
(the plan's positions interpolated at the control times) and the fuel.

    /work/venv/bin/python tools/sweep_nmpc_weights.py granite_payload --seeds 0 1 2
        [--out tools/results/nmpc_weights_granite_payload.json]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
from pathlib import Path

import numpy as np

import rattle6d

#: Weight sets (position, attitude, velocity, angular velocity; force 1, torque 1,
#: terminal 100 unless given) from soft to stiff.
VARIANTS = {
    "3/0.3/2/0.3": {"position": 3.0, "attitude": 0.3, "velocity": 2.0, "angular_velocity": 0.3},
    "10/1/5/1": {"position": 10.0, "attitude": 1.0, "velocity": 5.0, "angular_velocity": 1.0},
    "30/3/15/3": {"position": 30.0, "attitude": 3.0, "velocity": 15.0, "angular_velocity": 3.0},
    "100/10/30/10": {
        "position": 100.0,
        "attitude": 10.0,
        "velocity": 30.0,
        "angular_velocity": 10.0,
    },
    "1e3/1e3/1e2/1e2": {
        "position": 1e3,
        "attitude": 1e3,
        "velocity": 1e2,
        "angular_velocity": 1e2,
        "torque": 100.0,
        "terminal": 10.0,
    },
    "1e4/1e4/1e3/1e3": {
        "position": 1e4,
        "attitude": 1e4,
        "velocity": 1e3,
        "angular_velocity": 1e3,
        "torque": 100.0,
        "terminal": 10.0,
    },
}


def tracking_error_m(result) -> tuple[float, float]:
    """RMS and max distance of the true CM0 from the local plan being tracked [m]."""
    tr, s = result.outcome.trace, result.scenario
    t, x = np.asarray(tr.t_s), np.asarray(tr.x_true)
    n, dt = s.mode.n_lin, s.local_planner.dt_s
    starts = [*tr.local_plan_t0_s, np.inf]
    errors = []
    for i, plan in enumerate(tr.local_plans):
        sel = (t > starts[i]) & (t <= starts[i + 1])
        tau = (t[sel] - starts[i]) / dt
        k = np.clip(np.floor(tau).astype(int), 0, len(plan) - 2)
        w = np.clip(tau - k, 0, 1)[:, None]
        ref = (1 - w) * plan[k, :n] + w * plan[k + 1, :n]
        inside = tau < len(plan) - 1
        errors.append(np.linalg.norm(x[sel][inside, :n] - ref[inside], axis=1))
    e = np.concatenate(errors)
    return float(np.sqrt(np.mean(e**2))), float(e.max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS))
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rows = []
    for name in args.variants:
        overrides = [f"controller.weights.{k}={v}" for k, v in VARIANTS[name].items()]
        for seed in args.seeds:
            for nominal in (False, True):
                result = rattle6d.run(
                    rattle6d.load_scenario(args.scenario, overrides), seed=seed, nominal=nominal
                )
                rms, worst = tracking_error_m(result)
                s = result.summary
                rows.append(
                    {
                        "weights": name,
                        "seed": seed,
                        "nominal": nominal,
                        "status": s["status"],
                        "time_to_goal_s": s["time_to_goal_s"],
                        "fuel_Ns": s["fuel_Ns"],
                        "tracking_rms_m": rms,
                        "tracking_max_m": worst,
                    }
                )
                print(json.dumps(rows[-1]), flush=True)
    print(f"{'weights':>18} {'tracking rms [mm]':>24} {'max [mm]':>9} {'fuel [N s]':>16}")
    for name in args.variants:
        r = [row for row in rows if row["weights"] == name]
        rms = 1e3 * np.array([row["tracking_rms_m"] for row in r])
        fuel = np.array([row["fuel_Ns"] for row in r])
        worst = 1e3 * max(row["tracking_max_m"] for row in r)
        print(
            f"{name:>18} {np.median(rms):10.1f} ({rms.min():.1f}-{rms.max():.1f}) "
            f"{worst:9.1f} {np.median(fuel):8.2f} ({fuel.min():.2f}-{fuel.max():.2f})"
        )
    out = Path(args.out or f"tools/out/nmpc_weights_{args.scenario}.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
