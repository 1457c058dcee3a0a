"""Reproduce the paper's info-aware vs nominal comparison and keep the README table true.

    python tools/reproduce_paper.py            # 10 seeds on granite_payload, ~1-2 min on 2 cores
    python tools/reproduce_paper.py --check    # README table == tools/results/*.json

Runs ``rattle6d compare scenarios/granite_payload.toml --seeds N``, stores the
comparison in ``tools/results/granite_payload_compare.json`` and rewrites the
table between the README markers. The paper's hardware result (Table "hardware",
payload): Izz variance -38.05 %, m +2.47 % / -3.71 %.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "tools" / "results" / "granite_payload_compare.json"
BEGIN, END = "<!-- paper-table:begin -->", "<!-- paper-table:end -->"


def render(data: dict) -> str:
    """The README table of a compare.json."""
    t = data["table"]
    seeds = data["seeds"]
    lines = [
        f"`rattle6d compare scenarios/granite_payload.toml --seeds {len(seeds)}` "
        f"(seeds {seeds[0]}..{seeds[-1]}; mean over the runs, final time step):",
        "",
        "| | info-aware vs nominal | paper (hardware, payload) |",
        "|---|---|---|",
    ]
    paper = {"m": "-3.71 %", "Izz": "-38.05 %"}
    for name, row in t["parameters"].items():
        lines.append(
            f"| variance of {name} | {row['variance_change_pct']:+.1f} % | "
            f"{paper.get(name, 'poorly observable')} |"
        )
    for name, row in t["parameters"].items():
        lines.append(
            f"| mean abs. error of {name} | {row['error_info']:.3g} vs "
            f"{row['error_nominal']:.3g} | |"
        )
    ttg = t["time_to_goal_s"]
    lines.append(
        f"| time to goal | {ttg['info']:.1f} s vs {ttg['nominal']:.1f} s "
        f"({ttg['change_pct']:+.1f} %) | |"
    )
    lines.append(
        f"| fuel (integral of force) | {t['fuel_Ns']['info']:.2f} N s vs "
        f"{t['fuel_Ns']['nominal']:.2f} N s ({t['fuel_Ns']['change_pct']:+.1f} %) | |"
    )
    r = t["reached"]
    lines.append(f"| goal reached | {r['info']}/{r['runs']} vs {r['nominal']}/{r['runs']} | |")
    return "\n".join(lines)


def readme_block(text: str) -> str:
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args()
    readme = ROOT / "README.md"
    if args.check:
        ok = readme_block(readme.read_text()) == render(json.loads(RESULT.read_text()))
        print("README table is up to date" if ok else "README table differs from " + str(RESULT))
        return 0 if ok else 1
    out = ROOT / "runs" / "granite_payload-compare"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "rattle6d",
            "compare",
            str(ROOT / "scenarios" / "granite_payload.toml"),
            "--seeds",
            str(args.seeds),
            "--out",
            str(out),
        ],
        check=True,
    )
    RESULT.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(out / "compare.json", RESULT)
    text = readme.read_text()
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    readme.write_text(f"{head}{BEGIN}\n{render(json.loads(RESULT.read_text()))}\n{END}{tail}")
    print(render(json.loads(RESULT.read_text())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
