"""Running mjxbot in a subprocess that a test interrupts as Ctrl-C would."""

import sys

# mjxbot with Python's Ctrl-C handler installed, even where the tests themselves run with
# SIGINT ignored (a script's background job passes SIG_IGN on to its children, and Python
# then leaves SIGINT ignored).
MJXBOT_WITH_CTRL_C = [
    sys.executable, "-c",
    "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "from mjxbot import cli; sys.exit(cli.main())"]
