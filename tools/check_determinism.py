"""Run one scenario with one seed in several fresh processes and compare the rows bitwise.

Each run is ``rattle6d run SCENARIO --seed S`` in its own process, with an
environment variable of a different length (``RATTLE6D_HEAP_PAD``: the
process's allocations, and so where its buffers land, shift with it). The runs
are compared on every array of ``log.npz`` and every field of ``summary.json``
except the wall-time ones; prints the groups of bit-identical runs, the first
differing row of each array in which another group differs from the largest one,
the NMPC fallback counts and slowest steps (a step over the controller's time
budget is discarded: a fallback that depends on wall time), and writes JSON.

    python tools/check_determinism.py scenarios/granite_short.toml --runs 12
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from rattle6d.campaign.rows import WALL_SUMMARY_KEYS

#: Summary fields measured in wall time (or naming the machine's paths).
WALL_FIELDS = WALL_SUMMARY_KEYS
RUN = "import sys; from rattle6d.cli import main; sys.exit(main(sys.argv[1:]))"


def load_run(folder: Path) -> tuple[dict, dict[str, np.ndarray]]:
    summary = json.loads((folder / "summary.json").read_text())
    with np.load(folder / "log.npz") as log:
        arrays = {k: log[k] for k in sorted(log.files)}
    return summary, arrays


def deterministic_part(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in WALL_FIELDS}


def digest(summary: dict, arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256(json.dumps(deterministic_part(summary), sort_keys=True).encode())
    for name, a in arrays.items():
        h.update(name.encode())
        h.update(a.tobytes())
    return h.hexdigest()[:12]


def first_difference(ref: dict[str, np.ndarray], other: dict[str, np.ndarray]) -> list[dict]:
    """Per differing array: the first differing row and the largest difference (numbers)."""
    out = []
    for name, a in ref.items():
        b = other.get(name)
        if b is None or a.shape != b.shape or a.dtype.kind not in "fiub":
            if b is None or a.shape != b.shape or not np.array_equal(a, b):
                out.append({"array": name, "row": None, "max_abs_diff": None})
            continue
        same = a == b
        if a.dtype.kind == "f":
            same |= np.isnan(a) & np.isnan(b)
        if not same.all():
            row = int(np.argwhere(~same)[0][0]) if a.ndim else 0
            diff = float(np.nanmax(np.abs(a.astype(float) - b.astype(float))))
            out.append({"array": name, "row": row, "max_abs_diff": diff})
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--runs", type=int, default=12)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="tools/out/check_determinism.json")
    args = parser.parse_args()
    env = dict(os.environ)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    runs = {}
    with tempfile.TemporaryDirectory(prefix="rattle6d-determinism-") as tmp:
        for i in range(args.runs):
            folder = Path(tmp) / f"run{i:02d}"
            env["RATTLE6D_HEAP_PAD"] = "p" * (7 * i)
            cmd = [sys.executable, "-c", RUN, "run", args.scenario, "--seed", str(args.seed)]
            cmd += ["--quiet", "--out", str(folder)]
            done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
            if not (folder / "log.npz").exists():
                print(f"run {i} wrote no log: {done.stderr.strip()[-500:]}", file=sys.stderr)
                return 1
            runs[i] = load_run(folder)
    groups: dict[str, list[int]] = {}
    for i, (summary, arrays) in runs.items():
        groups.setdefault(digest(summary, arrays), []).append(i)
    ordered = sorted(groups.items(), key=lambda kv: -len(kv[1]))
    ref = runs[ordered[0][1][0]][1]
    report = {
        "scenario": args.scenario,
        "seed": args.seed,
        "runs": args.runs,
        "bit_identical_to_largest_group": len(ordered[0][1]),
        "nmpc_fallbacks": [runs[i][0]["fallbacks"]["nmpc"] for i in runs],
        "nmpc_max_ms": [runs[i][0]["nmpc_ms"]["max"] for i in runs],
        "groups": [],
    }
    for key, members in ordered:
        diffs = first_difference(ref, runs[members[0]][1])
        report["groups"].append({"digest": key, "runs": members, "differences": diffs})
        print(f"{key}: {len(members)} run(s) {members}")
        for d in diffs:
            size = "shape or type" if d["max_abs_diff"] is None else f"{d['max_abs_diff']:.3g}"
            print(f"    {d['array']:>24s} first row {d['row']}, max |diff| {size}")
    identical = report["bit_identical_to_largest_group"]
    print(f"bit-identical: {identical} of {args.runs}; NMPC fallbacks: {report['nmpc_fallbacks']}")
    print(f"slowest NMPC step per run [ms]: {[round(v, 1) for v in report['nmpc_max_ms']]}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    print(f"wrote {args.out}")
    return 0 if len(ordered) == 1 else 2


if __name__ == "__main__":
    sys.exit(main())
