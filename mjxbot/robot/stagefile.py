"""A user's robot model in MobileSim 0.9.8's model syntax, read as MobileSim reads it.

MobileSim puts every file of ``~/.MobileSim/include/`` into Stage's world after its own
PioneerRobotModels.world.inc (main.cc:1875-1940), so a user may ``define`` a robot there
and run it with ``-r NAME``. `load_model` reads such a file as Stage's world-file reader
does (stage/src/worldfile.cc): its tokens, ``include`` and ``define``; a model as the chain
of its define's parents, each body overwriting its parent's properties index by index
(``max_speed [0.4]`` keeps the parent's turn rate), child models (sensors) accumulating.
NAME's chain must end at one of mjxbot's built-in models (`mjxbot.robot.catalog`), at the
inc's ``pioneer`` or at Stage's ``position``; what Stage and MobileSim read from the
resolved model becomes a `RobotSpec`: the sonar is the robot's first child of Stage's
type ``ranger``, its lasers its children of type ``laser`` (MobileSim simulates the first).

Stage takes the first define of a name and MobileSim's come first, so a user's define of
a name MobileSim defines is dead. ``unit_length`` and ``unit_angle`` apply to the whole
world, inherited values included, as in Stage. What MobileSim would reject, and what
mjxbot cannot simulate, is an `InputError` naming the file and line.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import stat
import warnings
from typing import NamedTuple

import numpy as np

from mjxbot.errors import InputError, warnings_held
from mjxbot.robot import catalog, model
from mjxbot.robot.model import AriaParams, LaserSpec, RobotModel, RobotSpec, SonarSpec

MAX_FILE_BYTES = 2**20  # one model file (MobileSim's own inc is 50 kB)
_MAX_READ_BYTES = 2 * 2**20  # a file and all it includes
_MAX_INCLUDE_DEPTH = 16
_MAX_DEPTH = 64  # defines along a chain plus models within models
_MAX_MODELS = 10_000  # models made while resolving one
_MAX_TOKEN = 255  # Stage's token buffer: char token[256] (worldfile.cc:386-691)
MAX_SONAR = 64
MAX_POINTS = 100
MAX_SAMPLES = 10_000

# Stage's own model types (typetable.c:25-46, plus the plain "model" of world.c:295-302).
_STAGE_TYPES = frozenset(("position", "ranger", "laser", "sonar", "messages", "model"))

# The defines of PioneerRobotModels.world.inc (inc:62-1528) that mjxbot knows as data:
# name -> (parent, the properties it reads, as written).
_MACROS: dict[str, tuple[str, dict[str, tuple[str, ...]]]] = {
    "pioneer": ("position", {  # inc:62-130
        "drive": ("diff",), "localization": ("odom",), "odom_error": ("0.0075",) * 3,
        "max_speed": ("2.0", "0", "1.74"), "accel": ("0.3", "0", "1.74"),
        "decel": ("0.6", "0", "1.74"), "pioneer_distconv": ("1.0",),
        "pioneer_angleconv": ("0.001534",)}),
    "sicklms200": ("laser", {  # inc:137-172
        "range_min": ("0.0",), "range_max": ("32.767",), "samples": ("181",),
        "fov": ("180.0",), "noise": ("0.005",), "reading_angle_error": ("0.0007",)}),
    "sicklms100": ("laser", {  # inc:177-190
        "range_min": ("0.005",), "range_max": ("20",), "samples": ("271",),
        "fov": ("270.0",), "noise": ("0.0075",), "reading_angle_error": ("0.0007",)}),
    "sicks300": ("laser", {  # inc:193-206
        "range_min": ("0.0",), "range_max": ("30.0",), "samples": ("540",),
        "fov": ("270.0",), "noise": ("0.006",), "reading_angle_error": ("0.0007",)}),
    "sicktim510": ("laser", {  # inc:209-222
        "range_min": ("0.05",), "range_max": ("4.0",), "samples": ("91",),
        "fov": ("270.0",), "noise": ("0.006",), "reading_angle_error": ("0.0007",)}),
    "pioneerSonar": ("ranger", {  # inc:225-261
        "sview": ("0.1", "5.0", "30"), "noise": ("0.0005",), "projection_type": ("single",)}),
    "frontP3Sonar": ("pioneerSonar", {  # inc:265-276
        "scount": ("8",),
        "spose[0]": ("0.024", "0.119", "50"), "spose[1]": ("0.058", "0.078", "30"),
        "spose[2]": ("0.077", "0.027", "10"), "spose[3]": ("0.077", "-0.027", "-10"),
        "spose[4]": ("0.058", "-0.078", "-30"), "spose[5]": ("0.024", "-0.119", "-50"),
        "spose[6]": ("-0.02", "-0.136", "-90"), "spose[7]": ("-0.191", "-0.136", "-90")}),
}
# The inc's other defines (its define lines, inc:333-1528): robots (Stage's position)
# but the boxes (Stage's model, inc:1411-1441). Those not in the catalog are names only.
_INC_BOXES = frozenset(("box", "box-nolaser", "box-nolaser-nosonar", "box-reflector"))
_INC_ROBOTS = frozenset((
    "amigo-nosonar", "amigo", "amigo-sh", "amigo-sh-tim3xx", "p2at", "p2ce", "p2d8", "p2de",
    "p3at-nolaser", "p3at", "p3at-sh-nolaser", "p3at-sh", "p3atiw", "p3atiw-sh", "p3at-sh-lms1xx",
    "p3at-sh-lms500", "p3dx-nolaser", "p3dx", "p3dx-no-error", "p3dx-big-rot-error",
    "seekur-with-error", "p3dx-big-x-error", "p3dx-sh", "p3dx-sh-nolaser", "p3dx-sh-lms1xx",
    "p3dx-sh-lms500", "p3dx-sh-lms200", "p3dx-with-rear-laser", "patrolbot-sh", "patrolbot",
    "mt400", "mt400-500", "mt400-600", "mt400-260", "mt400-261", "researchPB",
    "research-patrolbot", "peoplebot-sh", "peoplebot", "pion1x", "pionat", "powerbot",
    "powerbot-sh", "seekur", "seekurjr", "red_p3dx", "blue_p3dx", "violet_p3dx", "green_p3dx",
    "orange_p3dx", "p3at_with_gps", "p3at-frontsonaronly", "p3at-sh-lms200", "mtx", "lynx",
    "pioneer-lx", "lx", "lynx-360"))
INC_NAMES = frozenset(_MACROS) | _INC_BOXES | _INC_ROBOTS

# Defaults where a property is absent, in Stage's SI units (m, deg for headings, m/s and
# rad/s): position (model_position.c:173-202), MobileSim's RobotParams (EmulatePioneer.hh:
# 121-200), ranger (model_ranger.c:148-153; its field of view 5.0 rad as the code has it)
# and laser (model_laser.c:20-28).
_MAX_SPEED, _ACCEL, _DECEL = (3.0, 7.85), (0.5, 0.8), (0.5, 1.74)
_ODOM_ERROR = (0.03, 0.03, math.degrees(0.05))
_DIST_CONV, _ANGLE_CONV = 0.485, 0.001534
_SVIEW = (0.0, 5.0, math.degrees(5.0))
_LASER_RANGE, _LASER_FOV, _LASER_SAMPLES = (0.0, 8.0), 180.0, 180
# A ranger with no scount keeps the 16 transducers ranger_init makes (model_ranger.c:
# 289-307): at its centre, 22.5 deg apart, 0 to 5 m, a 30 deg view, no noise.
_DEFAULT_RING = SonarSpec(tuple((0.0, 0.0, 22.5 * c) for c in range(16)),
                          ((0.0, 5.0, 30.0),) * 16, (0.0,) * 16)

_LENGTH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}  # worldfile.cc:205-219
_ANGLE_UNITS = {"degrees": 1.0, "radians": 180.0 / math.pi}  # as degrees

# Stage's tokens (worldfile.cc:283-381): one character decides each.
_TOKEN = re.compile(r"""(?P<space>[ \t]+)|(?P<eol>\r\n?|\n\r?)|(?P<comment>\#[^\r\n]*)
    |(?P<word>[A-Za-z][A-Za-z0-9._\[\]-]*)|(?P<num>[-+.0-9]+)|(?P<string>"[^"\r\n]*")
    |(?P<punct>[()\[\]])""", re.VERBOSE)
_BLANKS = re.compile(r"[ \t]+")
_WORD = re.compile(r"[A-Za-z][A-Za-z0-9._\[\]-]*")
_C_SPACE = r"[ \t\n\v\f\r]*"  # C's isspace, which atof and atoi skip
_ATOF = re.compile(_C_SPACE + r"[-+]?((\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|inf(inity)?|nan)",
                   re.IGNORECASE)
_ATOI = re.compile(_C_SPACE + r"[-+]?\d+")


class _Token(NamedTuple):
    kind: str  # word, num, string, eol, or the punctuation itself: ( ) [ ]
    text: str
    path: str
    line: int


class _Value(NamedTuple):
    """One value of a property as written, and where (no path: MobileSim's own)."""

    text: str
    path: str | None = None
    line: int | None = None


Where = tuple[str | None, int | None]


@dataclasses.dataclass
class _Entity:
    """A model as Stage's reader makes it: its Stage type, the name it was made by, the
    name its chain of file defines ends at, its properties (values by index) and its
    child models."""

    base: str
    kind: str
    root: str = ""
    where: Where = (None, None)
    props: dict[str, list[_Value]] = dataclasses.field(default_factory=dict)
    children: list[_Entity] = dataclasses.field(default_factory=list)

    def set(self, name: str, values: list[_Value]) -> None:
        """Stage's AddPropertyValue: the indices given are replaced, the others kept."""
        held = self.props.setdefault(name, [])
        held[: len(values)] = values


class _Define(NamedTuple):
    name: str
    parent: int  # the token of its parent's name, followed by its body
    path: str
    line: int


def _describe(token: _Token) -> str:
    if token.kind == "eol":
        return "a line break"
    if token.kind in ("word", "num"):
        return f"'{token.text}'"
    return f'"{token.text}"' if token.kind == "string" else f"'{token.kind}'"


def _atof(text: str) -> float:
    """C's atof: the number at the start of ``text``, else 0."""
    found = _ATOF.match(text)
    return float(found.group()) if found else 0.0


def _atoi(text: str) -> int:
    found = _ATOI.match(text)
    return int(found.group()) if found else 0


def _file_text(path: str, at: Where | None, budget: int) -> str:
    """A file's bytes as text, one character a byte (Stage reads bytes)."""
    where, what = (at, f'include "{path}": ') if at else ((path, None), "")
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            raise InputError(f"{what}not a regular file", *where)
        with open(path, "rb") as f:
            raw = f.read(min(MAX_FILE_BYTES, budget) + 1)
    except (FileNotFoundError, NotADirectoryError):
        raise InputError(f"{what}no such file", *where) from None
    except (OSError, ValueError) as err:  # ValueError: a NUL in the path
        raise InputError(f"{what}cannot read: {getattr(err, 'strerror', None) or err}",
                         *where) from None
    if len(raw) > budget:
        raise InputError(f"{what}the files included add up to more than "
                         f"{_MAX_READ_BYTES // 2**20} MiB", *where)
    if len(raw) > MAX_FILE_BYTES:
        raise InputError(f"{what}more than {MAX_FILE_BYTES // 2**20} MiB: not a model file",
                         *where)
    return raw.decode("latin-1")


class _World:
    """A file as Stage loads it: its tokens (includes spliced in), its top-level
    properties and its defines; `robot` makes a model of it."""

    def __init__(self, path: str):
        self.tokens: list[_Token] = []
        self._budget = _MAX_READ_BYTES
        self._read(path, None, 0)
        self.top = _Entity("world", "world")
        self.defines: list[_Define] = []
        self._parse()
        self.live: dict[str, _Define] = {}
        self.dead: list[_Define] = []
        for d in self.defines:
            if d.name in _STAGE_TYPES:
                raise InputError(f"define {d.name}: '{d.name}' is one of Stage's own types; "
                                 "redefining it would change every MobileSim model", d.path,
                                 d.line)
            if d.name in INC_NAMES or d.name in self.live:
                self.dead.append(d)
            else:
                self.live[d.name] = d
        self._models = 0
        self._active: list[str] = []

    def _read(self, path: str, at: Where | None, depth: int) -> None:
        """Stage's LoadTokens (worldfile.cc:283-381), blanks and comments dropped."""
        text = _file_text(path, at, self._budget)
        self._budget -= len(text)
        pos, line = 0, 1
        while pos < len(text):
            found = _TOKEN.match(text, pos)
            if found is None:
                char = text[pos]
                if char == '"':
                    raise InputError("unterminated string: a string must end on its line",
                                     path, line)
                shown = f"'{char}'" if " " < char < "\x7f" else f"byte 0x{ord(char):02x}"
                raise InputError(f"syntax error: {shown} is no part of Stage's syntax "
                                 "(MobileSim rejects the whole world)", path, line)
            kind, value, pos = found.lastgroup or "", found.group(), found.end()
            if kind == "eol":
                self.tokens.append(_Token("eol", "", path, line))
                line += 1
                continue
            if kind in ("space", "comment"):
                continue
            if kind == "string":
                value = value[1:-1]
            if len(value) > _MAX_TOKEN:
                raise InputError(f"a {kind} of {len(value)} characters: Stage reads at most "
                                 f"{_MAX_TOKEN}", path, line)
            self.tokens.append(_Token(value if kind == "punct" else kind, value, path, line))
            if kind == "word" and value == "include":
                pos = self._include(text, pos, path, line, depth)

    def _include(self, text: str, pos: int, path: str, line: int, depth: int) -> int:
        """``include "FILE"`` (worldfile.cc:470-578): the file's tokens follow at once."""
        blanks = _BLANKS.match(text, pos)
        if blanks is None or not text.startswith('"', blanks.end()):
            raise InputError('syntax error in include: it takes a blank, then "a file '
                             'name", on its line', path, line)
        found = _TOKEN.match(text, blanks.end())
        if found is None or found.lastgroup != "string":
            raise InputError("unterminated string: a string must end on its line", path, line)
        name = found.group()[1:-1]
        self.tokens += [_Token("string", name, path, line), _Token("eol", "", path, line)]
        if not name.startswith("/"):
            why = ("Stage does not expand '~'" if name.startswith("~") else
                   "MobileSim resolves a relative one against its temporary folder")
            raise InputError(f'include "{name}": {why}; give an absolute path', path, line)
        if depth >= _MAX_INCLUDE_DEPTH:
            raise InputError(f"includes nested more than {_MAX_INCLUDE_DEPTH} deep (does a "
                             "file include itself?)", path, line)
        self._read(name, (path, line), depth + 1)
        return found.end()

    def _fail(self, message: str, token: _Token) -> InputError:
        return InputError(message, token.path, token.line)

    def _parse(self) -> None:
        """Stage's ParseTokens (worldfile.cc:802-852): includes, defines, top-level
        properties."""
        i = 0
        while i < len(self.tokens):
            token = self.tokens[i]
            if token.kind == "eol":
                i += 1
            elif token.kind != "word":
                raise self._fail(f"syntax error: {_describe(token)} outside any property or "
                                 "define", token)
            elif token.text == "include":
                i += 3  # the word, its file name and the line's end the reader made
            elif token.text == "define":
                i = self._define(i) + 1
            else:
                i = self._word(self.top, i, 0) + 1

    def _define(self, i: int) -> int:
        """Records ``define NAME PARENT ( ... )``, its body unread (worldfile.cc:888-964);
        returns the index of its last ')'."""
        start, names, depth = self.tokens[i], [], 0
        for j in range(i + 1, len(self.tokens)):
            token = self.tokens[j]
            if token.kind == "word" and depth == 0:
                if len(names) == 2:
                    raise self._fail(f"define: extra word {_describe(token)} (define NAME "
                                     "PARENT ( ... ))", token)
                names.append(j)
            elif token.kind in ("word", ")") and len(names) < 2:
                raise self._fail("define needs a name and a parent type before its '('",
                                 token)
            elif token.kind == "(":
                depth += 1
            elif token.kind == ")":
                depth -= 1
                if depth < 0:
                    raise self._fail("define: a ')' before its '('", token)
                if depth == 0:
                    self.defines.append(_Define(self.tokens[names[0]].text, names[1],
                                                start.path, start.line))
                    return j
        raise self._fail("define has no closing ')'", start)

    def _word(self, owner: _Entity, i: int, depth: int) -> int:
        """A property or a child model of ``owner`` (worldfile.cc:969-1000, 1124-1201);
        returns the index of its last token."""
        name, k = self.tokens[i], i + 1
        while k < len(self.tokens) and self.tokens[k].kind == "eol":
            k += 1
        if k == len(self.tokens):
            raise self._fail(f"'{name.text}' needs a value or '(' after it", name)
        token = self.tokens[k]
        if token.kind == "(":
            if owner is self.top:
                raise self._fail(f"'{name.text} ( ... )' outside any define: MobileSim would "
                                 "add that model to its world; give robots as defines", name)
            child, end = self._entity(i, depth + 1)
            if child.base == "model":  # world.c:295-302, 410; a plain one crashes it
                raise self._fail(f"MobileSim cannot make a '{child.kind}' (Stage's 'model') "
                                 "inside a model: it aborts or crashes", name)
            owner.children.append(child)
            return end
        if token.kind not in ("num", "string", "["):
            raise self._fail(f"syntax error: '{name.text}' is followed by {_describe(token)}, "
                             "not a value or '('", token)
        if k > i + 1:
            raise self._fail(f"'{name.text}' and its value must be on one line", name)
        if token.kind != "[":
            owner.set(name.text, [_Value(token.text, token.path, token.line)])
            return k
        values = []
        for j in range(k + 1, len(self.tokens)):
            item = self.tokens[j]
            if item.kind == "]":
                owner.set(name.text, values)
                return j
            if item.kind not in ("num", "string"):
                raise self._fail(f"'{name.text}': a [tuple] holds numbers and strings on one "
                                 f"line, not {_describe(item)}", item)
            values.append(_Value(item.text, item.path, item.line))
        raise self._fail(f"'{name.text}': its [tuple] has no closing ']'", token)

    def _entity(self, i: int, depth: int) -> tuple[_Entity, int]:
        """The model made by the type name at token ``i`` and the body after it
        (worldfile.cc:1034-1119): the type's chain first, then the body. Returns it and
        the index of the body's ')'."""
        token = self.tokens[i]
        self._models += 1
        if depth > _MAX_DEPTH or self._models > _MAX_MODELS:
            raise self._fail(f"models nested more than {_MAX_DEPTH} deep or more than "
                             f"{_MAX_MODELS} models made", token)
        define = self.live.get(token.text)
        if define is None:
            entity = _builtin(token.text)
            if entity is None:
                raise self._fail(f"no model type '{token.text}': not a Stage type, a "
                                 "MobileSim model or a define of this file", token)
            entity.root = token.text
        else:
            if token.text in self._active:
                chain = " -> ".join([*self._active, token.text])
                raise self._fail(f"'{token.text}' derives from or contains itself ({chain})",
                                 token)
            self._active.append(token.text)
            entity, _ = self._entity(define.parent, depth + 1)
            self._active.pop()
            entity.kind = token.text
        entity.where = (token.path, token.line)
        macro = token.text not in _STAGE_TYPES
        opened, j = False, i + 1
        while j < len(self.tokens):
            item = self.tokens[j]
            if item.kind == ")":
                return entity, j
            if item.kind == "(":
                if opened and not macro:  # Stage would start a nested model here
                    raise self._fail("a second '(' in one model", item)
                opened = True
            elif item.kind == "word":
                j = self._word(entity, j, depth)
            elif item.kind != "eol":
                raise self._fail(f"syntax error: {_describe(item)} where a property's name "
                                 "or ')' belongs (a property takes one value or one [tuple])",
                                 item)
            j += 1
        raise self._fail(f"'{token.text} (' has no closing ')'", token)

    def robot(self, name: str) -> _Entity:
        """The model ``-r name`` makes (the define must be live)."""
        self._active = [name]
        entity, _ = self._entity(self.live[name].parent, 1)
        entity.kind = name
        return entity


def _values(props: dict[str, tuple]) -> dict[str, list[_Value]]:
    return {k: [_Value(v if isinstance(v, str) else repr(v)) for v in vs]
            for k, vs in props.items()}


def _catalog_entity(name: str) -> _Entity:
    """A built-in model's resolved facts as the Stage properties that give them."""
    spec = catalog.MODELS[name]
    props = {
        "size": spec.size_m, "origin": (*spec.origin_m, 0),
        "polygons": (1,), "polygon[0].points": (len(spec.polygon),),
        **{f"polygon[0].point[{k}]": p for k, p in enumerate(spec.polygon)},
        **{key: (pair[0], 0, pair[1]) for key, pair in
           (("max_speed", spec.max_speed), ("accel", spec.accel), ("decel", spec.decel))},
        "odom_error": spec.odom_error, "localization": ("odom",), "drive": (spec.drive,),
        "pioneer_robot_subtype": (spec.subtype,), "pioneer_angleconv": (spec.angle_conv,),
        "pioneer_distconv": (spec.dist_conv,)}
    entity = _Entity("position", name, props=_values(props))
    if spec.sonar is not None:
        sonar = spec.sonar
        entity.children.append(_Entity("ranger", "pioneerSonar", props=_values({
            "scount": (len(sonar.poses),), "projection_type": ("single",),
            **{f"spose[{i}]": p for i, p in enumerate(sonar.poses)},
            **{f"sview[{i}]": v for i, v in enumerate(sonar.views)},
            **{f"noise[{i}]": (n,) for i, n in enumerate(sonar.noise_m)}})))
    for laser in spec.lasers:
        entity.children.append(_Entity("laser", laser.kind, props=_values({
            "pose": laser.pose, "samples": (laser.samples,), "fov": (laser.fov_deg,),
            "range_min": (laser.range_m[0],), "range_max": (laser.range_m[1],),
            "noise": (laser.noise_m,), "reading_angle_error": (laser.angle_error_rad,),
            "reverse_scan": (int(laser.reverse_scan),)})))
    return entity


def _builtin(name: str) -> _Entity | None:
    """A fresh model of a type that is not the file's: MobileSim's or Stage's."""
    if name in catalog.MODELS:
        return _catalog_entity(name)
    if name in _MACROS:
        parent, props = _MACROS[name]
        entity = _builtin(parent)
        assert entity is not None
        entity.kind = name
        for key, values in _values(props).items():
            entity.set(key, values)
        return entity
    if name in _STAGE_TYPES or name in _INC_BOXES or name in _INC_ROBOTS:
        base = name if name in _STAGE_TYPES else "model" if name in _INC_BOXES else "position"
        return _Entity(base, name)
    return None


class _Reader:
    """Reads a model's properties as Stage does (worldfile.cc:1544-1836): atof and atoi,
    lengths and angles in the world's units, an absent property or index the default."""

    def __init__(self, metres: float, degrees: float, fallback: Where):
        self.metres, self.degrees, self.fallback = metres, degrees, fallback

    def where(self, entity: _Entity, *names: str, index: int = 0) -> Where:
        """Where the first of ``names`` that the model has is written, else the model."""
        for name in names:
            values = entity.props.get(name, ())
            value = values[min(index, len(values) - 1)] if values else None
            if value is not None and value.path is not None:
                return value.path, value.line
        return entity.where if entity.where[0] is not None else self.fallback

    def fail(self, entity: _Entity, message: str, *names: str, index: int = 0) -> InputError:
        return InputError(message, *self.where(entity, *names, index=index))

    def warn(self, entity: _Entity, message: str, *names: str) -> None:
        warnings.warn(str(self.fail(entity, message, *names)), stacklevel=3)

    def text(self, entity: _Entity, name: str, index: int = 0, scalar: bool = False
             ) -> str | None:
        values = entity.props.get(name)
        if values is None:
            return None
        if not values and scalar:  # Stage would read a NULL and crash
            raise self.fail(entity, f"{name} has no value", name)
        return values[index].text if index < len(values) else None

    def number(self, entity: _Entity, name: str, index: int, default: float,
               unit: float = 1.0, scalar: bool = False) -> float:
        text = self.text(entity, name, index, scalar)
        if text is None:
            return default
        value = _atof(text) * unit
        if not math.isfinite(value):
            raise self.fail(entity, f"{name} is {text}, not a finite number", name, index=index)
        return value

    def length(self, entity: _Entity, name: str, index: int, default: float,
               scalar: bool = False) -> float:
        return self.number(entity, name, index, default, self.metres, scalar)

    def angle(self, entity: _Entity, name: str, index: int, default: float,
              scalar: bool = False) -> float:
        return self.number(entity, name, index, default, self.degrees, scalar)

    def integer(self, entity: _Entity, name: str, default: int) -> int:
        text = self.text(entity, name, 0, scalar=True)
        return default if text is None else _atoi(text)

    def string(self, entity: _Entity, name: str, default: str) -> str:
        text = self.text(entity, name, 0, scalar=True)
        return default if text is None else text

    def pose(self, entity: _Entity, name: str) -> tuple[float, float, float]:
        """A pose [x y heading] (m, m, deg), zero where not given."""
        return (self.length(entity, name, 0, 0.0), self.length(entity, name, 1, 0.0),
                self.angle(entity, name, 2, 0.0))

    def require(self, entity: _Entity, ok: bool, message: str, *names: str,
                index: int = 0) -> None:
        if not ok:
            raise self.fail(entity, message, *names, index=index)


def _compose(a: tuple[float, float, float], b: tuple[float, float, float]
             ) -> tuple[float, float, float]:
    """Pose ``b`` given in the frame of pose ``a`` (Stage's stg_pose_sum, stage.c:719)."""
    cos, sin = math.cos(math.radians(a[2])), math.sin(math.radians(a[2]))
    return (a[0] + b[0] * cos - b[1] * sin, a[1] + b[0] * sin + b[1] * cos, a[2] + b[2])


def _convex(polygon: np.ndarray) -> bool:
    """Whether a counter-clockwise polygon with no repeated point is convex, has an area
    and goes round once: every vertex is on or left of every edge's line, and it turns
    360 degrees in all."""
    scale = np.abs(polygon).max() ** 2
    edges = np.roll(polygon, -1, axis=0) - polygon
    rel = polygon[None, :, :] - polygon[:, None, :]  # [edge i, vertex j]: vertex - start
    cross = edges[:, None, 0] * rel[:, :, 1] - edges[:, None, 1] * rel[:, :, 0]
    area = np.sum(polygon[:, 0] * np.roll(polygon[:, 1], -1)
                  - np.roll(polygon[:, 0], -1) * polygon[:, 1]) / 2
    nxt = np.roll(edges, -1, axis=0)
    turns = np.arctan2(edges[:, 0] * nxt[:, 1] - edges[:, 1] * nxt[:, 0],
                       (edges * nxt).sum(axis=1))
    return bool(cross.min() >= -1e-9 * scale and area > 1e-9 * scale
                and abs(turns.sum() - 2 * math.pi) < 1e-6)


def _outline(r: _Reader, robot: _Entity, size: tuple[float, float]
             ) -> tuple[tuple[float, float], ...]:
    """The body's one convex polygon, as written (model.c:2355-2398)."""
    count = r.integer(robot, "polygons", 0)
    if count <= 0:
        if "bitmap" in robot.props:
            raise r.fail(robot, "a body drawn from a bitmap is not supported: give it as "
                         "polygons 1 and polygon[0].point[k] [x y]", "bitmap")
        raise r.fail(robot, f"'{robot.kind}' has no polygon: Stage gives it no body (no "
                     "collisions); give polygons 1 and polygon[0].point[k] [x y]", "polygons")
    r.require(robot, count == 1, f"polygons {count}: mjxbot simulates one body polygon",
              "polygons")
    points = r.integer(robot, "polygon[0].points", 0)
    r.require(robot, 3 <= points <= MAX_POINTS, f"polygon[0].points {points}: a body "
              f"polygon has 3 to {MAX_POINTS} points", "polygon[0].points", "polygons")
    outline = []
    for k in range(points):
        key = f"polygon[0].point[{k}]"
        r.require(robot, len(robot.props.get(key, ())) >= 2, f"{key} [x y] is missing "
                  f"(polygon[0].points is {points})", key, "polygon[0].points")
        outline.append((r.length(robot, key, 0, 0.0), r.length(robot, key, 1, 0.0)))
    written = np.array(outline)
    span = written.max(axis=0) - written.min(axis=0)
    r.require(robot, bool(np.all(span > 0)), "the body polygon has no area (its points "
              "span no length or no width)", "polygon[0].points")
    scaled = model.normalize_polygon(written, *size)
    gaps = np.linalg.norm(np.roll(scaled, -1, axis=0) - scaled, axis=1)
    for k in np.flatnonzero(gaps <= 1e-9 * max(size)):
        again = f"polygon[0].point[{(k + 1) % points}]"
        raise r.fail(robot, f"{again} repeats the point before it", again)
    r.require(robot, _convex(model.counter_clockwise(scaled)), "the body polygon is not "
              "convex once scaled to the size (mjxbot simulates a convex body)",
              "polygon[0].points")
    return tuple(outline)


def _motion(r: _Reader, robot: _Entity, name: str, default: tuple[float, float],
            positive: bool) -> tuple[float, float]:
    """[x y a] of a speed or acceleration: x m/s, a rad/s (read as a length, as Stage)."""
    pair = (r.length(robot, name, 0, default[0]), r.length(robot, name, 2, default[1]))
    for index, value in zip((0, 2), pair):
        r.require(robot, value > 0 if positive else value >= 0, f"{name}[{index}] is "
                  f"{value:g}: it must be {'above' if positive else 'at least'} 0", name,
                  index=index)
    return pair


def _sonar(r: _Reader, ranger: _Entity) -> SonarSpec:
    """A ranger's transducers (model_ranger.c:131-220), in the robot's frame."""
    count = r.integer(ranger, "scount", 0)
    r.require(ranger, 0 <= count <= MAX_SONAR, f"scount {count}: a sonar has 0 to "
              f"{MAX_SONAR} transducers", "scount")
    mount = r.pose(ranger, "pose")
    if count == 0:
        r.warn(ranger, f"ranger '{ranger.kind}' sets no scount: Stage gives it 16 "
               "transducers at its centre, 22.5 degrees apart (0 to 5 m, no noise)")
        ring = _DEFAULT_RING
    else:
        projection = r.string(ranger, "projection_type", "single")
        r.require(ranger, projection == "single", f'projection_type "{projection}": '
                  'mjxbot casts one ray per transducer ("single")', "projection_type")
        common = tuple(r.angle(ranger, "sview", 2, _SVIEW[2]) if k == 2 else
                       r.length(ranger, "sview", k, _SVIEW[k]) for k in range(3))
        noise = r.number(ranger, "noise", 0, 0.0, scalar=True)
        poses, views, noises = [], [], []
        for i in range(count):
            view_key, noise_key = f"sview[{i}]", f"noise[{i}]"
            low, high = (r.length(ranger, view_key, k, common[k]) for k in range(2))
            fov = r.angle(ranger, view_key, 2, common[2])
            spread = r.number(ranger, noise_key, 0, noise, scalar=True)
            r.require(ranger, min(low, fov) >= 0 and high > 0 and (fov == 0 or low < high),
                      f"transducer {i}'s view [{low:g} {high:g} {fov:g}]: it needs 0 <= min "
                      "< max and a field of view of at least 0 (0: it always reads max)",
                      view_key, "sview")
            r.require(ranger, spread >= 0, f"transducer {i}'s noise {spread:g} is below 0",
                      noise_key, "noise")
            poses.append(r.pose(ranger, f"spose[{i}]"))
            views.append((low, high, fov))
            noises.append(spread)
        ring = SonarSpec(tuple(poses), tuple(views), tuple(noises))
    return dataclasses.replace(ring, poses=tuple(_compose(mount, p) for p in ring.poses))


def _laser(r: _Reader, laser: _Entity) -> LaserSpec:
    """A laser's scan (model_laser.c:160-190), its pose in the robot's frame."""
    samples = r.integer(laser, "samples", _LASER_SAMPLES)
    r.require(laser, 1 <= samples <= MAX_SAMPLES, f"samples {samples}: a laser takes 1 to "
              f"{MAX_SAMPLES} samples", "samples")
    low = r.length(laser, "range_min", 0, _LASER_RANGE[0], scalar=True)
    high = r.length(laser, "range_max", 0, _LASER_RANGE[1], scalar=True)
    r.require(laser, 0 <= low < high, f"range_min {low:g} and range_max {high:g}: they "
              "need 0 <= range_min < range_max", "range_max", "range_min")
    fov = r.angle(laser, "fov", 0, _LASER_FOV, scalar=True)
    r.require(laser, 0 < fov <= 360, f"fov {fov:g} degrees: it needs above 0 and at most 360",
              "fov")
    noise = r.number(laser, "noise", 0, 0.0, scalar=True)
    angle_error = r.number(laser, "reading_angle_error", 0, 0.0, scalar=True)
    r.require(laser, noise >= 0 and angle_error >= 0, f"noise {noise:g} and "
              f"reading_angle_error {angle_error:g} must be at least 0", "noise",
              "reading_angle_error")
    # Its beams start at its origin in its own frame (model_laser.c:514-515).
    pose = _compose(r.pose(laser, "pose"), r.pose(laser, "origin"))
    return LaserSpec(laser.kind, pose, samples, fov, (low, high), noise, angle_error,
                     r.integer(laser, "reverse_scan", 0) != 0)


def _spec(r: _Reader, robot: _Entity, name: str) -> RobotSpec:
    """What Stage and MobileSim read from a robot's model (model.c:2186-2398,
    model_position.c:454-680, StageInterface.cc:123-270)."""
    if robot.base != "position" or not (robot.root in catalog.MODELS
                                        or robot.root in ("pioneer", "position")):
        what = (f"a '{robot.root}', a MobileSim model mjxbot does not simulate"
                if robot.base == "position" else f"a Stage {robot.base}, not a robot")
        raise r.fail(robot, f"'{name}' is {what}: a robot derives from position, pioneer or "
                     f"a built-in model ({', '.join(catalog.MODELS)})")
    drive = r.string(robot, "drive", "diff")
    r.require(robot, drive != "omni", 'drive "omni": mjxbot simulates differential drive '
              '("diff")', "drive")
    if drive != "diff":
        r.warn(robot, f'drive "{drive}" is neither "diff" nor "omni": Stage drives it as '
               '"diff"', "drive")
    for key in ("odom_error_x", "odom_error_y", "odom_error_a"):
        r.require(robot, key not in robot.props, f"{key} (an odometry error range) is not "
                  "supported: give odom_error [x y a]", key)
    r.require(robot, len(robot.props.get("size", ())) >= 2, f"'{name}' has no size [length "
              "width]", "size")
    size = (r.length(robot, "size", 0, 0.0), r.length(robot, "size", 1, 0.0))
    r.require(robot, min(size) > 0, f"size [{size[0]:g} {size[1]:g}] must be above 0", "size")
    polygon = _outline(r, robot, size)
    odom_error = (r.length(robot, "odom_error", 0, _ODOM_ERROR[0]),
                  r.length(robot, "odom_error", 1, _ODOM_ERROR[1]),
                  r.angle(robot, "odom_error", 2, _ODOM_ERROR[2]))
    r.require(robot, min(odom_error) >= 0, "odom_error must be at least 0", "odom_error")
    localization = r.string(robot, "localization", "gps")
    if localization != "odom":
        if localization != "gps":
            r.warn(robot, f'localization "{localization}" is neither "odom" nor "gps": '
                   'Stage keeps its default, "gps"', "localization")
        r.warn(robot, 'localization "gps": MobileSim reports the robot\'s true pose as its '
               "odometry, so mjxbot simulates no odometry error", "localization")
        odom_error = (0.0, 0.0, 0.0)
    conv = {}
    for key, default in (("pioneer_angleconv", _ANGLE_CONV), ("pioneer_distconv", _DIST_CONV)):
        conv[key] = r.number(robot, key, 0, default, scalar=True)
        r.require(robot, 0 < conv[key] <= float(np.finfo(np.float32).max),
                  f"{key} {conv[key]:g} must be above 0", key)
    subtype = r.string(robot, "pioneer_robot_subtype", name)
    sonar, lasers = None, []
    for child in robot.children:
        if child.base == "ranger" and sonar is None:
            sonar = _sonar(r, child)
        elif child.base == "laser":
            lasers.append(_laser(r, child))
        else:
            why = ("MobileSim reads the first ranger only" if child.base == "ranger" else
                   "MobileSim reads only a robot's rangers and lasers")
            r.warn(child, f"'{child.kind}' ({child.base}) ignored: {why}")
    return RobotSpec(
        subtype=subtype, size_m=size,
        origin_m=(r.length(robot, "origin", 0, 0.0), r.length(robot, "origin", 1, 0.0)),
        polygon=polygon, max_speed=_motion(r, robot, "max_speed", _MAX_SPEED, True),
        accel=_motion(r, robot, "accel", _ACCEL, False),
        decel=_motion(r, robot, "decel", _DECEL, False), odom_error=odom_error,
        angle_conv=conv["pioneer_angleconv"], dist_conv=conv["pioneer_distconv"],
        sonar=sonar, lasers=tuple(lasers))


def _units(world: _World, fallback: Where) -> tuple[float, float]:
    """The world's length unit in m and angle unit in degrees (worldfile.cc:205-219)."""
    r = _Reader(1.0, 1.0, fallback)
    factors = []
    for key, known, default in (("unit_length", _LENGTH_UNITS, "m"),
                                ("unit_angle", _ANGLE_UNITS, "degrees")):
        unit = r.string(world.top, key, default)
        if unit not in known:
            r.warn(world.top, f'{key} "{unit}" is none of {", ".join(known)}: Stage keeps '
                   f'"{default}"', key)
        factors.append(known.get(unit, known[default]))
    return factors[0], factors[1]


def load_model(path: str, name: str) -> RobotModel:
    """Model ``name`` of the MobileSim model file at ``path`` (see the module); its
    warnings are shown only if it loads."""
    with warnings_held():
        return model.build(name, *read_spec(path, name), source=str(path))


def read_spec(path: str, name: str) -> tuple[RobotSpec, AriaParams]:
    """The facts of model ``name`` of the file at ``path`` and ARIA's parameters for its
    subtype: what `load_model` builds the model from."""
    path = str(path)
    if not _WORD.fullmatch(name):
        raise InputError(f"{name!r} is no model name: a define's name is a word of letters, "
                         "digits and . - _ [ ], starting with a letter", path)
    world = _World(path)
    if name not in world.live:
        mine = [d for d in world.dead if d.name == name]
        if mine:
            raise InputError(f"'{name}' is MobileSim's own model, defined before any file of "
                             "the user's: MobileSim would run its own; give yours another name",
                             mine[0].path, mine[0].line)
        raise InputError(f"no define of a model '{name}' (the file defines: "
                         f"{', '.join(world.live) or 'none'})", path)
    define = world.live[name]
    at: Where = (define.path, define.line)
    dead = [d for d in world.dead if d.path == path]
    if dead:
        warnings.warn(str(InputError(
            f"{len(dead)} define(s) ignored, as MobileSim's own or an earlier define of the "
            f"name comes first: {', '.join(d.name for d in dead)}", path, dead[0].line)),
            stacklevel=2)
    others = [key for key in world.top.props if key not in ("unit_length", "unit_angle")]
    if others:
        warnings.warn(str(InputError(f"top-level {', '.join(others)}: settings of MobileSim's "
                                     "world, not of the robot; mjxbot ignores them", path)),
                      stacklevel=2)
    metres, degrees = _units(world, at)
    r = _Reader(metres, degrees, at)
    robot = world.robot(name)
    if (metres, degrees) != (1.0, 1.0) and robot.root != "position":
        warnings.warn(str(InputError(
            f"unit_length and unit_angle apply to all of MobileSim's world: what '{name}' "
            f"inherits from '{robot.root}' (written in m and degrees) is read in them too",
            *at)), stacklevel=2)
    spec = _spec(r, robot, name)
    aria = catalog.ARIA.get(spec.subtype.lower())  # ARIA lower-cases it
    if aria is None:
        hint = ("" if "pioneer_robot_subtype" in robot.props else
                " (a model that sets no pioneer_robot_subtype reports its name)")
        raise InputError(f"robot {name}: ARIA has no parameters for subtype "
                         f"'{spec.subtype}' (known: {', '.join(sorted(catalog.ARIA))}){hint}",
                         *r.where(robot, "pioneer_robot_subtype"))
    return spec, aria
