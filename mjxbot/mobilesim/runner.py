"""MobileSim + controller pairs, all in parallel, headless, each pair on its own port.

One Xvfb serves every MobileSim (``--nogui`` still opens a display). Each run starts
MobileSim on a free TCP port with its map, waits until MobileSim says which port it
listens on (it moves to another if the one asked for is taken), then starts the controller
against it. Runs are real time: 600 s of robot time takes 10 minutes however many run at
once, each pair using under 1 % of a core.

A run whose simulator crashes, hangs (its log stops growing for `HANG_TIMEOUT_S`),
refuses the client its port or never starts, or whose client exits early, is started once
more on a port no other run had; the first attempt's files move to ``failed/``. A run that
fails twice is reported with the last lines of both processes' output.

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
CONNECT_TIMEOUT_S = 30.0  # from the client's start to its first logged line
HANG_TIMEOUT_S = 10.0  # a run whose log stops growing for this long has hung
PROBE_HANG_S = 30.0  # the probes log a line per pose or experiment, seconds apart
ATTEMPTS = 2  # a failed run is started once more, on another port
TAIL_LINES = 3  # lines of each process's output a failure report quotes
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
    hang_s: float | None = None  # silence of the log after which the run has hung
    #                              (None: HANG_TIMEOUT_S)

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
    error: str | None = None  # why the run failed, if it did (its last attempt's reason)
    attempts: int = 0  # times it was started (0: a complete log reused)
    failures: list[str] = dataclasses.field(default_factory=list)  # each failed attempt's
    tail: list[str] = dataclasses.field(default_factory=list)  # last output of the last one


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


class _Ports:
    """Free blocks of ``PORT_STRIDE`` TCP ports from ``FIRST_PORT`` on, each handed out
    once: a retried run gets a port no other run of the session had."""

    def __init__(self):
        self.next = FIRST_PORT

    def take(self) -> int:
        while self.next <= 65000:
            port, self.next = self.next, self.next + PORT_STRIDE
            if all(_port_free(port + k) for k in range(PORT_STRIDE)):
                return port
        raise InputError(f"no free TCP ports left from {FIRST_PORT} on")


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


def _tail(path: Path, skip: tuple[str, ...] = ()) -> list[str]:
    """The last `TAIL_LINES` non-empty lines of a process's output (none if it has none),
    leaving out lines that start with ``skip``."""
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return []
    lines = [line.strip()[-200:] for line in text.splitlines()
             if line.strip() and not line.startswith(skip)]
    return lines[-TAIL_LINES:]


# The controller's own chatter, each state change: no help in saying why a run failed.
_FSM_LINES = ("Wandering", "Following", "Obstacle", "Turning")


class _Attempt:
    """One start of a run: the simulator on its port, then, once it listens, the client;
    `poll` follows it until it finished or failed."""

    def __init__(self, tools: Toolchain, spec: RunSpec, port: int, children: _Children,
                 env: dict):
        self.tools, self.spec, self.children, self.env = tools, spec, children, env
        spec.log.parent.mkdir(parents=True, exist_ok=True)
        self.sim_output = spec.log.with_suffix(".mobilesim.txt")
        self.client_output = spec.log.with_suffix(".controller.txt")
        self.client_output.unlink(missing_ok=True)
        self.sim = children.start(tools.simulator_args(spec.map_file.resolve(), port,
                                                       spec.robot), env, self.sim_output)
        self.client: subprocess.Popen | None = None
        self.port = port
        self.deadline = time.monotonic() + START_TIMEOUT_S
        self.cycles, self.offset = 0, 0

    def poll(self, now: float) -> str | None:
        """None while the run goes on; '' once it finished; else why it failed."""
        name = self.tools.simulator_name
        if self.client is None:
            found = READY.search(self.sim_output.read_text(errors="replace"))
            if found:
                self.port = int(found.group(1))
                self.spec.log.unlink(missing_ok=True)
                self.client = self.children.start(self.spec.client_args(self.port), self.env,
                                                  self.client_output)
                self.deadline = now + CONNECT_TIMEOUT_S
            elif self.sim.poll() is not None:
                return f"{name} exited with code {self.sim.returncode} before it opened a port"
            elif now > self.deadline:
                return f"{name} did not open a port within {START_TIMEOUT_S:g} s"
            return None
        hang_s = self.spec.hang_s or HANG_TIMEOUT_S
        if self._count():
            self.deadline = now + hang_s
        code = self.client.poll()
        if code is not None:
            self._count()
            if code == 0 and self.cycles >= self.spec.cycles:
                return ""
            if self.sim.poll() is not None:
                return (f"{name} exited with code {self.sim.returncode} after "
                        f"{self.cycles} cycles")
            return f"the client exited with code {code} after {self.cycles} cycles"
        if self.sim.poll() is not None:
            return f"{name} exited with code {self.sim.returncode} after {self.cycles} cycles"
        if now > self.deadline:
            if self.cycles == 0:
                return (f"nothing logged within {CONNECT_TIMEOUT_S:g} s of the client's "
                        f"start (on port {self.port})")
            return (f"no cycle logged for {hang_s:g} s after {self.cycles} "
                    f"cycles ({name} hung?)")
        return None

    def _count(self) -> bool:
        """Adds the lines logged since the last call (follows the file); whether any."""
        try:
            with open(self.spec.log, "rb") as f:
                f.seek(self.offset)
                chunk = f.read()
        except FileNotFoundError:
            return False
        complete = chunk[: chunk.rfind(b"\n") + 1]
        self.offset += len(complete)
        added = sum(1 for line in complete.splitlines() if line[:1].isdigit())
        self.cycles += added
        return added > 0

    def stop(self) -> None:
        if self.client is not None:
            _Children.end(self.client)
        _Children.end(self.sim)

    def tail(self) -> list[str]:
        """The last lines of the simulator's and the client's output."""
        return ([f"{self.tools.simulator_name}: {line}" for line in _tail(self.sim_output)]
                + [f"client: {line}" for line in _tail(self.client_output, _FSM_LINES)])

    def keep(self, number: int) -> None:
        """Moves this attempt's log and outputs into ``failed/`` beside the log, as
        LOG.tryN.*, so that the next attempt starts clean and this one stays readable."""
        folder = self.spec.log.parent / "failed"
        folder.mkdir(exist_ok=True)
        stem = self.spec.log.stem  # the outputs are named after the log
        for path in (self.spec.log, self.sim_output, self.client_output):
            if path.exists():
                path.replace(folder / f"{stem}.try{number}{path.name[len(stem):]}")


def run_all(tools: Toolchain, specs: list[RunSpec],
            progress: Callable[[float], None] | None = None) -> list[RunStatus]:
    """Runs every spec at once; ``progress(robot_seconds)`` after each poll.

    A run that fails (its simulator crashed, hung, refused its port or never started; its
    client exited early) is started once more on another port; one that fails twice is
    reported in its status with the last lines of both processes' output. Returns one
    status per spec. A KeyboardInterrupt (Ctrl-C or SIGTERM) stops every process started
    here and is re-raised; the logs written so far stay.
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
            ports = _Ports()
            attempts = [_Attempt(tools, spec, ports.take(), children, env) for spec in specs]
            for status in statuses:
                status.attempts = 1
            _follow(attempts, statuses, progress, lambda spec: _Attempt(
                tools, spec, ports.take(), children, env))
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


def _follow(attempts: list[_Attempt], statuses: list[RunStatus],
            progress: Callable[[float], None] | None,
            again: Callable[[RunSpec], _Attempt]) -> None:
    """Polls every run until each finished or failed twice; a failed one starts again."""
    while not all(s.done for s in statuses):
        time.sleep(POLL_S)
        now = time.monotonic()
        for k, (attempt, status) in enumerate(zip(attempts, statuses)):
            if status.done:
                continue
            outcome = attempt.poll(now)
            status.cycles = attempt.cycles
            if outcome is None:
                continue
            attempt.stop()
            if outcome == "":
                status.done = True
                continue
            status.tail = attempt.tail()
            status.failures.append(outcome)
            if status.attempts < ATTEMPTS:
                attempt.keep(status.attempts)
                attempts[k] = again(status.spec)
                status.attempts += 1
                status.cycles = 0
            else:
                status.error = (outcome if status.attempts == 1 else
                                f"failed {status.attempts} times; the last: {outcome}")
                status.done = True
        if progress is not None:
            progress(sum(s.cycles for s in statuses) * CONTROL_PERIOD_S)
