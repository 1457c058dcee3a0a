"""Benchmark of rattle6d.deadline: what running a solver call in a forked child costs.

Runs the loop on a scenario for a short simulated time (``--sim-s``), recording every
local-planner nlpsol call (inputs, plan it belongs to) and the process's size; then
replays each call in process and under the deadline and reports, per call and per
local plan, the overhead (forked wall time minus the child's own solve time),
whether the child's outputs equal the in-process ones bit for bit, and the child's
CPU time against the in-process one (copy-on-write cost). Also: the bare mechanism
(a call returning a solver-sized result), and optionally the alternatives measured
for the design: a persistent forked worker (``worker``) and CasADi serialisation of
the built solvers as a disk cache (``serialize``).

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=$PWD /work/venv/bin/python tools/bench_deadline.py \
        [--modes granite iss] [--sim-s 30] [--repeats 3] [--sections fork worker serialize] \
        [--out tools/out/bench_deadline.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pickle
import signal
import struct
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

import rattle6d.planning.local as local_module
from rattle6d import deadline as dl
from rattle6d.loop.rattle import run_loop
from rattle6d.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {"granite": "granite_payload.toml", "iss": "iss_jpm_cargo.toml"}


def _stats(values) -> dict:
    a = np.asarray(values, dtype=float)
    return {
        "median": float(np.median(a)),
        "p10": float(np.percentile(a, 10)),
        "p90": float(np.percentile(a, 90)),
        "min": float(a.min()),
        "max": float(a.max()),
        "n": int(a.size),
    }


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS")) / 1024


class _Recorder:
    """Stands in for a built solver in the loop and records each call."""

    def __init__(self, function, log, plan_index):
        self.function, self.log, self.plan_index = function, log, plan_index

    def __call__(self, **inputs):
        self.log.append(
            {
                "name": self.function.name(),
                "plan": self.plan_index[0],
                "inputs": {k: np.asarray(v, float).copy() for k, v in inputs.items()},
            }
        )
        return self.function(**inputs)

    def stats(self):
        return self.function.stats()


def record(mode: str, sim_s: float) -> dict:
    """Run the loop briefly; every local-planner solver call, the solvers, build times."""
    calls, functions, builds, plan_index = [], {}, {}, [-1]
    build_nlp, plan = local_module.build_nlp, local_module.LocalPlanner.plan

    def recording_build(*args, **kwargs):
        t0 = time.perf_counter()
        nlp = build_nlp(*args, **kwargs)
        name = nlp.solver.name()
        builds[name] = time.perf_counter() - t0
        functions[name] = nlp.solver
        nlp.solver = _Recorder(nlp.solver, calls, plan_index)
        return nlp

    def counting_plan(self, *args, **kwargs):
        plan_index[0] += 1
        return plan(self, *args, **kwargs)

    scenario = load_scenario(ROOT / "scenarios" / SCENARIOS[mode])
    scenario = dataclasses.replace(
        scenario, run=dataclasses.replace(scenario.run, time_limit_s=sim_s)
    )
    local_module.build_nlp, local_module.LocalPlanner.plan = recording_build, counting_plan
    try:
        outcome = run_loop(scenario, seed=0)
    finally:
        local_module.build_nlp, local_module.LocalPlanner.plan = build_nlp, plan
    return {
        "calls": calls,
        "functions": functions,
        "build_s": builds,
        "setup_s": outcome.setup_s,
        "rss_mb": _rss_mb(),
    }


def _timed(function, inputs):
    """The solve with its own wall and CPU time (run in process or in the child)."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = function(**inputs)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {
        "outputs": {k: np.array(v, dtype=float) for k, v in out.items()},
        "iterations": int(function.stats().get("iter_count", -1)),
        "wall": wall,
        "cpu": cpu,
    }


def bench_fork(rec: dict, repeats: int, budget_s: float) -> dict:
    """Bare mechanism, then every recorded call in process and forked, ``repeats`` times."""
    size = max(c["inputs"]["x0"].size + c["inputs"]["lbg"].size for c in rec["calls"])
    result = np.zeros(size)
    bare = []
    for _ in range(30):
        outcome = dl.run_with_deadline(result.copy, budget_s)
        bare.append(outcome.elapsed_s)
    per_call = []
    for call in rec["calls"]:
        function = rec["functions"][call["name"]]
        overhead, versus, cpu_ratio, equal = [], [], [], True
        for _ in range(repeats):
            ref = _timed(function, call["inputs"])
            outcome = dl.run_with_deadline(_timed, budget_s, function, call["inputs"])
            assert outcome.completed, outcome.message
            child = outcome.value
            overhead.append(outcome.elapsed_s - child["wall"])
            versus.append(outcome.elapsed_s - ref["wall"])
            cpu_ratio.append(child["cpu"] / max(ref["cpu"], 1e-9))
            equal &= all(
                child["outputs"][k].tobytes() == v.tobytes() for k, v in ref["outputs"].items()
            )
        per_call.append(
            {
                "solver": call["name"],
                "plan": call["plan"],
                "iterations": child["iterations"],
                "solve_s": ref["wall"],
                "overhead_s": _stats(overhead),
                "versus_in_process_s": _stats(versus),
                "child_cpu_ratio": _stats(cpu_ratio),
                "bitwise_equal": bool(equal),
            }
        )
    plans, plans_total = {}, {}
    for c in per_call:
        plans.setdefault(c["plan"], []).append(c["overhead_s"]["median"])
        plans_total.setdefault(c["plan"], []).append(c["versus_in_process_s"]["median"])
    dl.wait_for_children(30.0)
    return {
        "bare_s": _stats(bare),
        "result_doubles": int(size),
        "calls": per_call,
        "overhead_per_call_s": _stats([c["overhead_s"]["median"] for c in per_call]),
        "overhead_per_plan_s": _stats([sum(v) for v in plans.values()]),
        "versus_in_process_per_plan_s": _stats([sum(v) for v in plans_total.values()]),
        "calls_per_plan": _stats([len(v) for v in plans.values()]),
        "all_bitwise_equal": all(c["bitwise_equal"] for c in per_call),
    }


_FRAME = struct.Struct("<Q")


def _send(fd, obj) -> None:
    data = pickle.dumps(obj, pickle.HIGHEST_PROTOCOL)
    view = memoryview(_FRAME.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view) :]


def _receive(fd):
    buf = bytearray()
    while len(buf) < _FRAME.size or len(buf) < _FRAME.size + _FRAME.unpack_from(buf)[0]:
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            raise EOFError("worker gone")
        buf += chunk
    return pickle.loads(bytes(buf[_FRAME.size :]))


def _spawn_worker(functions):
    """A persistent child holding (copy-on-write) the built solvers; requests by name."""
    from_parent, to_child = os.pipe()
    from_child, to_parent = os.pipe()
    t0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:
        try:
            os.close(to_child)
            os.close(from_child)
            while True:
                name, inputs = _receive(from_parent)
                _send(to_parent, _timed(functions[name], inputs) if name else None)
        finally:
            os._exit(0)
    os.close(from_parent)
    os.close(to_parent)
    return pid, to_child, from_child, time.perf_counter() - t0


def bench_worker(rec: dict, repeats: int) -> dict:
    """Alternative (b): per-call IPC cost, bits against in process, respawn cost."""
    pid, to_child, from_child, spawn_s = _spawn_worker(rec["functions"])
    inputs = rec["calls"][0]["inputs"]
    round_trip = []
    for _ in range(50):
        t0 = time.perf_counter()
        _send(to_child, (None, inputs))
        _receive(from_child)
        round_trip.append(time.perf_counter() - t0)
    overhead, equal = [], True
    for _ in range(repeats):
        for call in rec["calls"]:
            ref = _timed(rec["functions"][call["name"]], call["inputs"])
            t0 = time.perf_counter()
            _send(to_child, (call["name"], call["inputs"]))
            got = _receive(from_child)
            overhead.append(time.perf_counter() - t0 - got["wall"])
            equal &= all(
                got["outputs"][k].tobytes() == v.tobytes() for k, v in ref["outputs"].items()
            )
    t0 = time.perf_counter()
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)
    kill_s = time.perf_counter() - t0
    for fd in (to_child, from_child):
        os.close(fd)
    pid, to_child, from_child, respawn_s = _spawn_worker(rec["functions"])
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)
    for fd in (to_child, from_child):
        os.close(fd)
    return {
        "round_trip_s": _stats(round_trip),
        "overhead_per_call_s": _stats(overhead),
        "bitwise_equal": bool(equal),
        "first_spawn_s": spawn_s,
        "kill_and_reap_s": kill_s,
        "respawn_s": respawn_s,
    }


def bench_serialize(rec: dict) -> dict:
    """Alternative (c): Function.save / Function.load of each built solver vs its build."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, function in rec["functions"].items():
            path = os.path.join(tmp, f"{name}.casadi")
            t0 = time.perf_counter()
            function.save(path)
            save_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            loaded = ca.Function.load(path)
            load_s = time.perf_counter() - t0
            equal = [
                np.array(loaded(**c["inputs"])["x"]).tobytes()
                == np.array(function(**c["inputs"])["x"]).tobytes()
                for c in rec["calls"]
                if c["name"] == name
            ]
            out[name] = {
                "build_s": rec["build_s"][name],
                "save_s": save_s,
                "load_s": load_s,
                "file_mb": os.path.getsize(path) / 1e6,
                "bitwise_equal_calls": f"{sum(equal)}/{len(equal)}",
            }
    out["total"] = {k: sum(v[k] for v in out.values()) for k in ("build_s", "save_s", "load_s")}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modes", nargs="+", default=["granite", "iss"], choices=SCENARIOS)
    parser.add_argument("--sim-s", type=float, default=30.0, help="simulated loop time [s]")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--budget-s", type=float, default=120.0)
    parser.add_argument(
        "--sections", nargs="+", default=["fork"], choices=["fork", "worker", "serialize"]
    )
    parser.add_argument("--out", default=str(ROOT / "tools" / "out" / "bench_deadline.json"))
    args = parser.parse_args()
    report = {
        "machine": {
            "cpus": os.cpu_count(),
            "loadavg_start": os.getloadavg(),
            "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
            "glibc_tunables": os.environ.get("GLIBC_TUNABLES"),
        },
        "args": vars(args),
        "modes": {},
    }
    for mode in args.modes:
        rec = record(mode, args.sim_s)
        entry = {
            "scenario": SCENARIOS[mode],
            "rss_mb": rec["rss_mb"],
            "setup_s": rec["setup_s"],
            "build_s": rec["build_s"],
            "n_calls": len(rec["calls"]),
        }
        if "fork" in args.sections:
            entry["fork"] = bench_fork(rec, args.repeats, args.budget_s)
            f = entry["fork"]
            print(
                f"{mode}: RSS {rec['rss_mb']:.0f} MB, {len(rec['calls'])} calls; bare fork "
                f"{1e3 * f['bare_s']['median']:.1f} ms (p10 {1e3 * f['bare_s']['p10']:.1f}, "
                f"p90 {1e3 * f['bare_s']['p90']:.1f}); per call "
                f"{1e3 * f['overhead_per_call_s']['median']:.1f} ms "
                f"[{1e3 * f['overhead_per_call_s']['min']:.1f}, "
                f"{1e3 * f['overhead_per_call_s']['max']:.1f}]; per plan "
                f"{1e3 * f['overhead_per_plan_s']['median']:.1f} ms "
                f"[{1e3 * f['overhead_per_plan_s']['min']:.1f}, "
                f"{1e3 * f['overhead_per_plan_s']['max']:.1f}] (forked minus in-process "
                f"{1e3 * f['versus_in_process_per_plan_s']['median']:.1f} ms); bitwise equal "
                f"{f['all_bitwise_equal']}"
            )
            for c in f["calls"]:
                print(
                    f"  plan {c['plan']} {c['solver']}: solve {1e3 * c['solve_s']:.0f} ms "
                    f"({c['iterations']} it), overhead {1e3 * c['overhead_s']['median']:.1f} ms "
                    f"(vs in-process {1e3 * c['versus_in_process_s']['median']:.1f} ms), "
                    f"child CPU x{c['child_cpu_ratio']['median']:.2f}, equal {c['bitwise_equal']}"
                )
        if "worker" in args.sections:
            entry["worker"] = w = bench_worker(rec, args.repeats)
            print(
                f"{mode} persistent worker: round trip {1e3 * w['round_trip_s']['median']:.2f} "
                f"ms, per call {1e3 * w['overhead_per_call_s']['median']:.2f} ms, respawn "
                f"{1e3 * w['respawn_s']:.1f} ms, kill+reap {1e3 * w['kill_and_reap_s']:.1f} ms, "
                f"bitwise equal {w['bitwise_equal']}"
            )
        if "serialize" in args.sections:
            entry["serialize"] = s = bench_serialize(rec)
            print(
                f"{mode} serialisation: build {s['total']['build_s']:.1f} s, save "
                f"{s['total']['save_s']:.1f} s, load {s['total']['load_s']:.1f} s; "
                + ", ".join(f"{k} {v['file_mb']:.0f} MB" for k, v in s.items() if k != "total")
            )
        report["modes"][mode] = entry
        rec.clear()
    report["machine"]["loadavg_end"] = os.getloadavg()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
