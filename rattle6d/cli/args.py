"""Typed validators of command-line arguments (argparse ``type=``)."""

from __future__ import annotations

import argparse
import math

#: Largest seed accepted (NumPy and OMPL seeds are 32-bit or 64-bit unsigned).
MAX_SEED = 2**31 - 1


def _integer(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None


def nonnegative_int(text: str) -> int:
    """An integer in [0, 2^31 - 1] (seeds, counts)."""
    value = _integer(text, f"an integer in [0, {MAX_SEED}]")
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {MAX_SEED}], got {value}")
    return value


def positive_int(text: str) -> int:
    """An integer in [1, 2^31 - 1]."""
    value = _integer(text, f"an integer in [1, {MAX_SEED}]")
    if not 1 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be an integer in [1, {MAX_SEED}], got {value}")
    return value


def positive_seed(text: str) -> int:
    """An OMPL seed: an integer in [1, 2^31 - 1] (OMPL ignores 0)."""
    return positive_int(text)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}") from None
    if not value > 0.0 or not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def add_set_option(parser: argparse.ArgumentParser) -> None:
    """``--set section.key=value`` (repeatable): scenario overrides, validated like the file."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scenario setting (repeatable), e.g. --set local_planner.gamma.gamma0=5",
    )


def add_scenario_argument(parser: argparse.ArgumentParser) -> None:
    """The positional scenario: a shipped name or a TOML file."""
    parser.add_argument("scenario", help="shipped scenario name (see 'rattle6d scenarios') or file")
