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
