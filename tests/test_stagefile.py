"""A user's robot model in MobileSim's model syntax (`mjxbot.robot.stagefile`): a define
of a built-in model is that model; properties overwrite their parent's index by index;
units, sensors and geometry read as Stage reads them; and every malformed file is an
`InputError` naming the true file and line, never another exception."""

import dataclasses
import math
import random
import re
import warnings

import pytest

from mjxbot.errors import InputError
from mjxbot.robot import catalog, models, stagefile

pytestmark = pytest.mark.filterwarnings("error")  # a test expecting one says so

SQUARE = """size [0.5 0.4] polygons 1 polygon[0].points 4
  polygon[0].point[0] [0 0] polygon[0].point[1] [1 0]
  polygon[0].point[2] [1 1] polygon[0].point[3] [0 1]"""


def write(tmp_path, text, filename="robot.inc"):
    path = tmp_path / filename
    path.write_bytes(text.encode("latin-1") if isinstance(text, str) else text)
    return str(path)


def load(tmp_path, text, name="mybot"):
    return stagefile.load_model(write(tmp_path, text), name)


def failure(tmp_path, text, name="mybot") -> InputError:
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        stagefile.load_model(path, name)
    return info.value


def spec(tmp_path, name="mybot"):
    """The facts the loader read for a model of the last file written."""
    return stagefile.read_spec(str(tmp_path / "robot.inc"), name)[0]


def flat(value):
    """A model's numbers and words in order, nested dataclasses and tuples unpacked."""
    if dataclasses.is_dataclass(value):
        value = dataclasses.astuple(value)
    if isinstance(value, tuple | list):
        return [item for part in value for item in flat(part)]
    return [value]


@pytest.mark.parametrize("name", list(catalog.MODELS))
def test_a_define_of_a_builtin_model_is_that_model(tmp_path, name):
    robot = load(tmp_path, f"define mybot {name} ( )\n")
    builtin = models.builtin(name)
    assert robot.name == "mybot" and robot.source == str(tmp_path / "robot.inc")
    assert dataclasses.replace(robot, name=builtin.name, source=builtin.source) == builtin


def test_models_get_takes_file_and_name(tmp_path):
    path = write(tmp_path, "define mybot p3dx-sh ( max_speed [0.4 0 1.0] )\n")
    robot = models.get(f"{path}:mybot")
    # MobileSim 0.9.8 with ARIA ran this file at 400 mm/s and 57 deg/s, subtype p3dx-sh.
    assert (robot.limits.max_speed, robot.limits.max_rot_speed) == (0.4, 1.0)
    assert robot.subtype == "p3dx-sh" and models.spec_of(robot) == f"{path}:mybot"


def test_properties_overwrite_their_parents_index_by_index(tmp_path):
    robot = load(tmp_path, """
define base p3dx-sh ( max_speed [0.5 0 1.5] accel 0.9 )
define mybot base ( max_speed [0.4] decel [0.7 "0.1" "2.5"] )
""")
    parent = models.builtin("p3dx-sh")
    assert robot.limits.max_speed == 0.4
    assert robot.limits.max_rot_speed == 1.5  # base's index 2, kept by [0.4]
    assert robot.odometry == parent.odometry and robot.ring == parent.ring
    facts = spec(tmp_path)
    assert facts.accel == (0.9, 1.74) and facts.decel == (0.7, 2.5)  # where ARIA sends none


def test_units_apply_to_everything_read_as_a_length_or_angle(tmp_path):
    in_m = load(tmp_path, f"""define mybot pioneer ( {SQUARE}
  pioneer_robot_subtype "p3dx-sh" max_speed [0.4 0 1.2] odom_error [0.01 0.01 0.5]
  pioneerSonar ( scount 1 spose[0] [0.1 0.02 30] sview [0.05 3 20] )
  sicklms100 ( pose [0.2 0 0] range_min 0.005 range_max 10 fov 240 ) )
""")
    with pytest.warns(UserWarning, match="inherits from 'pioneer'"):
        in_mm = load(tmp_path, """unit_length "mm"
unit_angle "radians"
define mybot pioneer ( size [500 400] polygons 1 polygon[0].points 4
  polygon[0].point[0] [0 0] polygon[0].point[1] [1 0]
  polygon[0].point[2] [1 1] polygon[0].point[3] [0 1]
  pioneer_robot_subtype "p3dx-sh" max_speed [400 0 1200] odom_error [10 10 0.0087266463]
  pioneerSonar ( scount 1 spose[0] [100 20 0.5235987756] sview [50 3000 0.3490658504] )
  sicklms100 ( pose [200 0 0] range_min 5 range_max 10000 fov 4.1887902048 ) )
""")
    for a, b in zip(flat(in_mm), flat(in_m), strict=True):
        assert a == (pytest.approx(b) if isinstance(b, float) else b)
    assert in_mm.ring[0].th_deg == pytest.approx(30) and in_mm.laser.fov_deg == pytest.approx(240)
    # Noise is a plain number: the unit does not touch it.
    assert in_mm.ring[0].noise_mm == in_m.ring[0].noise_mm == 0.5


def test_units_reach_inherited_values_as_in_stage(tmp_path):
    with pytest.warns(UserWarning, match="inherits from 'p3dx-sh'"):
        robot = load(tmp_path, 'unit_length "cm"\ndefine mybot p3dx-sh ( )\n')
    assert robot.length_mm == pytest.approx(5.11)  # 0.511 read as cm
    assert robot.limits.max_rot_speed == pytest.approx(0.0174)
    with pytest.warns(UserWarning, match='unit_length "km" is none of m, cm, mm'):
        assert load(tmp_path, 'unit_length "km"\ndefine mybot p3dx-sh ( )\n').length_mm == 511


def test_a_sonar_ring_of_ones_own_on_a_pioneer(tmp_path):
    robot = load(tmp_path, f"""define ring pioneerSonar ( sview [0.2 4.0 25] noise 0.001 )
define mybot pioneer ( {SQUARE}
  pioneer_robot_subtype "P3DX-SH"  # ARIA lower-cases it
  ring ( scount 3
    spose[0] [0.1 0.05 90]  spose[1] [0.2 0 0]  spose[2] [-0.1 0 180]
    sview[1] [0.3]  sview[2] [5 5 0]  noise[2] 0.002 )
)
""")
    assert robot.subtype == "P3DX-SH" and robot.sonar == models.builtin("p3dx-sh").sonar
    assert [(t.x_mm, t.y_mm, t.th_deg) for t in robot.ring] == [
        (100, 50, 90), (200, 0, 0), (-100, 0, 180)]
    assert [(t.min_mm, t.max_mm, t.noise_mm, t.cast) for t in robot.ring] == [
        (200, 4000, 1, True), (300, 4000, 1, True), (5000, 5000, 2, False)]
    assert robot.odometry.sip_dist_conv == 1.0  # pioneer's, not MobileSim's default 0.485
    assert robot.laser is None


def test_a_ranger_pose_moves_its_transducers(tmp_path):
    robot = load(tmp_path, f"""define mybot pioneer ( {SQUARE} pioneer_robot_subtype "p3dx-sh"
  ranger ( pose [0.1 0 90] scount 1 spose[0] [0.05 0 10] ) )
""")
    t = robot.ring[0]
    assert (t.x_mm, t.y_mm, t.th_deg) == pytest.approx((100, 50, 100))
    assert (t.min_mm, t.max_mm, t.noise_mm) == (0, 5000, 0)  # Stage's ranger defaults


def test_lasers_accumulate_and_the_first_is_simulated(tmp_path):
    robot = load(tmp_path, """define rear sicklms200 ( reverse_scan 1 )
define mybot p3dx-sh-lms1xx (
  rear ( pose [-0.155 0 180] samples 361 origin [0.01 0 0] )
)
""")
    assert [laser.kind for laser in robot.lasers] == ["sicklms100", "rear"]
    assert robot.laser == models.builtin("p3dx-sh-lms1xx").laser
    rear = robot.lasers[1]
    assert (rear.x_mm, rear.y_mm, rear.th_deg) == pytest.approx((-165, 0, 180))
    assert (rear.samples, rear.fov_deg, rear.max_mm, rear.reverse_scan) == (361, 180, 32767,
                                                                            True)
    assert robot.ring == models.builtin("p3dx-sh-lms1xx").ring


def test_a_second_ranger_is_ignored_as_mobilesim_ignores_it(tmp_path):
    with pytest.warns(UserWarning, match="reads the first ranger only"):
        robot = load(tmp_path, "define mybot p3dx-sh (\n  frontP3Sonar ( )\n)\n")
    assert robot.ring == models.builtin("p3dx-sh").ring


def test_a_ranger_without_scount_has_stages_default_ring(tmp_path):
    with pytest.warns(UserWarning, match="16 transducers"):
        robot = load(tmp_path, "define mybot seekurjr ( pioneerSonar ( ) )\n")
    assert [t.th_deg for t in robot.ring] == [22.5 * c for c in range(16)]
    assert {(t.x_mm, t.y_mm, t.min_mm, t.max_mm, t.noise_mm) for t in robot.ring} == {
        (0, 0, 0, 5000, 0)}


def test_a_position_model_has_stages_and_mobilesims_defaults(tmp_path):
    with pytest.warns(UserWarning, match='localization "gps"'):
        robot = load(tmp_path, f'define mybot position ( {SQUARE} '
                     'pioneer_robot_subtype "p3dx" )\n')
    assert (robot.limits.max_speed, robot.limits.max_rot_speed) == (3.0, 7.85)
    assert robot.odometry.sip_dist_conv == pytest.approx(0.485)
    assert robot.odometry.sip_angle_conv_rad == pytest.approx(0.001534)
    assert (robot.odometry.error_xy, robot.odometry.error_th) == (0, 0)  # true pose
    assert not robot.has_sonar and robot.laser is None


def test_the_polygon_is_scaled_to_the_size(tmp_path):
    robot = load(tmp_path, """define mybot p3dx-sh ( size [0.6 0.3] polygons 1
  polygon[0].points 3
  polygon[0].point[0] [10 10] polygon[0].point[1] [30 20] polygon[0].point[2] [10 30] )
""")
    assert robot.footprint_mm == ((300, 0), (-300, 150), (-300, -150))


def test_dead_defines(tmp_path):
    err = failure(tmp_path, "# mine\ndefine p3dx-sh p3dx ( max_speed [0.3] )\n", "p3dx-sh")
    assert err.line == 2 and "MobileSim's own" in err.message
    with pytest.warns(UserWarning, match="2 define.* ignored.*p3dx, mybot"):
        robot = load(tmp_path, """define mybot p3dx-sh ( max_speed [0.3] )
define p3dx position ( )
define mybot p3dx-sh ( max_speed [0.9] )
""")
    assert robot.limits.max_speed == 0.3  # the first define of a name wins
    # A parent is looked up when the model is made: it may come later in the file.
    assert load(tmp_path, "define mybot later ( )\ndefine later p3at-sh ( )\n").subtype == (
        "p3at-sh")


def test_includes(tmp_path):
    other = write(tmp_path, "define parent p3at-sh (\n  max_speed [0.5]\n)\n", "other.inc")
    path = write(tmp_path, f'include "{other}"  # a comment may follow\n'
                 "define mybot parent ( )\n")
    assert stagefile.load_model(path, "mybot").limits.max_speed == 0.5
    broken = write(tmp_path, "define parent p3at-sh (\n  max_speed [0.5\n)\n", "other.inc")
    with pytest.raises(InputError) as info:
        stagefile.load_model(path, "mybot")
    assert (info.value.path, info.value.line) == (broken, 2)
    loop = write(tmp_path, f'include "{tmp_path / "loop.inc"}"\n', "loop.inc")
    with pytest.raises(InputError, match="nested more than"):
        stagefile.load_model(loop, "mybot")


def test_odd_but_valid_files(tmp_path):
    robot = load(tmp_path, "\r\n".join([
        "# CRLF line ends, tabs, numbers written as strings, 0.4.5 read as 0.4 (atof)",
        "define\tmybot\tp3dx-sh (\tmax_speed [0.4.5 0 \"1.0\"]",
        "  sicklms100",
        "  (",
        "    pose [0.1 0 0]  # a line break between a model's name and its '(' is fine",
        "  )",
        ")", ""]))
    assert (robot.limits.max_speed, robot.limits.max_rot_speed) == (0.4, 1.0)
    assert robot.lasers[1].x_mm == 100


def test_only_a_robot_can_be_run(tmp_path):
    assert "no define of a model 'other'" in failure(tmp_path, "define mybot p3dx ( )\n",
                                                     "other").message
    assert "is no model name" in failure(tmp_path, "define mybot p3dx ( )\n", "a\nb").message
    err = failure(tmp_path, "define mybot sicklms200 ( )\n")
    assert "a Stage laser, not a robot" in err.message
    err = failure(tmp_path, "define mybot p3dx-nolaser ( )\n")
    assert "does not simulate" in err.message and "p3dx-sh" in err.message


def test_subtypes_arias_parameters(tmp_path):
    err = failure(tmp_path, f'define mybot pioneer (\n  {SQUARE}\n'
                  '  pioneer_robot_subtype "nosuch"\n)\n')
    assert err.line == 5 and "ARIA has no parameters for subtype 'nosuch'" in err.message
    err = failure(tmp_path, f"\ndefine mybot pioneer ( {SQUARE} )\n")
    assert err.line == 2 and "reports its name" in err.message


BAD = [  # file, line of the error, words of its message
    ("define mybot p3dx-sh (\n  max_speed [1e-3]\n)\n", 2, "'e-3]'"),
    ("define mybot p3dx-sh (\n  max_speed [0.4 0\n  1.0]\n)\n", 2, "one line"),
    ("define mybot p3dx-sh (\n  max_speed\n  [0.4]\n)\n", 2, "on one line"),
    ("define mybot p3dx-sh (\n  max_speed [0.4 # no\n] )\n", 2, "one line"),
    ("define mybot p3dx-sh (\n\n  noise 1 2\n)\n", 3, "'2'"),
    ("define mybot p3dx-sh (\n  drive diff\n)\n", 2, "'diff'"),
    ("define mybot p3dx-sh (\n  sicklms200 ( pose[0.1 0 0] )\n)\n", 2, "'0'"),
    ("define mybot p3dx-sh ( )\n\n{\n", 3, "'{'"),
    ("define mybot p3dx-sh ( max_speed [0.4, 0, 1] )\n", 1, "','"),
    ("define mybot p3dx-sh ( )\ndefine x p3dx ( ) \xe9\n", 2, "0xe9"),
    ('define mybot p3dx-sh (\n  pioneer_robot_subtype "p3dx-sh\n)\n', 2, "unterminated"),
    ("define mybot p3dx-sh (\n\n  gps ( )\n)\n", 3, "no model type 'gps'"),
    ("\ndefine mybot nosuch ( )\n", 2, "no model type 'nosuch'"),
    ("define mybot p3dx-sh (\n  box ( )\n)\n", 2, "cannot make a 'box'"),
    ("define mybot p3dx-sh (\n  model ( size [0.1 0.1] )\n)\n", 2, "cannot make a 'model'"),
    ("define mybot p3dx-sh (\n  max_speed [0.4]\n", 1, "no closing ')'"),
    ("define mybot p3dx-sh foo ( )\n", 1, "extra word 'foo'"),
    ("define mybot ( )\n", 1, "a name and a parent"),
    ("define mybot p3dx-sh ) (\n", 1, "')' before"),
    ("define mybot p3dx-sh 5 ( )\n", 1, "'5'"),
    ("define x position ( ( ) )\ndefine mybot p3dx-sh ( x ( ) )\n", 1,
     "second '('"),
    ("define mybot p3dx-sh (\n  foo\n)\n", 3, "followed by ')'"),
    ("define mybot p3dx-sh ( )\n5\n", 2, "'5' outside"),
    ("define mybot p3dx-sh ( )\np3dx ( )\n", 2, "outside any define"),
    ('define mybot p3dx-sh ( )\ninclude "other.inc"\n', 2, "absolute path"),
    ('include "~/x.inc"\ndefine mybot p3dx-sh ( )\n', 1, "'~'"),
    ('include"/x.inc"\n', 1, "syntax error in include"),
    ('include "/no/such/file.inc"\n', 1, "no such file"),
    ("define mybot other ( )\ndefine other mybot ( )\n", 2, "mybot -> other -> mybot"),
    (f"define mybot pioneer ( {SQUARE}\n  mybot ( ) )\n", 4, "contains itself"),
    ("define laser ranger ( )\n", 1, "Stage's own types"),
    (f"define mybot p3dx-sh ( {'w' * 300} 1 )\n", 1, "at most 255"),
    ('define mybot p3dx-sh (\n  max_speed ["inf"]\n)\n', 2, "not a finite number"),
    ("define mybot p3dx-sh (\n  max_speed [0]\n)\n", 2, "max_speed[0] is 0"),
    ("define mybot p3dx-sh (\n  max_speed [1 0 -1]\n)\n", 2, "max_speed[2] is -1"),
    ("define mybot p3dx-sh (\n  accel [-1]\n)\n", 2, "accel[0]"),
    ("define mybot p3dx-sh (\n  odom_error [0.1 0.1 -0.1]\n)\n", 2, "odom_error"),
    ("define mybot p3dx-sh (\n  odom_error_x [0 0.1]\n)\n", 2, "odometry error range"),
    ('define mybot p3dx-sh (\n  drive "omni"\n)\n', 2, "differential drive"),
    ("define mybot p3dx-sh (\n  pioneer_distconv -1\n)\n", 2, "pioneer_distconv"),
    ("define mybot p3dx-sh (\n  size [0.5 0]\n)\n", 2, "above 0"),
    ("define mybot position (\n  polygons 1\n)\n", 1, "no size"),
    ("\ndefine mybot pioneer ( size [0.5 0.4] )\n", 2, "no polygon"),
    ('define mybot pioneer (\n  size [0.5 0.4] bitmap "robot.png"\n)\n', 2, "bitmap"),
    ("define mybot p3dx-sh (\n  polygons 2\n)\n", 2, "one body polygon"),
    ("define mybot p3dx-sh (\n  polygon[0].points 2\n)\n", 2, "3 to"),
    ("define mybot p3dx-sh (\n  polygon[0].points 9\n)\n", 2, "point[8] [x y] is missing"),
    ("define mybot p3dx-sh ( polygon[0].points 4\n  polygon[0].point[0] [0 0]\n"
     "  polygon[0].point[1] [1 0]\n  polygon[0].point[2] [0.2 0.2]\n"
     "  polygon[0].point[3] [0 1] )\n", 1, "not convex"),
    ("define mybot p3dx-sh ( polygon[0].points 5 polygon[0].point[0] [0 0]\n"
     "  polygon[0].point[1] [2 0] polygon[0].point[2] [0.5 1.5]\n"
     "  polygon[0].point[3] [1 -0.5] polygon[0].point[4] [1.5 1.5] )\n", 1, "not convex"),
    ("define mybot p3dx-sh ( polygon[0].points 4\n  polygon[0].point[0] [0 0]\n"
     "  polygon[0].point[1] [1 0]\n  polygon[0].point[2] [1 0]\n"
     "  polygon[0].point[3] [0 1] )\n", 4, "point[2] repeats"),
    ("define mybot p3dx-sh ( polygon[0].points 3 polygon[0].point[0] [0 0]\n"
     "  polygon[0].point[1] [1 1] polygon[0].point[2] [2 2] )\n", 1, "not convex"),
    ('define mybot pioneer ( size [1 1] polygons 1 polygon[0].points 3\n'
     '  polygon[0].point[0] [0 0] polygon[0].point[1] [1 0] polygon[0].point[2] [2 0] )\n',
     1, "no area"),
    ('define mybot seekurjr (\n  pioneerSonar ( scount 2 projection_type "closest" )\n)\n',
     2, "one ray"),
    ("define mybot seekurjr (\n  ranger ( scount 65 )\n)\n", 2, "0 to 64"),
    ("define mybot seekurjr (\n  ranger ( scount -1 )\n)\n", 2, "0 to 64"),
    ("define mybot seekurjr (\n  ranger ( scount [ ] )\n)\n", 2, "scount has no value"),
    ("define mybot seekurjr ( ranger ( scount 1\n  sview [0.5 0.2 30] ) )\n", 2, "min < max"),
    ("define mybot seekurjr ( ranger ( scount 2\n  noise[1] -0.1 ) )\n", 2, "below 0"),
    ("define mybot p3dx-sh (\n  laser ( samples 0 )\n)\n", 2, "samples 0"),
    ("define mybot p3dx-sh (\n  sicklms200 ( range_min 40 )\n)\n", 2, "range_min 40"),
    ("define mybot p3dx-sh (\n  laser ( fov 400 )\n)\n", 2, "fov 400"),
    ("define mybot p3dx-sh (\n  laser ( noise -1 )\n)\n", 2, "at least 0"),
]


@pytest.mark.parametrize(("text", "line", "words"), BAD)
def test_malformed_files_name_the_line(tmp_path, text, line, words):
    err = failure(tmp_path, text)
    assert (err.path, err.line) == (str(tmp_path / "robot.inc"), line), str(err)
    assert words in err.message and str(err).startswith(f"{err.path}:{line}: ")


def test_quirks_stage_has(tmp_path):
    # An empty tuple leaves an inherited value as it was; a model's own unit_length is
    # no unit; an extra '(' is ignored, so the first ')' ends the body (verified with
    # Stage's own reader: the LMS100 is never made).
    robot = load(tmp_path, """define mybot p3dx-sh ( pioneer_robot_subtype [ ]
  unit_length "mm" ( max_speed [0.4] ) sicklms100 ( ) )
""")
    assert robot.subtype == "p3dx-sh" and robot.limits.max_speed == 0.4
    assert robot.length_mm == 511 and [laser.kind for laser in robot.lasers] == ["sicklms200"]


def test_line_ends_as_stage_counts_them(tmp_path):
    for end in ("\n", "\r\n", "\r", "\n\r"):
        err = failure(tmp_path, end.join(["# one", "define mybot p3dx-sh (", "", "  gps ( )",
                                          ")", ""]))
        assert err.line == 4, repr(end)


def test_file_problems(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        stagefile.load_model(str(tmp_path / "missing.inc"), "mybot")
    with pytest.raises(InputError, match="not a regular file"):
        stagefile.load_model(str(tmp_path), "mybot")
    big = write(tmp_path, "#" * (stagefile.MAX_FILE_BYTES + 1))
    with pytest.raises(InputError, match="more than 1 MiB"):
        stagefile.load_model(big, "mybot")


def test_no_traceback_for_junk_or_runaway_files(tmp_path):
    rng = random.Random(1)
    for _ in range(20):
        with pytest.raises(InputError):
            load(tmp_path, bytes(rng.randrange(256) for _ in range(rng.randrange(1, 3000))))
    chain = "".join(f"define d{i + 1} d{i} ( )\n" for i in range(100))
    with pytest.raises(InputError, match="nested more than 64"):
        load(tmp_path, "define d0 p3dx-sh ( )\n" + chain + "define mybot d100 ( )\n")
    with pytest.raises(InputError, match="nested more than 64"):
        load(tmp_path, "define mybot p3dx-sh ( " + "laser ( " * 200 + ")" * 201 + "\n")
    fan = " ".join(["a ( )"] * 200)
    with pytest.raises(InputError, match="10000 models"):
        load(tmp_path, f"define a laser ( )\ndefine b laser ( {fan} )\n"
                       f"define c laser ( {fan.replace('a', 'b')} )\n"
                       "define mybot p3dx-sh ( c ( ) )\n")


WORDS = ["define", "mybot", "other", "p3dx-sh", "pioneer", "position", "(", ")", "[", "]",
         "0.5", "-1", "3", '"diff"', '"x"', "\n", "# c\n", "max_speed", "size", "scount",
         "spose[0]", "pioneerSonar", "sicklms200", "polygons", "polygon[0].points",
         "polygon[0].point[0]", "include", "unit_length", '"mm"', "\t", "{"]
VALID = f"""define ring pioneerSonar ( sview [0.2 4.0 25] )
define mybot pioneer ( {SQUARE}
  pioneer_robot_subtype "p3dx-sh" max_speed [0.4 0 1.0]
  ring ( scount 2 spose[0] [0.1 0 0] spose[1] [0 0.1 90] )
  sicklms200 ( pose [0.1 0 0] ) )
"""


def test_mangled_files_load_or_are_an_input_error(tmp_path):
    rng = random.Random(7)
    tokens = re.findall(r"\s+|[^\s]+", VALID)
    outcomes = set()
    for _ in range(300):
        mangled = list(tokens)
        for _ in range(rng.randrange(1, 4)):
            k = rng.randrange(len(mangled))
            mangled[k:k + 1] = rng.choice([[], [mangled[k]] * 2, [rng.choice(WORDS)],
                                           [mangled[k], " ", rng.choice(WORDS)]])
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                load(tmp_path, "".join(mangled))
            outcomes.add("loaded")
        except InputError as err:
            assert err.path == str(tmp_path / "robot.inc") and "\n" not in str(err)
            outcomes.add("error")
    assert outcomes == {"loaded", "error"}


def test_turning_rates_are_read_as_lengths(tmp_path):
    robot = load(tmp_path, "define mybot p3dx-sh ( max_speed [0.5 0 2.0] accel [0.2 0 1] )\n")
    assert robot.limits.max_rot_speed == 2.0  # rad/s as written, not degrees
    assert math.isclose(spec(tmp_path).accel[1], 1.0)
