"""Finding ARIA, the simulator (MobileSim or AMRISim), Xvfb and g++, and building a
controller's C++ against ARIA.

ARIA is a folder with ``include/`` (``Aria.h`` directly, as the official package installs
it, or under ``include/Aria/`` as AriaCoda builds it) and ``lib/libAria.so``. The simulator
is an executable whose folder also holds ``PioneerRobotModels.world.inc``: MobileSim 0.9.8
or AMRISim, its continuation (the same Stage core and ARIA protocol, other command-line
flags: `Toolchain.simulator_args`). Both are looked for where given (the ``aria``
and ``mobilesim`` settings), then in the environment (``ARIA``, ``MOBILESIM``, ``AMRISIM``: the
folders, as their own builds name them), on PATH, then where the official packages install
them (``/usr/local/Aria``, ``/usr/local/MobileSim``, ``/usr/local/AMRISim``). Which
simulator an executable is, is told by its name (unless the ``simulator`` setting says).
Xvfb and g++ are looked for on ``PATH``.

With ``MJXBOT_HIDE_TOOLS=1`` in the environment nothing is found but what is given: the
environment, ``PATH`` and /usr/local are not looked in, as on a machine without any of them
(``.ci/run`` runs the tests that look for them so, to prove that they pass or skip there).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import shutil
import subprocess
from collections.abc import Mapping
from importlib import resources
from pathlib import Path

from mjxbot.controllers.base import Twin
from mjxbot.errors import InputError, SettingError
from mjxbot.robot import models

OFFICIAL_ARIA = Path("/usr/local/Aria")
OFFICIAL_MOBILESIM = Path("/usr/local/MobileSim")
OFFICIAL_AMRISIM = Path("/usr/local/AMRISim")
SIMULATORS = ("mobilesim", "amrisim")
# Per simulator: executable name, environment variable naming its folder, install folder.
_SIM_NAMES = {"mobilesim": ("MobileSim", "MOBILESIM", OFFICIAL_MOBILESIM),
              "amrisim": ("AMRISim", "AMRISIM", OFFICIAL_AMRISIM)}
CONTROLLER_MAIN = "mobilesim_controller.cpp"
HEADERS = ("wanderAndAvoid.h", "seedFsm.h", "robustFollow.h", "fixedFollow.h", "laserFollow.h",
           "mjxbot_sim.h", "linux_prelude.h", "twin.h")
HIDE = "MJXBOT_HIDE_TOOLS"
INSTALL_HINT = ("build both from source with shared/mobilesim/build.sh DIR (AMRISim: "
                "scripts/build_amrisim.sh DIR ARIA_DIR), or install the official packages")


@dataclasses.dataclass(frozen=True)
class Toolchain:
    """Where everything a MobileSim run needs lives."""

    aria: Path  # ARIA's folder
    mobilesim: Path  # the simulator's executable (MobileSim or AMRISim)
    xvfb: Path
    gxx: Path
    simulator: str = "mobilesim"  # which of SIMULATORS the executable is

    @property
    def mobilesim_dir(self) -> Path:
        """The folder the simulator reads its robot models from (its MOBILESIM or
        AMRISIM variable)."""
        return self.mobilesim.parent

    @property
    def simulator_name(self) -> str:
        return _SIM_NAMES[self.simulator][0]

    def simulator_env(self) -> dict[str, str]:
        """The environment variable that tells the simulator where its models are."""
        return {_SIM_NAMES[self.simulator][1]: str(self.mobilesim_dir)}

    def simulator_args(self, map_file: Path, port: int, robot: str = models.DEFAULT
                       ) -> list[str]:
        """The headless command line of one simulated robot on ``port``: the simulator's
        model ``robot`` (its ``-r``; the PeopleBot-SH by default).

        AMRISim takes the same flags as MobileSim apart from two: ``--noninteractive``
        (no dialog may wait for a click), and a name for each ``-r`` robot (an unnamed
        one stops on an assertion in its ``main.cc``)."""
        common = ["--nogui", "--no-network-discovery", "--no-crash-handler"]
        if self.simulator == "amrisim":
            return [str(self.mobilesim), *common, "--noninteractive", "-r",
                    f"{robot}:robot", "-m", str(map_file), "-p", str(port)]
        return [str(self.mobilesim), *common, "-r", robot, "-m", str(map_file),
                "-p", str(port)]

    def include_flags(self) -> list[str]:
        include = self.aria / "include"
        return [f"-I{include}", f"-I{include / 'Aria'}"]


def hidden(environ: Mapping[str, str] | None = None) -> bool:
    """Whether the environment asks for every tool to be looked for as if absent."""
    environ = os.environ if environ is None else environ
    return environ.get(HIDE) == "1"


def which(name: str, environ: Mapping[str, str] | None = None) -> Path | None:
    """The program ``name`` on the environment's ``PATH`` (none while tools are hidden)."""
    environ = os.environ if environ is None else environ
    if hidden(environ):
        return None
    found = shutil.which(name, path=environ.get("PATH", os.defpath))
    return Path(found) if found else None


def _aria_ok(folder: Path) -> bool:
    include = folder / "include"
    has_header = (include / "Aria.h").is_file() or (include / "Aria" / "Aria.h").is_file()
    return has_header and (folder / "lib" / "libAria.so").exists()


def find_aria(given: str | None, environ: Mapping[str, str]) -> Path:
    """ARIA's folder: ``given``, else ``$ARIA``, else /usr/local/Aria."""
    if given:
        folder = Path(given).expanduser()
        if not _aria_ok(folder):
            raise SettingError("aria", "no ARIA there (expected include/Aria.h or "
                               f"include/Aria/Aria.h and lib/libAria.so); {INSTALL_HINT}")
        return folder.resolve()
    candidates = [] if hidden(environ) else [
        *([Path(environ["ARIA"])] if environ.get("ARIA") else []), OFFICIAL_ARIA]
    for folder in candidates:
        if _aria_ok(folder):
            return folder.resolve()
    looked = ", ".join(str(c) for c in candidates) or f"nowhere: {HIDE}=1"
    raise InputError(f"ARIA not found (looked in {looked}; give `aria` DIR or set ARIA); "
                     f"{INSTALL_HINT}")


def _mobilesim_ok(exe: Path) -> bool:
    return (exe.is_file() and os.access(exe, os.X_OK)
            and (exe.parent / "PioneerRobotModels.world.inc").is_file())


def detect_simulator(exe: Path) -> str:
    """Which simulator an executable is, by its name (AMRISim's contains 'amrisim')."""
    return "amrisim" if "amrisim" in Path(exe).name.lower() else "mobilesim"


def find_mobilesim(given: str | None, environ: Mapping[str, str],
                   simulator: str | None = None) -> Path:
    """The simulator's executable: ``given``, else in ``$MOBILESIM`` / ``$AMRISIM``, on
    PATH, in /usr/local. ``simulator`` (one of SIMULATORS) limits the search to one; by
    default MobileSim is looked for first, then AMRISim."""
    kinds = [simulator] if simulator else list(SIMULATORS)
    if given:
        exe = Path(given).expanduser()
        if exe.is_dir():
            found = [exe / _SIM_NAMES[k][0] for k in kinds if (exe / _SIM_NAMES[k][0]).exists()]
            exe = found[0] if found else exe / _SIM_NAMES[kinds[0]][0]
        if not _mobilesim_ok(exe):
            raise SettingError("mobilesim", "not a MobileSim or AMRISim executable with "
                               f"PioneerRobotModels.world.inc beside it; {INSTALL_HINT}")
        return exe.resolve()
    candidates = []
    for kind in kinds if not hidden(environ) else ():
        name, variable, official = _SIM_NAMES[kind]
        if environ.get(variable):
            candidates.append(Path(environ[variable]) / name)
        on_path = which(name, environ)
        if on_path:
            candidates.append(on_path.resolve())
        candidates.append(official / name)
    for exe in candidates:
        if _mobilesim_ok(exe):
            return exe.resolve()
    looked = ", ".join(str(c) for c in candidates) or f"nowhere: {HIDE}=1"
    first, *others = (_SIM_NAMES[k][0] for k in kinds)
    nor = "".join(f"nor {name}; " for name in others)
    raise InputError(f"{first} not found ({nor}looked for {looked}; give `mobilesim` PATH or set "
                     f"{' or '.join(_SIM_NAMES[k][1] for k in kinds)}); {INSTALL_HINT}")


def find(aria: str | None = None, mobilesim: str | None = None,
         environ: Mapping[str, str] | None = None, simulator: str | None = None
         ) -> Toolchain:
    """Everything a simulator run needs, or one `InputError` naming the first missing:
    ARIA, then the simulator (each where given, else where looked for), then g++ and Xvfb,
    so that a wrong ``aria`` or ``mobilesim`` is named whatever else is missing.
    ``simulator``: 'mobilesim' or 'amrisim' (default: told by the executable's name)."""
    environ = os.environ if environ is None else environ
    if simulator not in (None, "auto", *SIMULATORS):
        raise SettingError("simulator", f"expected one of auto, {', '.join(SIMULATORS)}")
    simulator = None if simulator == "auto" else simulator
    aria_dir = find_aria(aria, environ)
    exe = find_mobilesim(mobilesim, environ, simulator)
    gxx = which("g++", environ)
    if gxx is None:
        raise InputError("g++ not found: the report's controller is C++ (install g++, "
                         "e.g. apt-get install g++)")
    xvfb = which("Xvfb", environ)
    if xvfb is None:
        raise InputError("Xvfb not found: MobileSim needs a display even with --nogui "
                         "(install it, e.g. apt-get install xvfb)")
    return Toolchain(aria=aria_dir, mobilesim=exe, xvfb=xvfb, gxx=gxx,
                     simulator=simulator or detect_simulator(exe))


def _source_dir():
    return resources.files("mjxbot") / "aria_cpp"


def twin_flags(twin: Twin) -> list[str]:
    """What compiles a program that drives ``twin`` (aria_cpp/twin.h): its folder on the
    include path, its header and class, and its macro."""
    flags = [f"-I{twin.folder}", f'-DMJXBOT_TWIN_HEADER="{twin.header}"',
             f"-DMJXBOT_TWIN_CLASS={twin.cls}"]
    return flags + ([f"-D{twin.define}"] if twin.define else [])


def _build(tools: Toolchain, build_dir: Path, name: str, sources: tuple[str | Path, ...],
           gains_header: Path | None = None, twin: Twin | None = None) -> Path:
    """A program of ``sources`` (names in aria_cpp/, or paths) linked against ARIA,
    driving ``twin`` where given, cached by content."""
    src_dir = _source_dir()
    flags = twin_flags(twin) if twin is not None else []
    digest = hashlib.sha256(str(tools.aria).encode() + " ".join(flags).encode())
    inputs = [src_dir / n for n in sources + HEADERS]
    if twin is not None:
        inputs.append(twin.header)
    if gains_header is not None:
        inputs.append(gains_header)
    for source in inputs:
        digest.update(Path(source).read_bytes())
    exe = Path(build_dir).resolve() / f"{name}-{digest.hexdigest()[:12]}"
    if exe.exists():
        return exe
    exe.parent.mkdir(parents=True, exist_ok=True)
    with resources.as_file(src_dir) as src:
        command = [str(tools.gxx), "-O2", "-std=c++14", "-include",
                   str(src / "linux_prelude.h"), f"-I{src}", *tools.include_flags(), *flags]
        if gains_header is not None:
            command.append(f'-DMJXBOT_GAINS_HEADER="{Path(gains_header).resolve()}"')
        partial = exe.with_name(exe.name + ".partial")
        command += ["-o", str(partial), *(str(src / n) for n in sources),
                    f"-L{tools.aria / 'lib'}", "-lAria", "-lpthread", "-ldl", "-lrt",
                    f"-Wl,-rpath,{tools.aria / 'lib'}"]
        done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        first = next((line for line in done.stderr.splitlines() if "error" in line),
                     done.stderr.strip()[-300:])
        raise InputError(f"building {name} against ARIA in {tools.aria} failed: {first}")
    partial.replace(exe)
    return exe


def build_controller(tools: Toolchain, build_dir: Path, twin: Twin,
                     gains_header: Path | None = None) -> Path:
    """A controller's C++ twin in the MobileSim program (aria_cpp/mobilesim_controller.cpp),
    linked against ARIA, with the parameters of an `mjxbot export` header compiled in (or
    the controller's own defaults without one)."""
    return _build(tools, build_dir, f"controller-{twin.sources[-1].stem}",
                  (CONTROLLER_MAIN, *twin.sources), gains_header, twin)


def build_probe(tools: Toolchain, build_dir: Path) -> Path:
    """The sonar probe (``aria_cpp/mobilesim_probe.cpp``) linked against ARIA."""
    return _build(tools, build_dir, "probe", ("mobilesim_probe.cpp",))


def build_motion_probe(tools: Toolchain, build_dir: Path) -> Path:
    """The motion probe (``aria_cpp/mobilesim_motion_probe.cpp``) linked against ARIA."""
    return _build(tools, build_dir, "motion-probe", ("mobilesim_motion_probe.cpp",))


def build_laser_probe(tools: Toolchain, build_dir: Path) -> Path:
    """The laser probe (``aria_cpp/mobilesim_laser_probe.cpp``) linked against ARIA."""
    return _build(tools, build_dir, "laser-probe", ("mobilesim_laser_probe.cpp",))
