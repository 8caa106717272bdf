"""A stand-in for the ARIA controller that mjxbot builds: connects to the (fake)
simulator's port and, for each tick it receives, writes the next cycle of a real
MobileSim log (``FAKESIM_LOG``) to its own log, in the controller's format, with its
command line's notes and the gains of the header it was "built" with
(``--gains-header``, the seed controller's) or given (``-mjxbotParam``).

A refused connection, or one that closes before the last cycle, exits 1 as ARIA's
client does when it loses the robot.
"""

import os
import re
import socket
import sys
from pathlib import Path

SEED_NAMES = {"P_GAIN": "p", "I_GAIN": "i", "D_GAIN": "d", "I_MIN": "i_min",
              "I_MAX": "i_max"}


def options(args: list[str]) -> dict:
    out = {"param": [], "header": [], "gains_header": None}
    k = 0
    while k < len(args):
        flag = args[k]
        if flag == "-mjxbotParam":
            out["param"].append((args[k + 1], args[k + 2]))
            k += 3
            continue
        value = args[k + 1]
        if flag == "-mjxbotHeader":
            out["header"].append(value)
        else:
            out[flag.lstrip("-").replace("-", "_")] = value
        k += 2
    return out


def gains(opts: dict) -> str:
    if opts["param"]:
        return " ".join(f"{name}={value}" for name, value in opts["param"])
    text = Path(opts["gains_header"]).read_text() if opts["gains_header"] else ""
    found = re.findall(r"const double MJXBOT_(\w+) = ([^;]+);", text)
    values = {SEED_NAMES[name]: value for name, value in found if name in SEED_NAMES}
    if len(values) != len(SEED_NAMES):
        values = {"p": "0.02", "i": "0.0", "d": "2.0", "i_min": "0.0", "i_max": "0.0"}
    return " ".join(f"{name}={value}" for name, value in values.items())


def main() -> None:
    opts = options(sys.argv[1:])
    template = Path(os.environ["FAKESIM_LOG"]).read_text().splitlines()
    columns = next(line for line in template if line.startswith("# columns:"))
    rows = [line.split(" ", 1)[1] for line in template if line[:1].isdigit()]
    cycles = int(opts["mjxbotCycles"])
    try:
        sock = socket.create_connection((opts["rh"], int(opts["rrtp"])), timeout=5)
    except OSError as err:
        print(f"Could not connect to the simulator: {err}", flush=True)
        sys.exit(1)
    sock.settimeout(None)
    stream = sock.makefile("rb")
    with open(opts["mjxbotLog"], "w") as log:
        log.write("# mjxbot-mobilesim-log 2\n")
        log.write(f"# gains: {gains(opts)}\n")
        for note in opts["header"]:
            log.write(f"# {note}\n")
        log.write(columns + "\n")
        log.flush()
        for cycle in range(cycles):
            if not stream.readline():
                print(f"Lost the connection to the robot after {cycle} cycles", flush=True)
                sys.exit(1)
            log.write(f"{cycle} {rows[cycle % len(rows)]}\n")
            log.flush()
        log.write(f"# end: {cycles} cycles\n")


if __name__ == "__main__":
    main()
