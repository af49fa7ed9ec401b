"""``python -m experiments.cli``: the ``iaco-dwa`` command line."""

import sys

from experiments.cli import main

sys.exit(main())
