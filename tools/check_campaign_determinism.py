"""Run one campaign several ways and compare its rows bit for bit.

    OPENBLAS_NUM_THREADS=1 python tools/check_campaign_determinism.py \
        --scenario granite_short --scenario granite_payload --seeds 4

Executions of the same plan: a 2-worker LocalCluster (the reference), a
1-worker LocalCluster (every run after the first on reused solvers, another
allocation history), a real ``dask scheduler`` with ``dask worker --nworkers 2``
processes (an environment of another size: buffers land elsewhere), the 2-worker
LocalCluster with busy processes loading every core, and one without the solver
cache. Every column but the provenance ones (worker, timings) is compared, floats
by their bits (:func:`rattle6d.campaign.row_fingerprint`); differing runs are
listed with the columns that differ and their deadline misses and late NMPC steps
(the decisions that depend on wall time by design). Writes JSON.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
SCHEDULER_ARGS = ("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard")
WORKER_ARGS = ("--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1")


def _hog(stop) -> None:
    x = 0
    while not stop.is_set():
        for _ in range(100_000):
            x += 1


class Scheduler:
    """``dask scheduler`` and ``dask worker --nworkers N --nthreads 1`` on 127.0.0.1."""

    def __init__(self, folder: Path, workers: int, pad: int) -> None:
        dask = str(Path(sys.executable).with_name("dask"))
        env = {
            **os.environ,
            "PYTHONPATH": str(ROOT),
            "OPENBLAS_NUM_THREADS": "1",
            "RATTLE6D_HEAP_PAD": "p" * pad,
        }
        file = folder / "scheduler.json"
        self.procs = [
            subprocess.Popen(
                [dask, *SCHEDULER_ARGS, "--scheduler-file", str(file)],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        ]
        while not file.exists():
            time.sleep(0.1)
        time.sleep(0.5)
        self.address = json.loads(file.read_text())["address"]
        self.procs.append(
            subprocess.Popen(
                [dask, "worker", self.address, "--nworkers", str(workers), *WORKER_ARGS],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        from distributed import Client

        with Client(self.address, timeout="60s") as client:
            client.wait_for_workers(workers, timeout=120)

    def close(self) -> None:
        for p in reversed(self.procs):
            p.terminate()
        for p in self.procs:
            p.wait(timeout=60)


def execute(plan, name: str, hogs: int = 0, **kwargs):
    from rattle6d.campaign import run_campaign

    stop = multiprocessing.Event()
    busy = [multiprocessing.Process(target=_hog, args=(stop,), daemon=True) for _ in range(hogs)]
    for p in busy:
        p.start()
    t0 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix=f"determinism-{name}-") as out:
            outcome = run_campaign(plan, out, fresh=True, **kwargs)
    finally:
        stop.set()
        for p in busy:
            p.join()
    print(f"{name:>18}: {len(outcome.rows)} rows in {time.perf_counter() - t0:.0f} s", flush=True)
    return outcome.rows


def main() -> int:
    from rattle6d.campaign import CampaignSpec, Mode, plan_campaign, row_fingerprint

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", action="append", default=[])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--hogs", type=int, default=2 * (os.cpu_count() or 1))
    parser.add_argument("--only-loaded", action="store_true", help="reference and loaded only")
    parser.add_argument("--out", default=str(ROOT / "tools" / "out" / "campaign_determinism.json"))
    args = parser.parse_args()
    spec = CampaignSpec(
        "determinism",
        tuple(args.scenario or ["granite_short"]),
        tuple(range(args.seeds)),
        (Mode.INFO, Mode.NOMINAL),
        tuple(args.set),
    )
    plan = plan_campaign(spec)
    executions = {"local-2": execute(plan, "local-2", workers=2)}
    if not args.only_loaded:
        executions["local-1"] = execute(plan, "local-1", workers=1)
        with tempfile.TemporaryDirectory(prefix="determinism-dask-") as folder:
            cluster = Scheduler(Path(folder), 2, pad=123)
            try:
                executions["scheduler-2"] = execute(plan, "scheduler-2", scheduler=cluster.address)
            finally:
                cluster.close()
    loaded = f"local-2-{args.hogs}-hogs"
    executions[loaded] = execute(plan, loaded, hogs=args.hogs, workers=2)
    if not args.only_loaded:
        executions["local-2-nocache"] = execute(
            plan, "local-2-nocache", workers=2, solver_cache=False
        )
    ref = {r["run_id"]: r for r in executions["local-2"]}
    report = {"runs": len(plan.tasks), "scenarios": spec.scenarios, "executions": {}}
    for name, rows in executions.items():
        differing = []
        for row in rows:
            a, b = row_fingerprint(ref[row["run_id"]]), row_fingerprint(row)
            if a != b:
                differing.append(
                    {
                        "run_id": row["run_id"],
                        "scenario": row["scenario"],
                        "seed": row["seed"],
                        "mode": row["mode"],
                        "columns": sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k)),
                        "deadline_misses": row.get("fallbacks.local_plan_deadline"),
                        "nmpc_late": row.get("fallbacks.nmpc_late"),
                        "reference_nmpc_late": ref[row["run_id"]].get("fallbacks.nmpc_late"),
                        "reference_deadline_misses": ref[row["run_id"]].get(
                            "fallbacks.local_plan_deadline"
                        ),
                        "wall_time_events": [
                            e
                            for e in json.loads(row.get("events") or "[]")
                            if "late" in e["event"] or "deadline" in e["event"]
                        ],
                    }
                )
        statuses = sorted({r["status"] for r in rows})
        report["executions"][name] = {
            "identical": len(rows) - len(differing),
            "rows": len(rows),
            "statuses": statuses,
            "differing": differing,
        }
        print(f"{name:>18}: {len(rows) - len(differing)}/{len(rows)} rows bit-identical {statuses}")
        for d in differing:
            print(
                f"    {d['scenario']} seed {d['seed']} {d['mode']}: late NMPC steps "
                f"{d['reference_nmpc_late']} (reference) / {d['nmpc_late']}: {d['columns'][:6]}"
            )
            for e in d["wall_time_events"]:
                print(f"        t = {e['time_s']:.1f} s: {e['event']}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    print(f"wrote {args.out}")
    return 0 if all(not e["differing"] for e in report["executions"].values()) else 2


if __name__ == "__main__":
    sys.exit(main())
