"""``python -m rattle6d``: the ``rattle6d`` command."""

import sys

from rattle6d.cli import main

sys.exit(main())
