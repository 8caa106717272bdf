"""Procedural rooms: reproducible, valid maps with the features they promise."""

import numpy as np
import pytest

from mjxbot import world
from mjxbot.errors import InputError
from mjxbot.maps import rooms
from mjxbot.robot import models

PEOPLEBOT = models.builtin(models.DEFAULT)


def test_rooms_are_reproducible_and_differ_between_seeds():
    a, b = rooms.rooms("random:6", 3), rooms.rooms("random:6", 3)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.walls_mm, y.walls_mm)
        np.testing.assert_array_equal(x.starts, y.starts)
    other = rooms.rooms("random:6", 4)
    assert not all(np.array_equal(x.walls_mm, y.walls_mm) for x, y in zip(a, other))


def test_rooms_have_walls_obstacles_angles_and_room_to_drive():
    drawn = rooms.rooms("random:24", 0)
    angles, obstacles = set(), 0
    for m in drawn:
        x0, y0, x1, y1 = m.bounds_mm
        assert 5000 <= x1 - x0 <= 13000 and 4000 <= y1 - y0 <= 10000
        free = world.map_geometry(m, PEOPLEBOT).free_mm
        assert len(free) > 500  # free space reachable from the starts
        d = m.walls_mm[:, 2:] - m.walls_mm[:, :2]
        angles |= set(np.round(np.degrees(np.arctan2(d[:, 1], d[:, 0])) % 90).astype(int))
        # obstacle corners lie at least 1.6 m inside the room's bounding box; the room's
        # own outline at most 0.9 m (its bent sides)
        inner = ((m.walls_mm[:, [0, 2]] > x0 + 1200) & (m.walls_mm[:, [0, 2]] < x1 - 1200)
                 & (m.walls_mm[:, [1, 3]] > y0 + 1200) & (m.walls_mm[:, [1, 3]] < y1 - 1200))
        obstacles += bool(inner.all(axis=1).any())
        # Free cells lie inside the walls' bounding box, starts among them.
        assert ((free >= [x0, y0]) & (free <= [x1, y1])).all()
    assert obstacles >= 6  # some rooms have obstacles
    assert len(angles - {0}) >= 10  # walls that are not axis-aligned


@pytest.mark.parametrize("spec", ["random:0", "random:x", "random:", "random:5000"])
def test_bad_random_specs_are_refused(spec):
    with pytest.raises(InputError, match="random:N"):
        rooms.rooms(spec, 0)
