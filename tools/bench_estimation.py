"""Benchmark of the parameter EKF: update timing, convergence, efficiency vs the CRLB.

Usage: python tools/bench_estimation.py [--duration 60] [--out tools/out/bench_estimation]
Writes <out>.json and <out>.png (estimates with 1-sigma bands against the truth).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

try:  # keep BLAS single-threaded on the shared 2-core machine, if available
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover
    from contextlib import nullcontext

    def threadpool_limits(_n):
        return nullcontext()


from rattle6d.estimation.crlb import crlb, efficiency, posterior_crlb
from rattle6d.estimation.fisher import FisherModel, fisher_information
from rattle6d.loop.components import build_estimator, build_simulator
from rattle6d.model.mode import NAMES_6DOF
from rattle6d.model.robot import load_robot
from rattle6d.scenario.loader import load_scenario
from rattle6d.sim.excitation import Multisine

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {"granite_payload": "granite", "iss_jpm_cargo": "iss"}
AMPLITUDE = {"granite": (0.3, 0.3, 0.03), "iss": (0.3, 0.3, 0.3, 0.03, 0.03, 0.03)}
CONTROL_S = 0.096  # six sensor periods


def stats_us(samples):
    s = np.asarray(samples) * 1e6
    return {
        "median_us": float(np.median(s)),
        "p10_us": float(np.percentile(s, 10)),
        "p90_us": float(np.percentile(s, 90)),
        "n": len(s),
    }


def timing(scenario, n=3000):
    """Predict / update wall time of the loop's filter on synthetic data."""
    ekf = build_estimator(scenario, load_robot(scenario.robot))
    rng = np.random.default_rng(0)
    ekf.update(np.zeros(ekf.nv))
    pred, upd = [], []
    for _ in range(n):
        u = rng.uniform(-0.1, 0.1, ekf.nv)
        y = ekf.twist + rng.normal(scale=1e-3, size=ekf.nv)
        t0 = time.perf_counter()
        ekf.predict(u, 0.016)
        t1 = time.perf_counter()
        ekf.update(y)
        t2 = time.perf_counter()
        pred.append(t1 - t0)
        upd.append(t2 - t1)
    both = np.array(pred) + np.array(upd)
    return {
        "n_parameters": ekf.np_,
        "predict": stats_us(pred),
        "update": stats_us(upd),
        "predict_plus_update": stats_us(both),
    }


def convergence(name, duration_s, seed=0):
    sc = load_scenario(ROOT / "scenarios" / f"{name}.toml")
    robot = load_robot(sc.robot)
    sim_settings = sc.simulator
    ekf = build_estimator(sc, robot)  # the loop's filter
    prior = ekf.coordinates.reference
    sim = build_simulator(sc, robot, seed)
    exc = Multisine(AMPLITUDE[robot.mode.name], seed=seed)
    m0 = sim.measure()
    ekf.update(m0.twist_body)
    twists, wrenches, commands, dts = [sim.state[m0.twist_slice]], [], [], []
    curve = {"t": [], "value": [], "std": []}
    for _ in range(round(duration_s / CONTROL_S)):
        u = exc(sim.time_s)
        for m in sim.step(u, CONTROL_S):
            dts.append(m.time_s - ekf.time_s)
            ekf.predict(u, dts[-1])
            ekf.update(m.twist_body if m.valid else None)
            twists.append(sim.state[m.twist_slice])
            commands.append(u)
            wrenches.append(
                np.clip(u, -np.array(ekf.noise.wrench_limit), np.array(ekf.noise.wrench_limit))
            )
        est = ekf.estimate()
        curve["t"].append(sim.time_s)
        curve["value"].append([v for v, _ in est.as_dict().values()])
        curve["std"].append([s for _, s in est.as_dict().values()])
    truth = robot.parameters
    names = ekf.names
    truth_named = dict(zip(NAMES_6DOF, truth.named(), strict=True))
    fm = FisherModel(
        ekf.coordinates,
        (
            sim_settings.sensors.velocity_noise_std_mps,
            sim_settings.sensors.angular_rate_noise_std_radps,
        ),
    )
    info = fisher_information(
        fm,
        np.array(twists).T,
        np.array(wrenches).T,
        ekf.coordinates.from_parameters(truth),
        np.array(dts),
        prior_information=np.linalg.inv(ekf.prior_covariance),
        initial_twist_information=np.linalg.inv(ekf.R),
    )
    eff = efficiency(ekf.parameter_covariance, crlb(info), ekf.coordinates.coordinate_names)
    bound = posterior_crlb(
        robot.mode,
        prior,
        ekf.settings,
        ekf.noise,
        np.array(twists),
        np.array(commands),
        np.array(dts),
        truth,
    )
    eff_post = efficiency(ekf.parameter_covariance, bound, ekf.coordinates.coordinate_names)
    final = ekf.estimate().as_dict()
    return {
        "scenario": name,
        "mode": robot.mode.name,
        "duration_s": duration_s,
        "seed": seed,
        "names": list(names),
        "truth": {n: float(truth_named[n]) for n in names},
        "final": {n: {"value": v, "std": s} for n, (v, s) in final.items()},
        "error": {n: float(final[n][0] - truth_named[n]) for n in names},
        "nees": ekf.nees(truth),
        "efficiency_trP_over_trCRLB": eff.total,
        "efficiency_per_parameter": eff.as_dict(),
        "efficiency_trP_over_trPCRLB": eff_post.total,
        "efficiency_posterior_per_parameter": eff_post.as_dict(),
        "counters": vars(ekf.counters),
        "curve": curve,
    }


def plot(results, path):
    rows = max(len(r["names"]) for r in results)
    fig, axes = plt.subplots(
        rows, len(results), figsize=(5 * len(results), 2.0 * rows), squeeze=False
    )
    for j, r in enumerate(results):
        t = np.array(r["curve"]["t"])
        val, std = np.array(r["curve"]["value"]), np.array(r["curve"]["std"])
        for i, n in enumerate(r["names"]):
            ax = axes[i, j]
            ax.plot(t, val[:, i], label="estimate")
            ax.fill_between(
                t, val[:, i] - std[:, i], val[:, i] + std[:, i], alpha=0.3, label="1 sigma"
            )
            ax.axhline(r["truth"][n], color="k", ls="--", label="truth")
            ax.set_ylabel(n)
            if i == 0:
                ax.set_title(r["scenario"])
        axes[len(r["names"]) - 1, j].set_xlabel("time [s]")
        for i in range(len(r["names"]), rows):
            axes[i, j].axis("off")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument(
        "--out", default=str(Path(__file__).resolve().parent / "out" / "bench_estimation")
    )
    args = ap.parse_args()
    with threadpool_limits(1):
        out = {"timing": {}, "convergence": []}
        for name, mode in SCENARIOS.items():
            sc = load_scenario(ROOT / "scenarios" / f"{name}.toml")
            out["timing"][mode] = timing(sc)
            t = out["timing"][mode]
            both = t["predict_plus_update"]
            print(
                f"{mode}: {t['n_parameters']} params  predict {t['predict']['median_us']:.1f} us"
                f"  update {t['update']['median_us']:.1f} us  both {both['median_us']:.1f} us"
                f" (p10 {both['p10_us']:.1f}, p90 {both['p90_us']:.1f})"
            )
        for name in SCENARIOS:
            r = convergence(name, args.duration)
            out["convergence"].append(r)
            errs = ", ".join(
                f"{n} {r['error'][n]:+.4g} (std {r['final'][n]['std']:.3g})" for n in r["names"]
            )
            print(f"{name} after {args.duration:g} s: {errs}")
            print(
                f"  NEES {r['nees']:.2f} (dof {len(r['names'])}), tr(P)/tr(CRLB sensor-only) "
                f"{r['efficiency_trP_over_trCRLB']:.3f}, tr(P)/tr(posterior CRLB) "
                f"{r['efficiency_trP_over_trPCRLB']:.3f}, counters {r['counters']}"
            )
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(f"{args.out}.json").write_text(json.dumps(out, indent=1))
    plot(out["convergence"], f"{args.out}.png")
    print(f"wrote {args.out}.json and {args.out}.png")


if __name__ == "__main__":
    main()
