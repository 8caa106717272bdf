"""Maps at the scale MobileSim users have: tens of metres, tens of thousands of points.

A generated 50 m office floor (`office_map.py`: about 600 lines, 60,000 points), a 100 m
square with 100,000 points, and the real ARIA maps beside the project when they are there
(``../shared/fixtures``, and AriaCoda's ``maps/`` from its source archive).
"""

from __future__ import annotations

import tarfile
from pathlib import Path

import numpy as np
import pytest
from office_map import office_map_text

from mjxbot import controllers, maps, sim, units, world
from mjxbot.maps import raster
from mjxbot.robot import models
from mjxbot.sim import evaluate, replay

PEOPLEBOT = models.builtin(models.DEFAULT)

SHARED = Path(__file__).resolve().parents[2] / "shared"
CFG = sim.SimConfig()


@pytest.fixture(scope="module")
def office(tmp_path_factory) -> maps.Map:
    path = tmp_path_factory.mktemp("maps") / "office50.map"
    path.write_text(office_map_text(seed=3))
    return maps.load_map(str(path))


def test_a_50_m_office_with_60000_points_builds_what_a_cycle_reads_small(office):
    assert len(office.points_mm) == 60_000 and len(office.walls_mm) >= 500
    g = world.map_geometry(office, PEOPLEBOT)
    info = world.summary(office, g)
    assert 50.0 <= info["size_m"][0] < 50.1
    assert info["overfull_cells"] == 0
    # What a cycle looks at stays small whatever the map holds: a few hundred boxes at
    # most near the most crowded cell, out of tens of thousands.
    assert info["solids"] > 10_000 and info["solids_per_cell"] < 400
    assert info["surfaces_per_cell"] < 400
    assert info["bytes"] < 64 * 2**20
    # Every DATA point's cell is occupied, as MobileSim draws it.
    cells = raster.point_cells(units.mm_to_m(office.points_mm), g.grid.half)
    ii, jj = (cells - np.array(g.grid.origin)).T
    assert g.grid.occupied[ii, jj].all()
    # Free space reaches far from the home along the corridors.
    spread = np.ptp(g.free_mm, axis=0)
    assert (spread > 40_000).all()


def test_a_100_m_map_with_100000_points_loads(tmp_path):
    rng = np.random.default_rng(1)
    side = 100_000
    walls = ["0 0 100000 0", "100000 0 100000 100000", "100000 100000 0 100000",
             "0 100000 0 0"]
    points = rng.uniform(2000, side - 2000, (100_000, 2)).astype(int)
    text = ("2D-Map\nCairn: RobotHome 1000 50000 0 \"\" ICON \"home\"\nLINES\n"
            + "\n".join(walls) + "\nDATA\n" + "\n".join(f"{x} {y}" for x, y in points) + "\n")
    path = tmp_path / "big.map"
    path.write_text(text)
    m = maps.load_map(str(path))
    g = world.map_geometry(m, PEOPLEBOT)
    info = world.summary(m, g)
    assert info["points"] == 100_000 and info["grid_cells"][0] > 5000
    np.testing.assert_array_equal(m.points_mm, points)
    assert info["overfull_cells"] == 0 and len(g.free_mm) > 0
    assert info["bytes"] < 128 * 2**20


@pytest.mark.slow
def test_maps_of_very_different_sizes_batch_without_changing_each_other(office):
    """map1's robots alone and beside the office: the same cycles, bit for bit."""
    small = maps.load_map("map1")
    both = evaluate.Evaluator([small, office], CFG, 3, "mujoco")
    alone = evaluate.Evaluator([small], CFG, 3, "mujoco")
    gains = evaluate.gain_sets_of([controllers.SEED_GAINS])
    together = both.run(gains, 8.0, 5)
    single = alone.run(gains, 8.0, 5)
    np.testing.assert_array_equal(together["pose"][0, 0], single["pose"][0, 0])
    np.testing.assert_array_equal(together["rmse_mm"][0, 0], single["rmse_mm"][0, 0])
    w = world.build([small, office], PEOPLEBOT)
    # per robot, the index rows are as wide as the most crowded cell, not the wall count
    assert w.solid_index.shape[1] < len(w.solids.lo) / 40
    assert not together["overflow_cycles"].any() and not together["failure"].any()


def test_a_robot_drives_the_office_without_overflow(office):
    runner = replay.Replay(CFG, office, controllers.SEED_GAINS, 0)
    result, trace = runner.run(300)
    assert np.hypot(*np.ptp(trace.pose[:, :2], axis=0)) > 1.0  # it got somewhere in 30 s
    assert result["overflow_cycles"] == 0 and result["failure"] == 0


def _real_maps() -> list[Path]:
    found = sorted((SHARED / "fixtures").glob("*.map"))
    archive = SHARED / "vendor" / "AriaCoda-src.tar.gz"
    return found + ([archive] if archive.exists() else [])


@pytest.mark.parametrize("source", _real_maps() or [None],
                         ids=lambda p: p.name if p else "none")
def test_the_real_aria_maps_at_hand_load_and_drive(source, tmp_path):
    if source is None:
        pytest.skip(f"no real ARIA maps beside the project ({SHARED} is absent)")
    paths = [source]
    if source.name.endswith(".tar.gz"):
        with tarfile.open(source) as archive:
            members = [m for m in archive.getmembers()
                       if m.name.endswith(".map") and "/maps/" in m.name]
            archive.extractall(tmp_path, members=members, filter="data")
        paths = sorted(tmp_path.rglob("*.map"))
        assert paths, "AriaCoda's source has maps/"
    for path in paths:
        m = maps.load_map(str(path))
        g = world.map_geometry(m, PEOPLEBOT)
        assert g.overfull_cells == 0 and len(g.free_mm) > 100, path
        result, _ = replay.Replay(CFG, m, controllers.SEED_GAINS, 0).run(100)
        assert result["overflow_cycles"] == 0 and result["failure"] == 0, path
        assert np.isfinite(result["min_clearance_mm"]), path
