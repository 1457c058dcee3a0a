"""The console script: Ctrl-C from the very first instant ends with exit code 130.

Until :func:`rattle6d.cli.main` takes over (it turns SIGINT back into
``KeyboardInterrupt`` and handles it), a SIGINT ends the process with one line and
exit code 130, even during the first imports; once a command has ended, a late
SIGINT cannot turn its exit code into death by signal.
"""

import os
import signal
import sys


def _stop(signum, frame):
    # Nothing is written yet, and an exception raised here could land inside a
    # third-party import that catches BaseException (trimesh does, then fails
    # on its own wrapper): leave at once.
    sys.stderr.write("rattle6d: interrupted\n")
    sys.stderr.flush()
    os._exit(130)


def run() -> None:
    """Entry point of ``rattle6d`` and ``python -m rattle6d``."""
    signal.signal(signal.SIGINT, _stop)
    from rattle6d.cli.command import main

    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        code = main()
    except KeyboardInterrupt:  # a second Ctrl-C, or one a solver re-raised, after the first
        code = 130
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the exit code stays what it says
    # CPython (3.11, 3.12) remembers a KeyboardInterrupt that ended code run by
    # exec() of a string (dataclass and namedtuple creation during a lazy import),
    # even when it was caught, and under ``python -m`` then ends the process by
    # SIGINT instead of with its exit code; the next string exec clears that record.
    exec("None", {})
    sys.exit(code)
