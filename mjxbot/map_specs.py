"""Maps as a user names them: built-in names, map files and ``random:N``, comma-separated,
loaded and checked (each map's notes are warnings)."""

from __future__ import annotations

import warnings

from mjxbot import maps, world
from mjxbot.errors import InputError


def load_maps(spec: str, seed: int = 0) -> list[maps.Map]:
    """Comma-separated built-in names, map files and ``random:N`` (rooms drawn from seed)."""
    from mjxbot import rooms

    names = [s.strip() for s in spec.split(",") if s.strip()]
    if not names:
        raise InputError("no maps given")
    loaded = []
    for name in names:
        loaded += rooms.rooms(name, seed) if rooms.is_spec(name) else [maps.load_map(name)]
    for m in loaded:
        for note in m.notes:
            warnings.warn(note, stacklevel=1)
        world.geometry(m)  # checks the starts and the free space around them
    seen = set()
    for m in loaded:
        if m.name in seen:
            raise InputError(f"map '{m.name}' is given twice")
        seen.add(m.name)
    return loaded
