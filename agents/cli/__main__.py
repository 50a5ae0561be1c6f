"""``python -m agents.cli``: the ``armbox`` command."""

import sys

from agents.cli import main

sys.exit(main())
