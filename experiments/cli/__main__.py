"""``python -m experiments.cli``: the ``parksuite`` command."""

import sys

from experiments.cli.main import main

sys.exit(main())
