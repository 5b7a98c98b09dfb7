"""``python -m parksuite.experiments.cli``: the ``parksuite`` command."""

import sys

from parksuite.experiments.cli import main

sys.exit(main())
