"""Write docs/scenario-reference.md from the settings classes (the reference cannot drift).

python tools/scenario_reference.py            # rewrite the file
python tools/scenario_reference.py --check    # exit 1 if it differs from the code
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rattle6d.scenario.reference import scenario_reference

PATH = Path(__file__).resolve().parents[1] / "docs" / "scenario-reference.md"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    text = scenario_reference()
    if args.check:
        same = PATH.is_file() and PATH.read_text() == text
        print("up to date" if same else f"{PATH} differs from the code; run this tool")
        return 0 if same else 1
    PATH.parent.mkdir(parents=True, exist_ok=True)
    PATH.write_text(text)
    print(f"wrote {PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
