"""A stand-in for MobileSim: says which port it listens on, then sends a tick per cycle
to the one client that connects, and misbehaves as the test asks.

``FAKESIM_FAULTS`` (JSON) maps a run's map file, as ``FOLDER/NAME`` (its folder's name and
its stem, e.g. ``tuned/map1-s0``), to what each start of it does in turn: ``ok``,
``slow`` (a tick every four cycles' time), ``crash`` (a segmentation fault after 5
ticks), ``hang`` (silent after 5 ticks, socket open), ``refuse`` (says it listens but
does not), ``nostart`` (says nothing, waits) or ``exit`` (an error at once). Starts are
counted in files beside the map.
``FAKESIM_TICK_S`` is the cycle (default 0.01 s).
"""

import json
import os
import signal
import socket
import sys
import time
from pathlib import Path


def behaviour(map_file: Path) -> str:
    plan = json.loads(os.environ.get("FAKESIM_FAULTS", "{}"))
    key = f"{map_file.parent.name}/{map_file.stem}"
    attempt = 0
    while True:
        try:
            os.close(os.open(f"{map_file}.start{attempt}", os.O_CREAT | os.O_EXCL))
            break
        except FileExistsError:
            attempt += 1
    steps = plan.get(key, [])
    return steps[attempt] if attempt < len(steps) else "ok"


def main() -> None:
    args = sys.argv[1:]
    map_file = Path(args[args.index("-m") + 1])
    port = int(args[args.index("-p") + 1])
    tick = float(os.environ.get("FAKESIM_TICK_S", "0.01"))
    mode = behaviour(map_file)
    if mode == "slow":
        tick *= 4
    if mode == "nostart":
        time.sleep(3600)
    if mode == "exit":
        print("MobileSim: error: could not load the map", flush=True)
        sys.exit(1)
    server = socket.socket()
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", port))
    if mode == "refuse":
        server.close()
    else:
        server.listen(1)
    print(f"Ready for a client to connect on TCP port {port}", flush=True)
    if mode == "refuse":
        time.sleep(3600)
    client, _ = server.accept()
    sent = 0
    while True:
        if mode in ("crash", "hang") and sent == 5:
            print(f"fake MobileSim: {mode} after {sent} ticks", flush=True)
            if mode == "crash":
                os.kill(os.getpid(), signal.SIGSEGV)
            time.sleep(3600)
        try:
            client.sendall(b"tick\n")
        except OSError:
            return  # the client left
        sent += 1
        time.sleep(tick)


if __name__ == "__main__":
    main()
