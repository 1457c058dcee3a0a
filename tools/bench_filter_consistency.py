"""Consistency study of the parameter EKF: closed-loop runs, offline replays, causes.

1. ``record``: runs the loop (``rattle6d run``'s components) on a scenario for each
   seed and keeps every call the loop made to its estimator (predictions with the
   command, measured twists, reinflations) and the truth body, in
   ``tools/out/filter_records/<scenario>-<seed>.npz`` (seeds already recorded are kept).
2. ``replay``: runs filter variants offline on the recorded streams (the shipped
   filter reproduces the closed loop exactly; the others leave out one part of the
   model: the arm modes, the relinearisation, the consistency test; "sampled prior"
   draws the prior guess around the truth with the scenario's prior std, 2.5 sigma
   at most) and reports, per scenario and variant, the share of gated-out
   measurements, the final NEES (mean over the seeds against its 95 % band), the
   final |z| per parameter and the largest |z| in the first 20 s.
3. ``causes``: re-simulates one recorded seed's commands open loop with parts of the
   plant switched off (arm locked, no actuator noise, no lag) and prints the
   one-step prediction error of the rigid-body model at the true parameters per
   axis, against the sensor noise: what each effect costs the filter's model.

Medians are printed with their 10-90 % spread; JSON goes to ``--out``. Wall
times are not reported (the machine is shared).

    OPENBLAS_NUM_THREADS=1 python tools/bench_filter_consistency.py record \\
        --scenario iss_jpm_cargo --seeds 0-19
    OPENBLAS_NUM_THREADS=1 python tools/bench_filter_consistency.py record --nominal \\
        --scenario iss_jpm_cargo --seeds 0-19 --records tools/out/filter_records_nominal
    python tools/bench_filter_consistency.py replay --scenario iss_jpm_cargo iss_node2_to_jpm \\
        --records tools/out/filter_records tools/out/filter_records_nominal
    python tools/bench_filter_consistency.py causes --scenario iss_jpm_cargo --seed 0
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.stats import chi2

from rattle6d.estimation.ekf import ParameterEkf
from rattle6d.loop.components import (
    arm_modes,
    build_components,
    build_estimator,
    build_simulator,
    filter_noise,
)
from rattle6d.loop.rattle import RattleLoop
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import load_robot
from rattle6d.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
RECORDS = ROOT / "tools" / "out" / "filter_records"
PREDICT, UPDATE, REINFLATE = 0, 1, 2
EARLY_S = 20.0


# ---- record ---------------------------------------------------------------------------
def record(scenario_name: str, seed: int, folder: Path, nominal: bool = False) -> Path:
    """One closed-loop run; the estimator's call stream and the truth to ``folder``.

    ``nominal`` runs the comparison baseline (gamma = 0) instead of the info-aware loop.
    """
    path = folder / f"{scenario_name}-{seed}.npz"
    if path.exists():
        return path
    sc = load_scenario(scenario_name)
    c = build_components(sc, seed)
    ekf, calls = c.estimator, []
    predict_to, update, reinflate = ekf.predict_to, ekf.update, ekf.reinflate

    def rec_predict(t, u):
        calls.append((PREDICT, float(t), np.asarray(u, dtype=float)))
        return predict_to(t, u)

    def rec_update(y):
        v = np.full(ekf.nv, np.nan) if y is None else np.asarray(y, dtype=float)
        calls.append((UPDATE, ekf.time_s, v))
        return update(y)

    def rec_reinflate(scale=1.0, prior=None):
        calls.append((REINFLATE, float(scale), np.zeros(ekf.nv)))
        return reinflate(scale, prior)

    ekf.predict_to, ekf.update, ekf.reinflate = rec_predict, rec_update, rec_reinflate
    out = RattleLoop(c, seed, nominal=nominal).run(time.perf_counter())
    folder.mkdir(parents=True, exist_ok=True)
    np.savez(
        path,
        kind=np.array([k for k, _, _ in calls]),
        value=np.array([t for _, t, _ in calls]),
        vector=np.array([v for _, _, v in calls]),
        truth=c.simulator.parameters.named(),
        status=out.status,
        time_to_goal_s=np.nan if out.time_to_goal_s is None else out.time_to_goal_s,
        nees=out.nees,
    )
    return path


# ---- replay ---------------------------------------------------------------------------
def variants(sc, robot):
    """name -> builder of a fresh filter (the shipped one and its ablations)."""
    est, noise = sc.estimator, filter_noise(sc.simulator, sc.limits, sc.mode)
    prior = build_estimator(sc, robot).coordinates.reference

    def make(settings=est, arm=True, prior_body=prior):
        a = arm_modes(sc.simulator, robot, noise) if arm else None
        return ParameterEkf(sc.mode, prior_body, settings, noise, arm=a)

    return {
        "shipped": lambda seed: build_estimator(sc, robot),
        "no arm modes": lambda seed: make(arm=False),
        "no relinearisation": lambda seed: make(replace(est, relinearisation_threshold=None)),
        "no consistency test": lambda seed: make(replace(est, consistency_window_s=None)),
        "rigid, no relinearisation": lambda seed: make(
            replace(est, relinearisation_threshold=None, consistency_window_s=None), arm=False
        ),
        "no random walk, no twist noise": lambda seed: make(
            replace(
                est,
                random_walk_std=dict.fromkeys(est.parameters or sc.mode.default_estimated, 0.0),
                twist_noise_density=(0.0, 0.0),
            )
        ),
        "sampled prior": lambda seed: make(prior_body=sampled_prior(sc, robot, seed)),
    }


def sampled_prior(sc, robot, seed: int) -> InertialParameters:
    """A prior guess drawn around the truth with the scenario's prior std (named, 2.5 sigma)."""
    names = sc.mode.parameter_names
    std = np.array([sc.estimator.prior_std.get(n, 0.0) for n in names])
    rng = np.random.default_rng(10_000 + seed)
    truth = sc.mode.named_vector(robot.parameters)
    for _ in range(1000):
        e = rng.standard_normal(len(names))
        if np.all(np.abs(e) <= 2.5):
            try:
                return full_body(sc, robot, truth + std * e)
            except Exception:  # off the physical set: draw again
                continue
    return robot.parameters


def full_body(sc, robot, named: np.ndarray) -> InertialParameters:
    """The body of a mode's named vector (planar: the robot's own out-of-plane values)."""
    if not sc.mode.planar:
        return InertialParameters.from_named(named)
    guess = dict(zip(sc.mode.parameter_names, map(float, named), strict=True))
    return replace(sc.estimator, initial_guess=guess).initial_body(robot.robot_parameters)


def replay(path: Path, ekf: ParameterEkf) -> dict:
    """Run ``ekf`` on a recorded stream; the run's consistency figures."""
    with np.load(path) as data:
        kind, value, vector, truth = data["kind"], data["value"], data["vector"], data["truth"]
    truth = InertialParameters.from_named(truth)
    idx = ekf.mode.parameter_indices(ekf.names)
    true_named = ekf.mode.named_vector(truth)[idx]
    statuses, early_z, n = [], 0.0, 0
    for k, v, vec in zip(kind, value, vector, strict=True):
        if k == PREDICT:
            ekf.predict_to(v, vec)
        elif k == REINFLATE:
            ekf.reinflate(v)
        else:
            rep = ekf.update(None if np.any(np.isnan(vec)) else vec)
            statuses.append(rep.status)
            n += 1
            if ekf.time_s <= EARLY_S and n % 10 == 0:
                est = ekf.estimate()
                early_z = max(early_z, float(np.max(np.abs(z_of(est, idx, true_named)))))
    st = np.array(statuses)
    valid = st != "missing"
    est = ekf.estimate()
    return {
        "rejected_fraction": float(np.isin(st, ["rejected", "resynchronised"]).sum() / valid.sum()),
        "rejected": int(np.isin(st, ["rejected", "resynchronised"]).sum()),
        "measured": int(valid.sum()),
        "nees": ekf.nees(truth),
        "z": z_of(est, idx, true_named).tolist(),
        "max_abs_z_first_20s": early_z,
        "counters": {k: int(c) for k, c in vars(ekf.counters).items()},
    }


def z_of(est, idx, true_named) -> np.ndarray:
    return (est.named[idx] - true_named) / est.named_std[idx]


def spread(values) -> dict:
    a = np.asarray(values, dtype=float)
    return {
        "median": float(np.median(a)),
        "p10": float(np.percentile(a, 10)),
        "p90": float(np.percentile(a, 90)),
        "max": float(a.max()),
    }


def summarise(runs: list[dict], names: tuple[str, ...]) -> dict:
    n, p = len(runs), len(names)
    nees = np.array([r["nees"] for r in runs])
    z = np.abs(np.array([r["z"] for r in runs]))
    lo, hi = chi2.ppf(0.025, n * p) / n, chi2.ppf(0.975, n * p) / n
    return {
        "runs": n,
        "rejected_share": sum(r["rejected"] for r in runs) / sum(r["measured"] for r in runs),
        "rejected_fraction": spread([r["rejected_fraction"] for r in runs]),
        "nees_mean": float(nees.mean()),
        "nees_band_95": [float(lo), float(hi)],
        "nees_in_band": bool(lo <= nees.mean() <= hi),
        "nees": spread(nees),
        "all_abs_z_le_3_fraction": float(np.mean(np.all(z <= 3, axis=1))),
        "abs_z_le_3_fraction_per_parameter": {
            name: float(np.mean(z[:, i] <= 3)) for i, name in enumerate(names)
        },
        "max_abs_z_first_20s": spread([r["max_abs_z_first_20s"] for r in runs]),
    }


def replay_command(args) -> dict:
    """Per scenario: each records folder's summary per variant, and all folders pooled."""
    out = {}
    for name in args.scenario:
        sc = load_scenario(name)
        robot = load_robot(sc.robot)
        out[name], pooled = {}, {}
        for folder in args.records:
            entry = replay_folder(args, name, sc, robot, folder, pooled)
            if entry is not None:
                out[name][folder.name] = entry
        if len(out[name]) > 1:
            print(f"\n{name}: {' + '.join(out[name])} pooled")
            out[name]["pooled"] = {}
            for vname, (runs, names) in pooled.items():
                out[name]["pooled"][vname] = s = summarise(runs, names)
                print_summary(vname, s)
    return out


def replay_folder(args, name, sc, robot, folder: Path, pooled: dict) -> dict | None:
    """One scenario's records in ``folder`` replayed by each variant (runs also added to pooled)."""
    paths = sorted(folder.glob(f"{name}-*.npz"), key=lambda p: int(p.stem.split("-")[-1]))
    if not paths:
        print(f"{name}: no records in {folder} (run 'record' first)")
        return None
    closed = [closed_loop(p) for p in paths]
    paths = [p for p, c in zip(paths, closed, strict=True) if c["status"] != "no_global_plan"]
    entry = {"closed_loop": closed_summary(closed), "variants": {}}
    print(f"\n{name} ({folder.name}): {len(paths)} seeds, {entry['closed_loop']}")
    for vname, build in variants(sc, robot).items():
        if args.variants and vname not in args.variants:
            continue
        runs = []
        for p in paths:
            seed = int(p.stem.split("-")[-1])
            r = replay(p, build(seed))
            r["seed"] = seed
            runs.append(r)
        names = build(0).names
        s = summarise(runs, names)
        entry["variants"][vname] = {"summary": s, "runs": runs}
        pooled.setdefault(vname, ([], names))[0].extend(runs)
        print_summary(vname, s)
    return entry


def print_summary(vname: str, s: dict) -> None:
    rj = s["rejected_fraction"]
    print(
        f"  {vname:26s} rejected {100 * s['rejected_share']:.2f} % of all "
        f"(per run median {100 * rj['median']:.2f}, p90 {100 * rj['p90']:.2f}, "
        f"max {100 * rj['max']:.2f})"
        f"  NEES mean {s['nees_mean']:.2f} band [{s['nees_band_95'][0]:.2f}, "
        f"{s['nees_band_95'][1]:.2f}] {'in' if s['nees_in_band'] else 'OUT'}"
        f"  all |z|<=3 in {100 * s['all_abs_z_le_3_fraction']:.0f} % of runs"
        f"  max|z| first 20 s median {s['max_abs_z_first_20s']['median']:.1f}"
        f" (max {s['max_abs_z_first_20s']['max']:.1f})"
    )


def closed_loop(path: Path) -> dict:
    with np.load(path) as d:
        return {"status": str(d["status"]), "nees": float(d["nees"])}


def closed_summary(runs: list[dict]) -> dict:
    reached = sum(r["status"] == "reached" for r in runs)
    return {"reached": f"{reached}/{len(runs)}", "nees": spread([r["nees"] for r in runs])}


# ---- causes ---------------------------------------------------------------------------
def causes(scenario_name: str, seed: int, folder: Path) -> dict:
    """One-step prediction error of the rigid model at the truth, plant parts switched off."""
    sc = load_scenario(scenario_name)
    robot = load_robot(sc.robot)
    with np.load(record(scenario_name, seed, folder)) as d:
        kind, value, vector = d["kind"], d["value"], d["vector"]
    commands = command_sequence(kind, value, vector, sc.controller.period_s)
    base = sc.simulator
    silent = replace(base.actuators, force_noise_std_N=0.0, torque_noise_std_Nm=0.0)
    plants = {
        "as shipped": base,
        "arm locked": replace(base, arm_servo_frequency_hz=None),
        "no actuator noise": replace(base, actuators=silent),
        "arm locked, no actuator noise": replace(
            base, arm_servo_frequency_hz=None, actuators=silent
        ),
        "arm locked, no noise, no lag": replace(
            base, arm_servo_frequency_hz=None, actuators=replace(silent, time_constant_s=0.0)
        ),
    }
    noise = filter_noise(base, sc.limits, sc.mode)
    out = {"sensor_noise_std": list(sc.mode.axis_values(*noise.twist_std))}
    print(f"\n{scenario_name} seed {seed}: one-step twist prediction error std per axis")
    print(
        f"  {'sensor noise':32s} {np.array2string(np.array(out['sensor_noise_std']), precision=2)}"
    )
    for label, plant in plants.items():
        err = one_step_errors(replace(sc, simulator=plant), robot, commands, seed)
        out[label] = {"std": err.std(0).tolist(), "max": np.abs(err).max(0).tolist()}
        print(f"  {label:32s} {np.array2string(err.std(0), precision=2)}")
    return out


def command_sequence(kind, value, vector, period_s: float) -> np.ndarray:
    """The command of each control period, from the recorded predictions."""
    t = value[kind == PREDICT]
    u = vector[kind == PREDICT]
    mids = (np.arange(round(float(t[-1]) / period_s)) + 0.5) * period_s
    return u[np.searchsorted(t, mids)]


def one_step_errors(sc, robot, commands, seed) -> np.ndarray:
    """True twist minus the rigid model's one-step prediction from the true twist."""
    sim = build_simulator(sc, robot, seed)
    noise = filter_noise(sc.simulator, sc.limits, sc.mode)
    model = ParameterEkf(sc.mode, robot.parameters, sc.estimator, noise)  # rigid body
    model.update(sim.state[sc.mode.twist])
    per_sample = sc.simulator.steps_per_sample
    errors, u_prev = [], np.zeros(sc.mode.nv)
    for u in commands:
        model.predict_to(sim.time_s, u_prev)
        steps = round(sc.controller.period_s * sc.simulator.rate_hz)
        while steps > 0:
            k = min(per_sample - sim._k % per_sample, steps)
            sim.step(u, k * sim.dt_s)
            steps -= k
            if sim._k % per_sample == 0:
                model.predict_to(sim.time_s, u)
                twist = sim.state[sc.mode.twist]
                errors.append(twist - model.twist)
                model.z[: model.nv] = twist  # restart from the truth
                model.P[:] = 0.0
        u_prev = u
    return np.array(errors)


# ---- main -----------------------------------------------------------------------------
def seed_list(text: str) -> list[int]:
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("command", choices=("record", "replay", "causes"))
    ap.add_argument("--scenario", nargs="+", default=["iss_jpm_cargo"])
    ap.add_argument("--seeds", type=seed_list, default=seed_list("0-19"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--variants",
        nargs="*",
        default=[
            "shipped",
            "no arm modes",
            "no relinearisation",
            "rigid, no relinearisation",
            "no random walk, no twist noise",
        ],
    )
    ap.add_argument(
        "--records", type=Path, nargs="+", default=[RECORDS], help="replay: several are pooled"
    )
    ap.add_argument(
        "--nominal", action="store_true", help="record: gamma = 0 (use its own --records)"
    )
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    if args.command == "record":
        for name in args.scenario:
            for seed in args.seeds:
                path = record(name, seed, args.records[0], args.nominal)
                with np.load(path) as d:
                    print(
                        f"{name} seed {seed}: {d['status']} NEES {float(d['nees']):.2f}", flush=True
                    )
        return
    if args.command == "replay":
        result = replay_command(args)
    else:
        result = {name: causes(name, args.seed, args.records[0]) for name in args.scenario}
    out = args.out or ROOT / "tools" / "out" / f"bench_filter_consistency_{args.command}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
