"""``python -m rattle6d``: the ``rattle6d`` command."""

import signal
import sys


def _stop(signum, frame):
    sys.stderr.write("rattle6d: interrupted\n")
    raise SystemExit(130)


signal.signal(signal.SIGINT, _stop)  # first: a Ctrl-C during the imports exits 130 too
try:
    from rattle6d.cli.entry import run
except SystemExit:
    sys.exit(130)
run()
