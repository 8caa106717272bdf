"""``python -m mjxbot.cli``: the ``mjxbot`` command."""

import sys

from mjxbot.cli import main

sys.exit(main())
