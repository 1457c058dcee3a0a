"""The ``rattle6d`` command: ``model``, ``plan``, ``run``, ``compare``, ``view``.

Every subcommand prints one clear line on bad input (exit code 2), never a
traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rattle6d.cli.compare import add_compare_parser
from rattle6d.cli.model import add_model_parser
from rattle6d.cli.plan import add_plan_parser
from rattle6d.cli.run import add_run_parser
from rattle6d.cli.view import add_view_parser
from rattle6d.exceptions import Rattle6dError


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rattle6d`` command."""
    parser = argparse.ArgumentParser(
        prog="rattle6d",
        description="RATTLE information-aware motion planning for Astrobee (ISS and granite).",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    add_run_parser(sub)
    add_compare_parser(sub)
    add_view_parser(sub)
    add_plan_parser(sub)
    add_model_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rattle6d`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except Rattle6dError as err:
        print(f"rattle6d {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rattle6d {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
