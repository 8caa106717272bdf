"""Finding ARIA, MobileSim, Xvfb and g++, and building a controller's C++ against ARIA.

ARIA is a folder with ``include/`` (``Aria.h`` directly, as the official package installs
it, or under ``include/Aria/`` as AriaCoda builds it) and ``lib/libAria.so``. MobileSim is
its executable; the folder holding it must also hold ``PioneerRobotModels.world.inc``.
Both are looked for where given (``--aria``, ``--mobilesim``), then in the environment
(``ARIA``, ``MOBILESIM``: the folders, as ARIA's and MobileSim's own builds name them), then
where the official packages install them (``/usr/local/Aria``, ``/usr/local/MobileSim``).
Xvfb and g++ are looked for on ``PATH``.

With ``MJXBOT_HIDE_TOOLS=1`` in the environment nothing is found but what is given: the
environment, ``PATH`` and /usr/local are not looked in, as on a machine without any of them
(``.ci/run`` runs the MobileSim tests so, to prove that they pass or skip there).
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

from mjxbot.errors import InputError

OFFICIAL_ARIA = Path("/usr/local/Aria")
OFFICIAL_MOBILESIM = Path("/usr/local/MobileSim")
CONTROLLER_MAIN = "mobilesim_controller.cpp"
HEADERS = ("wanderAndAvoid.h", "robustFollow.h", "mjxbot_sim.h", "linux_prelude.h")
HIDE = "MJXBOT_HIDE_TOOLS"
INSTALL_HINT = ("build both from source with shared/mobilesim/build.sh DIR, or install "
                "the official packages")


@dataclasses.dataclass(frozen=True)
class Toolchain:
    """Where everything a MobileSim run needs lives."""

    aria: Path  # ARIA's folder
    mobilesim: Path  # the MobileSim executable
    xvfb: Path
    gxx: Path

    @property
    def mobilesim_dir(self) -> Path:
        """The folder MobileSim reads its robot models from (its MOBILESIM variable)."""
        return self.mobilesim.parent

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
            raise InputError(f"--aria {given}: no ARIA there (expected include/Aria.h or "
                             f"include/Aria/Aria.h and lib/libAria.so); {INSTALL_HINT}")
        return folder.resolve()
    candidates = [] if hidden(environ) else [
        *([Path(environ["ARIA"])] if environ.get("ARIA") else []), OFFICIAL_ARIA]
    for folder in candidates:
        if _aria_ok(folder):
            return folder.resolve()
    looked = ", ".join(str(c) for c in candidates) or f"nowhere: {HIDE}=1"
    raise InputError(f"ARIA not found (looked in {looked}; give --aria DIR or set ARIA); "
                     f"{INSTALL_HINT}")


def _mobilesim_ok(exe: Path) -> bool:
    return (exe.is_file() and os.access(exe, os.X_OK)
            and (exe.parent / "PioneerRobotModels.world.inc").is_file())


def find_mobilesim(given: str | None, environ: Mapping[str, str]) -> Path:
    """MobileSim's executable: ``given``, else in ``$MOBILESIM``, on PATH, /usr/local."""
    if given:
        exe = Path(given).expanduser()
        if exe.is_dir():
            exe = exe / "MobileSim"
        if not _mobilesim_ok(exe):
            raise InputError(f"--mobilesim {given}: not a MobileSim executable with "
                             f"PioneerRobotModels.world.inc beside it; {INSTALL_HINT}")
        return exe.resolve()
    candidates = []
    if not hidden(environ):
        if environ.get("MOBILESIM"):
            candidates.append(Path(environ["MOBILESIM"]) / "MobileSim")
        on_path = which("MobileSim", environ)
        if on_path:
            candidates.append(on_path.resolve())
        candidates.append(OFFICIAL_MOBILESIM / "MobileSim")
    for exe in candidates:
        if _mobilesim_ok(exe):
            return exe.resolve()
    looked = ", ".join(str(c) for c in candidates) or f"nowhere: {HIDE}=1"
    raise InputError(f"MobileSim not found (looked for {looked}; give --mobilesim PATH or "
                     f"set MOBILESIM); {INSTALL_HINT}")


def find(aria: str | None = None, mobilesim: str | None = None,
         environ: Mapping[str, str] | None = None) -> Toolchain:
    """Everything a MobileSim run needs, or one `InputError` naming the first missing.

    ARIA, then MobileSim (each where given, else where looked for), then g++ and Xvfb: a
    wrong ``--aria`` or ``--mobilesim`` is named whatever else is missing."""
    environ = os.environ if environ is None else environ
    aria_dir = find_aria(aria, environ)
    mobilesim_exe = find_mobilesim(mobilesim, environ)
    gxx = which("g++", environ)
    if gxx is None:
        raise InputError("g++ not found: the report's controller is C++ (install g++, "
                         "e.g. apt-get install g++)")
    xvfb = which("Xvfb", environ)
    if xvfb is None:
        raise InputError("Xvfb not found: MobileSim needs a display even with --nogui "
                         "(install it, e.g. apt-get install xvfb)")
    return Toolchain(aria=aria_dir, mobilesim=mobilesim_exe, xvfb=xvfb, gxx=gxx)


def _source_dir():
    return resources.files("mjxbot") / "aria_cpp"


def _build(tools: Toolchain, build_dir: Path, name: str, sources: tuple[str, ...],
           gains_header: Path | None = None, defines: tuple[str, ...] = ()) -> Path:
    """A program of ``sources`` linked against ARIA, cached by content."""
    src_dir = _source_dir()
    digest = hashlib.sha256(str(tools.aria).encode() + " ".join(defines).encode())
    for source in sources + HEADERS:
        digest.update((src_dir / source).read_bytes())
    if gains_header is not None:
        digest.update(gains_header.read_bytes())
    exe = Path(build_dir).resolve() / f"{name}-{digest.hexdigest()[:12]}"
    if exe.exists():
        return exe
    exe.parent.mkdir(parents=True, exist_ok=True)
    with resources.as_file(src_dir) as src:
        command = [str(tools.gxx), "-O2", "-std=c++14", "-include",
                   str(src / "linux_prelude.h"), f"-I{src}", *tools.include_flags()]
        if gains_header is not None:
            command.append(f'-DMJXBOT_GAINS_HEADER="{Path(gains_header).resolve()}"')
        command += [f"-D{define}" for define in defines]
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


def build_controller(tools: Toolchain, build_dir: Path, source: str,
                     define: str | None = None, gains_header: Path | None = None) -> Path:
    """A controller's C++ (``source`` in aria_cpp/, compiled with ``define``) in the
    MobileSim program, linked against ARIA, with the parameters of an `mjxbot export`
    header compiled in (or the controller's own defaults without one)."""
    return _build(tools, build_dir, f"controller-{Path(source).stem}",
                  (CONTROLLER_MAIN, source), gains_header, (define,) if define else ())


def build_probe(tools: Toolchain, build_dir: Path) -> Path:
    """The sonar probe (``aria_cpp/mobilesim_probe.cpp``) linked against ARIA."""
    return _build(tools, build_dir, "probe", ("mobilesim_probe.cpp",))
