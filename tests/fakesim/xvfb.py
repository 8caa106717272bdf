"""A stand-in for Xvfb: makes the display's socket, removes it when stopped."""

import signal
import socket
import sys
import time
from pathlib import Path

path = Path(f"/tmp/.X11-unix/X{sys.argv[1].lstrip(':')}")
path.parent.mkdir(exist_ok=True)
server = socket.socket(socket.AF_UNIX)
server.bind(str(path))


def stop(signum, frame):
    path.unlink(missing_ok=True)
    sys.exit(0)


signal.signal(signal.SIGTERM, stop)
while True:
    time.sleep(1)
