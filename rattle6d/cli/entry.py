"""The console script: Ctrl-C from the very first instant ends with exit code 130.

Until :func:`rattle6d.cli.main` takes over (it turns SIGINT back into
``KeyboardInterrupt`` and handles it), a SIGINT ends the process quietly with
exit code 130, even during the first imports.
"""

import signal
import sys


def _stop(signum, frame):
    raise SystemExit(130)


def run() -> None:
    """Entry point of ``rattle6d`` and ``python -m rattle6d``."""
    signal.signal(signal.SIGINT, _stop)
    from rattle6d.cli.command import main

    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.exit(main())
