"""MobileSim + controller pairs, all in parallel, headless, each pair on its own port.

One Xvfb serves every MobileSim (``--nogui`` still opens a display). Each run starts
MobileSim on a free TCP port with its map, waits until MobileSim says which port it
listens on (it moves to another if the one asked for is taken), then starts the controller
against it. Runs are real time: 600 s of robot time takes 10 minutes however many run at
once, each pair using under 1 % of a core.

Every process is started in a session of its own, so a Ctrl-C at the terminal reaches only
mjxbot, which then stops the processes it started, and only those; logs of finished runs
stay. Output of each process goes to a file beside the run's log.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import re
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from mjxbot.config import CONTROL_PERIOD_S
from mjxbot.errors import InputError
from mjxbot.mobilesim.tools import Toolchain
from mjxbot.robot import models
from mjxbot.robot.model import RobotModel

# MobileSim says the first, AMRISim the second once its robot's port is open.
READY = re.compile(r"(?:Ready for a client to connect on|Listening on) TCP port (\d+)")
FIRST_PORT = 8101
PORT_STRIDE = 4  # MobileSim may take the next port if its own is briefly busy
START_TIMEOUT_S = 60.0  # MobileSim's start (it retries a busy port for a few seconds)
STALL_TIMEOUT_S = 30.0  # a controller that logs nothing for this long has failed
POLL_S = 0.5


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One MobileSim run of an ARIA client (the controller, or the sonar probe)."""

    name: str
    map_file: Path  # ARIA map with the start pose as its first RobotHome
    log: Path  # what the client writes, one line per cycle (or probe)
    cycles: int  # lines the client writes before it stops
    command: tuple[str, ...]  # the client and its own options
    robot: str = models.DEFAULT  # the simulator's robot model (its -r)
    robot_file: Path | None = None  # the user's model file that defines it, if any

    def client_args(self, port: int) -> list[str]:
        return [*self.command, "-rh", "localhost", "-rrtp", str(port)]


def model_file(robot: RobotModel) -> Path | None:
    """The user's model file that defines ``robot`` (None for MobileSim's own)."""
    return None if robot.source == models.BUILTIN_SOURCE else Path(robot.source)


def _user_models_home(specs: list[RunSpec], folder: Path) -> Path | None:
    """A home folder whose ``.MobileSim/include`` holds the runs' user model files (where
    MobileSim reads its users' models from), or None where every run is MobileSim's own."""
    model_files = sorted({spec.robot_file for spec in specs if spec.robot_file is not None})
    if not model_files:
        return None
    include = folder / "home" / ".MobileSim" / "include"
    if include.exists():
        shutil.rmtree(include)
    include.mkdir(parents=True)
    for k, path in enumerate(model_files):
        shutil.copyfile(path, include / f"{k}-{path.name}")
    return include.parents[1]


def controller_command(controller: Path, log: Path, cycles: int, srand: int | None = None,
                       gains: dict[str, float] | None = None,
                       notes: tuple[str, ...] = ()) -> tuple[str, ...]:
    """The controller's options: its log, its length, ``srand`` (None: rand()'s default
    seed, as in the report), parameters passed at run time by name (None: the compiled-in
    ones) and "key: value" notes for the log's header."""
    args = [str(Path(controller).resolve()), "-mjxbotLog", str(Path(log).resolve()),
            "-mjxbotCycles", str(cycles)]
    if srand is not None:
        args += ["-mjxbotSrand", str(srand)]
    for name, value in (gains or {}).items():
        args += ["-mjxbotParam", name, repr(float(value))]
    for note in notes:
        args += ["-mjxbotHeader", note]
    return tuple(args)


@dataclasses.dataclass
class RunStatus:
    spec: RunSpec
    cycles: int = 0
    done: bool = False
    error: str | None = None  # why the run failed, if it did


def _free_display() -> int:
    for number in range(90, 400):
        if not Path(f"/tmp/.X{number}-lock").exists() and not Path(
                f"/tmp/.X11-unix/X{number}").exists():
            return number
    raise InputError("no free X display number for Xvfb in :90..:399")


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


def _free_ports(n: int) -> list[int]:
    ports, port = [], FIRST_PORT
    while len(ports) < n:
        if port > 65000:
            raise InputError(f"no {n} free TCP ports from {FIRST_PORT} on")
        if all(_port_free(port + k) for k in range(PORT_STRIDE)):
            ports.append(port)
        port += PORT_STRIDE
    return ports


class _Children:
    """The processes a run of `run_all` started; `stop` ends them all."""

    def __init__(self):
        self.procs: list[subprocess.Popen] = []

    def start(self, args: list[str], env: dict, output: Path) -> subprocess.Popen:
        with open(output, "wb") as out:
            proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=out,
                                    stderr=subprocess.STDOUT, env=env,
                                    start_new_session=True, cwd=output.parent)
        self.procs.append(proc)
        return proc

    @staticmethod
    def end(proc: subprocess.Popen, grace_s: float = 2.0) -> None:
        if proc.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            proc.terminate()
        try:
            proc.wait(grace_s)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                proc.kill()
            proc.wait()

    def stop(self) -> None:
        for proc in self.procs:
            with contextlib.suppress(ProcessLookupError):
                if proc.poll() is None:
                    proc.terminate()
        deadline = time.monotonic() + 3.0
        for proc in self.procs:
            try:
                proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    proc.kill()
                proc.wait()


@contextlib.contextmanager
def _terminate_raises() -> Iterator[None]:
    """SIGTERM handled like Ctrl-C while runs are in flight."""

    def stop(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _wait_ready(proc: subprocess.Popen, output: Path) -> int:
    """The port MobileSim listens on, once it says so."""
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        text = output.read_text(errors="replace")
        found = READY.search(text)
        if found:
            return int(found.group(1))
        if proc.poll() is not None:
            last = (text.strip().splitlines() or ["no output"])[-1]
            raise RuntimeError(f"MobileSim exited ({proc.returncode}): {last[-200:]}")
        time.sleep(0.2)
    raise RuntimeError(f"MobileSim did not open a port within {START_TIMEOUT_S:g} s")


def _count_cycles(log: Path, status: RunStatus, offset: list[int]) -> None:
    """Adds the cycle lines written since the last call (follows the file)."""
    try:
        with open(log, "rb") as f:
            f.seek(offset[0])
            chunk = f.read()
    except FileNotFoundError:
        return
    complete = chunk[: chunk.rfind(b"\n") + 1]
    offset[0] += len(complete)
    status.cycles += sum(1 for line in complete.splitlines() if line[:1].isdigit())


def run_all(tools: Toolchain, specs: list[RunSpec],
            progress: Callable[[float], None] | None = None) -> list[RunStatus]:
    """Runs every spec at once; ``progress(robot_seconds)`` after each poll.

    Returns one status per spec. A KeyboardInterrupt (Ctrl-C or SIGTERM) stops every
    process started here and is re-raised; the logs written so far stay.
    """
    children = _Children()
    statuses = [RunStatus(spec) for spec in specs]
    display = _free_display()
    # ARIA finds the robot's parameter file (params/<subtype>.p) through $ARIA, as it does
    # in an installed ARIA; MobileSim finds its robot models through $MOBILESIM, and a
    # user's in $HOME/.MobileSim/include.
    env = {**os.environ, "DISPLAY": f":{display}", **tools.simulator_env(),
           "ARIA": str(tools.aria)}
    try:
        with _terminate_raises():
            first = specs[0].log.parent if specs else Path(".")
            first.mkdir(parents=True, exist_ok=True)
            home = _user_models_home(specs, first)
            if home is not None:
                env["HOME"] = str(home.resolve())
            xvfb = children.start([str(tools.xvfb), f":{display}", "-screen", "0",
                                   "320x240x16", "-nolisten", "tcp"], env,
                                  first / "xvfb.txt")
            _wait_display(display, xvfb)
            pairs = _start_pairs(tools, specs, statuses, children, env)
            _follow(pairs, statuses, progress)
    finally:
        children.stop()
    return statuses


def _wait_display(display: int, xvfb: subprocess.Popen) -> None:
    socket_path = Path(f"/tmp/.X11-unix/X{display}")
    deadline = time.monotonic() + 10.0
    while not socket_path.exists():
        if xvfb.poll() is not None or time.monotonic() > deadline:
            raise InputError(f"Xvfb could not start display :{display}")
        time.sleep(0.1)


def _start_pairs(tools, specs, statuses, children, env):
    """Starts MobileSim for every run, then each controller once its MobileSim is ready."""
    ports = _free_ports(len(specs))
    sims = []
    for spec, port in zip(specs, ports):
        spec.log.parent.mkdir(parents=True, exist_ok=True)
        output = spec.log.with_suffix(".mobilesim.txt")
        proc = children.start(tools.simulator_args(spec.map_file.resolve(), port,
                                                   spec.robot), env, output)
        sims.append((proc, output))
    pairs = []
    for spec, status, (sim, output) in zip(specs, statuses, sims):
        try:
            port = _wait_ready(sim, output)
        except RuntimeError as err:
            status.error, status.done = str(err), True
            pairs.append((sim, None, [0]))
            continue
        spec.log.unlink(missing_ok=True)
        controller = children.start(spec.client_args(port), env,
                                    spec.log.with_suffix(".controller.txt"))
        pairs.append((sim, controller, [0]))
    return pairs


def _follow(pairs, statuses, progress) -> None:
    """Polls the logs until every controller has exited."""
    last_growth = {id(s): time.monotonic() for s in statuses}
    while not all(s.done for s in statuses):
        time.sleep(POLL_S)
        now = time.monotonic()
        for (sim, controller, offset), status in zip(pairs, statuses):
            if status.done:
                continue
            before = status.cycles
            _count_cycles(status.spec.log, status, offset)
            if status.cycles > before:
                last_growth[id(status)] = now
            code = controller.poll()
            if code is not None:
                _count_cycles(status.spec.log, status, offset)
                status.done = True
                if code != 0 or status.cycles < status.spec.cycles:
                    status.error = _controller_failure(status, code)
                _Children.end(sim)
            elif now - last_growth[id(status)] > STALL_TIMEOUT_S:
                status.done = True
                status.error = (f"no cycle logged for {STALL_TIMEOUT_S:g} s (after "
                                f"{status.cycles} cycles)")
                _Children.end(controller)
                _Children.end(sim)
        if progress is not None:
            progress(sum(s.cycles for s in statuses) * CONTROL_PERIOD_S)


def _controller_failure(status: RunStatus, code: int) -> str:
    output = status.spec.log.with_suffix(".controller.txt")
    lines = [line for line in output.read_text(errors="replace").splitlines()
             if line.strip() and not line.startswith(("Wandering", "Following",
                                                      "Obstacle", "Turning"))]
    last = lines[-1][-200:] if lines else "no output"
    return f"the controller exited with {code} after {status.cycles} cycles: {last}"
