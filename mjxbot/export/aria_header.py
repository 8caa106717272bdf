"""The ARIA header format: a gains file as C++ constants for its controller's ARIA code
(each controller writes its own; `mjxbot.controllers.Controller.header`)."""

from __future__ import annotations

from pathlib import Path

from mjxbot import controllers, files, gains


def aria_header(chosen: gains.GainsFile, source: str) -> str:
    record = chosen.record
    notes = {"source": source, "command": record.get("command", "unknown"),
             "created": record.get("created", "unknown"),
             "robot": chosen.robot or "any (the gains name none)"}
    return controllers.get(chosen.controller).header(chosen.gains, notes)


def write_aria_header(path: Path, chosen: gains.GainsFile, source: str) -> None:
    files.write_atomic(path, aria_header(chosen, source).encode("utf-8"))
