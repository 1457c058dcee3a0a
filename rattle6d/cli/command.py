"""The ``rattle6d`` command: its parser and :func:`main`.

Exit codes: 0 success, 1 goal not reached / no plan / a run failed, 2 bad input
(one line naming what was wrong and what is allowed, never a traceback), 130
interrupted (Ctrl-C, wherever it lands).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rattle6d.cli.campaign import add_campaign_parser
from rattle6d.cli.compare import add_compare_parser
from rattle6d.cli.model import add_model_parser
from rattle6d.cli.plan import add_plan_parser
from rattle6d.cli.run import add_run_parser
from rattle6d.cli.runs import add_runs_parsers
from rattle6d.cli.view import add_view_parser


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rattle6d`` command."""
    parser = argparse.ArgumentParser(
        prog="rattle6d",
        description="RATTLE information-aware motion planning for Astrobee (ISS and granite).",
    )
    from rattle6d import __version__

    parser.add_argument("--version", action="version", version=f"rattle6d {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    add_run_parser(sub)
    add_compare_parser(sub)
    add_campaign_parser(sub)
    add_view_parser(sub)
    add_plan_parser(sub)
    add_model_parser(sub)
    add_runs_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rattle6d`` console script."""
    command = "command"
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        command = args.command
        from rattle6d.cli.interrupt import Interrupts
        from rattle6d.exceptions import Rattle6dError

        interrupts = Interrupts()
        try:
            with interrupts:  # a Ctrl-C a solver swallows still ends the command
                return int(args.func(args))
        except Rattle6dError as err:
            print(f"rattle6d {command}: error: {err}", file=sys.stderr)
            return 2
        except Exception:
            if interrupts.pending:  # a library caught the Ctrl-C and failed on it
                raise KeyboardInterrupt from None
            raise
    except KeyboardInterrupt:
        print(f"rattle6d {command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. 'rattle6d model ... | head': the reader left
        _quiet_stdout()
        return 0


def _quiet_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot fail."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except OSError:
        pass


if __name__ == "__main__":
    sys.exit(main())
