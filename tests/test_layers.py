"""The command line apart from the library: only mjxbot/cli/ parses, prints or names a
flag, the library never imports the command line, and every flag a setting error can name
exists."""

from __future__ import annotations

import argparse
import ast
import re
from pathlib import Path

from mjxbot import cli
from mjxbot.cli import flags
from mjxbot.errors import InputError, SettingError

ROOT = Path(__file__).resolve().parent.parent
LIBRARY = sorted(p for folder in ("mjxbot", "tuning") for p in (ROOT / folder).rglob("*.py")
                 if "cli" not in p.relative_to(ROOT).parts)


def _all_flags() -> set[str]:
    found = set()
    parsers = [cli.build_parser()]
    while parsers:
        parser = parsers.pop()
        for action in parser._actions:
            found |= {s for s in action.option_strings if s.startswith("--")}
            if isinstance(action, argparse._SubParsersAction):
                parsers += list(action.choices.values())
    return found - {"--help"}


def test_the_library_neither_prints_nor_parses_nor_names_a_flag():
    command_flags = _all_flags()
    named = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)")
    for path in LIBRARY:
        tree = ast.parse(path.read_text(), str(path))
        where = path.relative_to(ROOT)
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id != "print", f"{where}:{node.lineno} prints"
            if isinstance(node, ast.Import | ast.ImportFrom):
                modules = ([a.name for a in node.names] if isinstance(node, ast.Import)
                           else [node.module or ""])
                for module in modules:
                    assert module != "argparse", f"{where}:{node.lineno} imports argparse"
                    assert not module.startswith("mjxbot.cli"), (
                        f"{where}:{node.lineno} imports the command line")
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                shown = set(named.findall(node.value)) & command_flags
                assert not shown, f"{where}:{node.lineno} names {shown}"


def test_every_setting_flag_exists_and_errors_name_flags():
    assert set(flags.SETTING_FLAGS.values()) <= _all_flags()
    args = argparse.Namespace(aria="/nowhere", eval_seconds=0.05)
    assert flags.describe(SettingError("aria", "no ARIA there"), args) == (
        "--aria /nowhere: no ARIA there")
    assert flags.describe(SettingError("eval_seconds", "too short"), args) == (
        "--eval-seconds 0.05: too short")
    assert flags.describe(InputError("give `aria` DIR or set ARIA")) == (
        "give --aria DIR or set ARIA")
    assert flags.name_flags("`not_a_setting` stays") == "`not_a_setting` stays"


# --- the package layout ------------------------------------------------------------------

# mjxbot's packages in the data path's order: a module imports only from its own layer or
# those before it, and a layer's packages do not import each other.
LAYERS = (
    ("errors", "units", "files", "config", "provenance", "runtime"),
    ("robot",),
    ("maps",),
    ("world",),
    ("controllers",),
    ("metrics",),
    ("sim",),
    ("stats",),
    ("gains",),
    ("export",),
    ("tuning", "mobilesim"),
    ("bench", "parity"),
    ("cli",),
)
LAYER = {name: depth for depth, names in enumerate(LAYERS) for name in names}
BASE = set(LAYERS[0])


def _modules() -> dict[str, Path]:
    """Every module of the installed package ``mjxbot`` (tuning/ is mjxbot.tuning)."""
    found = {}
    for folder, package in (("mjxbot", "mjxbot"), ("tuning", "mjxbot.tuning")):
        for path in (ROOT / folder).rglob("*.py"):
            parts = list(path.relative_to(ROOT / folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join([package, *parts])] = path
    return found


def _imports(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Each module's imports of mjxbot modules (``from package import module`` names the
    module; ``from module import name`` the module)."""
    out = {}
    for name, path in modules.items():
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("mjxbot"):
                for alias in node.names:
                    full = f"{node.module}.{alias.name}"
                    targets.add(full if full in modules else node.module)
            elif isinstance(node, ast.Import):
                targets |= {a.name for a in node.names if a.name.startswith("mjxbot")}
        out[name] = targets - {name}
    return out


def _part(module: str) -> str:
    return module.split(".")[1]


def test_every_package_is_in_a_layer():
    assert {_part(m) for m in _modules() if m != "mjxbot"} == set(LAYER)


def test_no_module_imports_from_a_later_layer_or_a_sibling_package():
    for module, targets in _imports(_modules()).items():
        if module == "mjxbot":
            continue
        for target in targets:
            if target == "mjxbot":
                continue
            here, there = _part(module), _part(target)
            assert LAYER[there] <= LAYER[here], f"{module} imports {target}, a later layer"
            if LAYER[there] == LAYER[here] and here != there:
                assert here in BASE, f"{module} imports {target}, a sibling package"


def test_the_modules_import_no_circle():
    graph = _imports(_modules())
    done, active = set(), []

    def visit(module):
        if module in active:
            raise AssertionError("import circle: " + " -> ".join(
                [*active[active.index(module):], module]))
        if module in done or module not in graph:
            return
        active.append(module)
        for target in sorted(graph[module]):
            visit(target)
        active.pop()
        done.add(module)

    for module in sorted(graph):
        visit(module)


def test_only_mjxbot_is_installed():
    """`pip install .` puts the one top-level package into site-packages."""
    import tomllib

    setup = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert all(p == "mjxbot" or p.startswith("mjxbot.") for p in setup["packages"])
    assert all(p.startswith("mjxbot.") for p in setup["package-dir"])
    assert set(setup["packages"]) >= {m for m in _modules() if (
        _modules()[m].name == "__init__.py")}
