"""A stand-in for g++: "builds" the fake controller (``controller.py``) at the ``-o``
path, with the gains header the build was given."""

import os
import re
import stat
import sys
from pathlib import Path

args = sys.argv[1:]
out = Path(args[args.index("-o") + 1])
header = next((re.match(r'-DMJXBOT_GAINS_HEADER="(.*)"', a).group(1) for a in args
               if a.startswith("-DMJXBOT_GAINS_HEADER=")), "")
controller = Path(__file__).with_name("controller.py")
out.write_text(f"#!/bin/sh\nexec '{sys.executable}' '{controller}' --gains-header "
               f"'{header}' \"$@\"\n" if header else
               f"#!/bin/sh\nexec '{sys.executable}' '{controller}' \"$@\"\n")
out.chmod(out.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
os._exit(0)
