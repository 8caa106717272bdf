"""ROS map_server maps: reading every image kind and mode, the 20 mm resampling, starts,
errors, the exports both ways, a 4000 x 4000 map, and the ROS 2 parameter file."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from mjxbot import cli, controllers, gains, maps, sim, units, world
from mjxbot.errors import InputError
from mjxbot.maps import raster
from mjxbot.robot import models
from mjxbot.sim import evaluate

PEOPLEBOT = models.builtin(models.DEFAULT)

FREE, OCC, UNKNOWN = 254, 0, 205


def room_image(h: int = 90, w: int = 110) -> np.ndarray:
    """A room with 2-cell walls, a block and a pillar, unknown around it (row 0 the top)."""
    img = np.full((h, w), UNKNOWN, np.uint8)
    img[5:h - 5, 5:w - 5] = OCC
    img[7:h - 7, 7:w - 7] = FREE
    img[h // 4:h // 4 + h // 9, w // 5:w // 5 + w // 7] = OCC
    img[h * 2 // 3, w * 3 // 4] = OCC  # a pillar of one cell
    return img


def write_pgm(path: Path, img: np.ndarray, maxval: int = 255, ascii_: bool = False) -> None:
    h, w = img.shape
    comment = b"# CREATOR: map_saver.cpp 0.050 m/pix\n"
    if ascii_:
        body = "\n".join(" ".join(str(v) for v in row) for row in img).encode()
        path.write_bytes(b"P2\n" + comment + b"%d %d\n# a comment\n%d\n" % (w, h, maxval)
                         + body + b"\n")
    else:
        data = img.astype(">u2" if maxval > 255 else np.uint8).tobytes()
        path.write_bytes(b"P5\n" + comment + b"%d %d\n%d\n" % (w, h, maxval) + data)


def write_yaml(path: Path, image: str, **keys) -> Path:
    settings = {"image": image, "resolution": 0.05, "origin": [-1.0, -2.0, 0.0],
                "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196, **keys}
    settings = {k: v for k, v in settings.items() if v is not None}
    path.write_text(yaml.safe_dump(settings))
    return path


@pytest.fixture
def room(tmp_path) -> Path:
    write_pgm(tmp_path / "room.pgm", room_image())
    return write_yaml(tmp_path / "room.yaml", "room.pgm")


def occupied_cells(m: maps.Map) -> set[tuple[int, int]]:
    g = world.map_geometry(m, PEOPLEBOT).grid
    return {tuple(c) for c in (np.argwhere(g.occupied) + np.array(g.origin)).tolist()}


def brute_force_surface(blocked_xy: np.ndarray, origin, res: float) -> set[tuple[int, int]]:
    """Every 20 mm cell a blocked source cell overlaps (outside the image blocked too)
    that has a free 8-neighbour, by testing each cell's overlap directly."""
    pad = 3
    full = np.pad(blocked_xy, pad, constant_values=True)
    x0, y0 = origin[0] - pad * res, origin[1] - pad * res
    fi = np.arange(int(np.floor(x0 / 0.02)) - 1, int(np.ceil((x0 + full.shape[0] * res)
                                                              / 0.02)) + 1)
    fj = np.arange(int(np.floor(y0 / 0.02)) - 1, int(np.ceil((y0 + full.shape[1] * res)
                                                              / 0.02)) + 1)

    def overlapping(cells, start):  # source index range each fine cell overlaps
        lo = np.floor((cells * 0.02 - start) / res + 1e-6).astype(int)
        hi = np.ceil(((cells + 1) * 0.02 - start) / res - 1e-6).astype(int) - 1
        return lo, hi

    ilo, ihi = overlapping(fi, x0)
    jlo, jhi = overlapping(fj, y0)
    occ = np.zeros((len(fi), len(fj)), bool)
    for a in range(len(fi)):
        for b in range(len(fj)):
            i0, i1 = max(ilo[a], 0), min(ihi[a], full.shape[0] - 1)
            j0, j1 = max(jlo[b], 0), min(jhi[b], full.shape[1] - 1)
            inside = i0 <= i1 and j0 <= j1
            outside = ilo[a] < 0 or jlo[b] < 0 or ihi[a] >= full.shape[0] \
                or jhi[b] >= full.shape[1]
            occ[a, b] = outside or (inside and full[i0:i1 + 1, j0:j1 + 1].any())
    near_free = np.zeros_like(occ)
    free = ~occ
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            near_free[1:-1, 1:-1] |= free[1 + di:free.shape[0] - 1 + di,
                                          1 + dj:free.shape[1] - 1 + dj]
    keep = occ & near_free
    keep[[0, -1], :] = keep[:, [0, -1]] = False
    return {(int(fi[a]), int(fj[b])) for a, b in np.argwhere(keep)}


@pytest.mark.parametrize("res, origin", [(0.05, (-1.0, -2.0)), (0.013, (-0.237, 0.411)),
                                         (0.07, (0.01, -0.03))])
def test_every_occupied_cell_reaches_the_20_mm_grid(tmp_path, res, origin):
    img = room_image(round(2.4 / res), round(2.9 / res))  # a room of about 2 m x 2.5 m
    write_pgm(tmp_path / "r.pgm", img)
    m = maps.load_map(write_yaml(tmp_path / "r.yaml", "r.pgm", resolution=res,
                                 origin=[origin[0], origin[1], 0.0]))
    blocked = np.ascontiguousarray((img != FREE)[::-1].T)
    expected = brute_force_surface(blocked, origin, res)
    assert occupied_cells(m) == expected


def test_a_map_saver_map_loads_with_a_start_near_its_centre(room):
    m = maps.load_map(room)
    assert m.name == "room" and len(m.walls_mm) == 0 and len(m.points_mm) > 500
    x, y, th = m.starts[0]
    # The image's centre: x = -1 + 110 * 0.05 / 2, y = -2 + 90 * 0.05 / 2 (m).
    assert np.hypot(x - 1750, y - 250) < 300 and th == 0
    assert world.start_clearance_mm(m, PEOPLEBOT, x, y, th) > 0
    g = world.map_geometry(m, PEOPLEBOT)
    # Free space reaches the whole room (4.8 m x 3.8 m inside its walls).
    assert np.ptp(g.free_mm[:, 0]) > 3500 and np.ptp(g.free_mm[:, 1]) > 2500
    # The pillar (one 50 mm cell at column 82, row 60) covers 3 x 3 cells of 20 mm; the
    # middle one, which nothing can reach, is left out.
    cx, cy = -1.0 + 82.5 * 0.05, -2.0 + (90 - 60 - 0.5) * 0.05
    i, j = raster.cell_index(cx), raster.cell_index(cy)
    ring = {(i + di, j + dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)} - {(i, j)}
    cells = occupied_cells(m)
    assert ring <= cells and (i, j) not in cells
    assert any("unknown cell(s) are walls" in n for n in m.notes)


def test_image_kinds_and_modes_read_alike(tmp_path, room):
    from PIL import Image

    img = room_image()
    reference = occupied_cells(maps.load_map(room))
    variants = {}
    write_pgm(tmp_path / "a.pgm", img, ascii_=True)
    variants["ascii"] = write_yaml(tmp_path / "a.yaml", "a.pgm")
    write_pgm(tmp_path / "w.pgm", img.astype(np.int64) * 257, maxval=65535)
    variants["16 bit"] = write_yaml(tmp_path / "w.yaml", "w.pgm")
    write_pgm(tmp_path / "n.pgm", 255 - img)
    variants["negate"] = write_yaml(tmp_path / "n.yaml", "n.pgm", negate=1)
    Image.fromarray(img).save(tmp_path / "g.png")
    variants["png grey"] = write_yaml(tmp_path / "g.yaml", "g.png")
    Image.fromarray(np.stack([img] * 3, axis=-1)).save(tmp_path / "c.png")
    variants["png rgb"] = write_yaml(tmp_path / "c.yaml", "c.png", mode=None)
    Image.fromarray(img.astype(np.uint16) * 257).save(tmp_path / "g16.png")
    variants["png 16 bit"] = write_yaml(tmp_path / "g16.yaml", "g16.png")
    # scale: unknown is a pixel that is not opaque; its grey value does not matter.
    rgba = np.stack([img] * 3 + [np.full_like(img, 255)], axis=-1)
    rgba[img == UNKNOWN, :3] = 230  # free by its grey value, unknown by its alpha
    rgba[img == UNKNOWN, 3] = 0
    Image.fromarray(rgba).save(tmp_path / "s.png")
    variants["scale"] = write_yaml(tmp_path / "s.yaml", "s.png", mode="scale")
    raw = np.where(img == OCC, 100, np.where(img == FREE, 0, 255)).astype(np.uint8)
    write_pgm(tmp_path / "raw.pgm", raw)
    variants["raw"] = write_yaml(tmp_path / "raw.yaml", "raw.pgm", mode="raw")
    for name, path in variants.items():
        assert occupied_cells(maps.load_map(path)) == reference, name


def test_unknown_cells_can_be_made_free(room):
    walls = maps.load_map(room)
    free = maps.load_map(room, maps.LoadOptions(ros_unknown="free"))
    assert maps.load_map(room).points_mm.shape == walls.points_mm.shape  # nothing stays set
    # Free unknown cells: the room's outer faces become surfaces too, and the image's
    # edge is the wall that keeps robots in.
    assert len(free.points_mm) > len(walls.points_mm)
    assert free.bounds_mm[0] < walls.bounds_mm[0] - 150
    assert any("unknown cell(s) are free" in n for n in free.notes)


def test_defaults_and_yaw_are_noted(tmp_path):
    write_pgm(tmp_path / "r.pgm", room_image())
    (tmp_path / "r.yaml").write_text("image: r.pgm\nresolution: 0.05\n"
                                     "origin: [0.0, 0.0, 0.3]\n")
    m = maps.load_map(tmp_path / "r.yaml")
    notes = " ".join(m.notes)
    assert "negate" in notes and "occupied_thresh" in notes and "mode" in notes
    assert "yaw 0.3" in notes


@pytest.mark.parametrize("text, message, line", [
    ("image: missing.pgm\nresolution: 0.05\n", "does not exist", 1),
    ("image: r.pgm\norigin: [0, 0, 0]\n", "no 'resolution'", None),
    ("image: r.pgm\nresolution: 0\n", "resolution must be positive", 2),
    ("image: r.pgm\nresolution: -0.05\n", "resolution must be positive", 2),
    ("image: r.pgm\nresolution: 0.05\noccupied_thresh: 0.2\nfree_thresh: 0.6\n",
     "must be below occupied_thresh", 4),
    ("image: r.pgm\nresolution: 0.05\nmode: fancy\n", "mode must be one of", 3),
    ("image: r.pgm\nresolution: [0.05\n", "not valid YAML", None),
    ("resolution: 0.05\n", "no 'image'", None),
    ("image: r.pgm\nresolution: 0.05\norigin: [0, 0]\n", "origin must be", 3),
])
def test_bad_yaml_is_one_line_naming_file_and_line(tmp_path, text, message, line):
    write_pgm(tmp_path / "r.pgm", room_image())
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(InputError, match=message) as err:
        maps.load_map(tmp_path / "bad.yaml")
    assert err.value.path == str(tmp_path / "bad.yaml")
    if line is not None:
        assert err.value.line == line
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("data, message", [
    (b"P6\n2 2\n255\n" + bytes(12), "not a PGM or PNG"),
    (b"P5\n# only a comment\nx 2\n255\n" + bytes(4), "bad PGM header: expected the width"),
    (b"P5\n2 2\n70000\n" + bytes(8), "maximum value"),
    (b"P5\n20 20\n255\n" + bytes(10), "cut short"),
    (b"P2\n2 2\n255\n1 2 3\n", "cut short"),
    (b"\x89PNG\r\n\x1a\nbroken", "cannot read the PNG"),
])
def test_bad_images_are_one_line(tmp_path, data, message):
    (tmp_path / "r.pgm").write_bytes(data)
    with pytest.raises(InputError, match=message) as err:
        maps.load_map(write_yaml(tmp_path / "r.yaml", "r.pgm"))
    assert err.value.path == str(tmp_path / "r.pgm")


def test_the_command_line_reports_a_bad_map_in_one_line(tmp_path):
    (tmp_path / "bad.yaml").write_text("image: nothing.pgm\nresolution: 0.05\n")
    done = subprocess.run([sys.executable, "-m", "mjxbot.cli", "maps", "--check",
                           str(tmp_path / "bad.yaml")], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "bad.yaml:1:" in done.stderr
    assert "Traceback" not in done.stderr


def test_maps_check_describes_a_ros_map_and_the_flag_frees_unknown(room, capsys):
    assert cli.main(["maps", "--check", str(room)]) == 0
    walls = capsys.readouterr().out
    assert "room (" in walls and "Imported from the ROS map room.yaml" in walls
    assert cli.main(["maps", "--check", str(room), "--ros-unknown", "free"]) == 0
    assert "unknown cell(s) are free" in capsys.readouterr().out
    assert cli.main(["maps", "--check", str(room)]) == 0  # the flag was this call's only
    assert "unknown cell(s) are walls" in capsys.readouterr().out


def test_a_ros_map_exports_as_an_aria_map_with_the_same_cells(room, tmp_path):
    ros = maps.load_map(room)
    out = tmp_path / "room.map"
    assert cli.main(["maps", "--export", str(room), str(out)]) == 0
    text = out.read_text()
    assert text.startswith("2D-Map") and "Cairn: RobotHome" in text
    aria = maps.load_map(out)
    assert len(aria.walls_mm) > 0  # runs merged into lines
    assert len(aria.walls_mm) + len(aria.points_mm) < len(ros.points_mm) / 10
    assert occupied_cells(aria) == occupied_cells(ros)
    np.testing.assert_allclose(aria.starts[0, :2], ros.starts[0, :2], atol=1)


def test_any_map_exports_as_a_map_server_pair_and_reads_back(tmp_path):
    m = maps.load_map("map3")
    out = tmp_path / "map3.yaml"
    assert cli.main(["maps", "--export", "map3", str(out)]) == 0
    settings = yaml.safe_load(out.read_text())
    assert settings["image"] == "map3.pgm" and settings["resolution"] == 0.02
    assert (tmp_path / "map3.pgm").read_bytes().startswith(b"P5\n")
    back = maps.load_map(out)
    original = occupied_cells(m)
    again = occupied_cells(back)
    grid = world.map_geometry(m, PEOPLEBOT).grid
    # Every cell read back was occupied, apart from the image's edge (a wall around the
    # image), and every occupied cell beside free space is there (only cells inside walls,
    # which nothing meets, may be left out).
    (i0, j0), (nx, ny) = grid.origin, grid.occupied.shape
    inside = {(i, j) for i, j in again if i0 <= i < i0 + nx and j0 <= j < j0 + ny}
    assert inside <= original and len(again - inside) < 2 * (nx + ny) + 8
    occ = grid.occupied
    free_near = np.zeros_like(occ)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            free_near[1:-1, 1:-1] |= ~occ[1 + di:occ.shape[0] - 1 + di,
                                          1 + dj:occ.shape[1] - 1 + dj]
    surface = {tuple(c) for c in (np.argwhere(occ & free_near)
                                  + np.array(grid.origin)).tolist()}
    assert surface <= again


def test_a_ros_map_runs_in_a_batch(room):
    m = maps.load_map(room)
    batch = evaluate.Evaluator([m], sim.SimConfig(), 2, "mujoco")
    out = batch.run(evaluate.gain_sets_of([controllers.SEED_GAINS]), 3.0, 1)
    assert np.all(out["failure"] == 0)
    # The robots started in the room's free space and stayed in it: inside the inner
    # walls (free x -0.65..4.15 m, y -1.65..2.15 m) by at least half the robot's width,
    # and clear of every wall and the block.
    half_width = units.mm_to_m(models.builtin(models.DEFAULT).width_mm) / 2
    for x, y, th in out["pose"][0, 0]:
        assert -0.65 + half_width < x < 4.15 - half_width
        assert -1.65 + half_width < y < 2.15 - half_width
        assert world.start_clearance_mm(m, PEOPLEBOT, units.m_to_mm(x), units.m_to_mm(y),
                                        units.rad_to_deg(th)) > 0


def big_office(n: int = 4000, building: int = 2600, seed: int = 0) -> np.ndarray:
    """A map_saver-like 4000 x 4000 image: a square building of rooms along corridors,
    walls 3 cells thick with doors, clutter, unknown around it and in speckles."""
    rng = np.random.default_rng(seed)
    img = np.full((n, n), UNKNOWN, np.uint8)
    o, step, t = (n - building) // 2, 160, 3
    b = slice(o, o + building)
    img[b, b] = FREE
    for k in [o, *range(o + step, o + building - 10, step), o + building - t]:
        img[k:k + t, b] = OCC
        img[b, k:k + t] = OCC
    for k in range(o + step, o + building - 10, step):
        for s in range(o, o + building - step, step):
            d = s + rng.integers(30, step - 40)
            img[k:k + t, d:d + 24] = FREE
            d = s + rng.integers(30, step - 40)
            img[d:d + 24, k:k + t] = FREE
    for y, x in rng.integers(o + 10, o + building - 10, (3000, 2)):
        img[y:y + 3, x:x + 4] = OCC
    ys, xs = rng.integers(o, o + building, (2, 2000))
    img[ys, xs] = UNKNOWN
    return img


def test_a_4000_by_4000_map_at_5_cm_loads_like_a_large_aria_map(tmp_path):
    write_pgm(tmp_path / "big.pgm", big_office())
    path = write_yaml(tmp_path / "big.yaml", "big.pgm", origin=[-100.0, -100.0, 0.0])
    m = maps.load_map(path)
    g = world.map_geometry(m, PEOPLEBOT)
    info = world.summary(m, g)
    assert 129 < info["size_m"][0] < 131
    assert info["bytes"] < 128 * 2**20 and info["overfull_cells"] == 0
    # What a cycle looks at stays small: tens of boxes near the most crowded cell.
    assert info["solids_per_cell"] < 100 and info["surfaces_per_cell"] < 200
    assert np.ptp(g.free_mm, axis=0).min() > 100_000  # the corridors reach everywhere


def test_ros2_params_carry_every_tuned_parameter(tmp_path):
    source = Path(__file__).resolve().parents[1] / "results" / "seed-controller.json"
    record = json.loads(source.read_text())
    record["gains"]["i"] = 0.001
    record["gains"]["i_min"], record["gains"]["i_max"] = -500.0, 750.0
    path = tmp_path / "g.json"
    path.write_text(json.dumps(record))
    out = tmp_path / "g.yaml"
    assert cli.main(["export", "--gains", str(path), "--format", "ros2-params",
                     "--node", "wall_follower", "--out", str(out)]) == 0
    text = out.read_text()
    doc = yaml.safe_load(text)
    params = doc["wall_follower"]["ros__parameters"]
    assert params["p"] == record["gains"]["p"] and params["i"] == 0.001
    assert params["d"] == record["gains"]["d"]
    assert params["i_clamp_min"] == -500.0 and params["i_clamp_max"] == 750.0
    assert params["controller"] == "seed" and "i_max" not in params
    assert all(isinstance(v, float) for k, v in params.items() if k != "controller")
    assert "#   p: " in text  # units, per parameter
    from mjxbot.export import ros2_params

    with pytest.raises(InputError, match="not a ROS 2 node name"):
        ros2_params.ros2_params_text(gains.load(path), "9bad name", "g.json")


def test_ros2_params_follow_the_controller_whatever_its_parameters():
    """Another controller's own parameters come along under their names."""
    from mjxbot.export import ros2_params

    for name in controllers.names():
        chosen = gains.resolve("defaults", name)
        doc = yaml.safe_load(io.StringIO(ros2_params.ros2_params_text(
            chosen, "/robot1/pid", "defaults")))
        params = doc["/robot1/pid"]["ros__parameters"]
        assert params.pop("controller") == name
        assert set(params) == {ros2_params.ros_name(k) for k in chosen.gains}
        for k, v in chosen.gains.items():
            assert params[ros2_params.ros_name(k)] == pytest.approx(v)
