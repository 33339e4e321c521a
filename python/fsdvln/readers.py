"""Readers for the files fsdvln writes (docs/formats.md), into dicts, lists and NumPy arrays.

Standard library and NumPy only, so that they work where the compiled module is not built. They
read our files; they are not a second validator: each checks the schema, the required fields,
their types and whatever its arrays are made from, and keeps every other field as the file has
it. A malformed file raises ValueError with one line in the words of the C++ readers
(`FILE: /json/pointer: expected ..., got ...`; `FILE:LINE: ...` in a JSON-lines file;
`FILE:LINE:COL: ...` for text that is not JSON). A missing file raises FileNotFoundError (an
OSError) whose message is `FILE: cannot open: No such file or directory`. The manual:
docs/python.md.
"""

import errno
import json
import math
import os
import re
import stat
import struct
import zlib

import numpy as np

__all__ = [
    "ACTION_NAMES",
    "Document",
    "Episodes",
    "Model",
    "Run",
    "Evaluation",
    "Dataset",
    "load_json",
    "load_jsonl",
    "load_world",
    "load_episodes",
    "load_trajectory",
    "load_metrics",
    "load_vocab",
    "load_manifest",
    "load_dataset",
    "load_run",
    "load_evaluation",
    "load_loss",
    "load_model",
    "load_png",
    "load_frame",
    "load_depth",
]

# Ids are positions (DESIGN.md, "Action set").
ACTION_NAMES = ("stop", "forward_3", "turn_left", "turn_right", "ascend", "descend", "forward_6",
                "forward_9")
_ACTION_IDS = {name: i for i, name in enumerate(ACTION_NAMES)}

_SHAPES = ("box", "cylinder", "tiered", "pagoda", "lshape", "dome", "house", "tree")
_ROUND_SHAPES = ("cylinder", "dome", "tree")
_STYLES = ("downtown", "industrial", "park", "village", "harbor")
# In worlds/words.h order: nearest-colour ties go to the first.
_COLOURS = {
    "white": (236, 236, 232), "grey": (128, 128, 128), "black": (32, 32, 36),
    "red": (196, 40, 36), "orange": (232, 128, 32), "yellow": (232, 208, 48),
    "green": (56, 140, 60), "blue": (44, 88, 184), "brown": (120, 76, 40),
    "beige": (216, 196, 156), "pink": (232, 140, 176), "purple": (120, 60, 150),
}
_MAX_BUILDING_LENGTH = 2000.0
_MAX_WORLD_COORDINATE = 16000.0
_MAX_BUILDINGS = 100000
_VOCAB_SPECIALS = ("<pad>", "<unk>", "<bos>", "<eos>", "<num>")
_LOSS_HEADER = "stage,step,loss,lr,grad_norm,samples_per_s"

_ABSENT = object()


# --- files and their errors ------------------------------------------------------------------

class _OneLine:
    """Keeps errno and filename for callers while the message is the C++ one-line error."""

    def __str__(self):
        return self.line


class _FileNotFound(_OneLine, FileNotFoundError):
    pass


class _IsADirectory(_OneLine, IsADirectoryError):
    pass


class _NotADirectory(_OneLine, NotADirectoryError):
    pass


class _PermissionDenied(_OneLine, PermissionError):
    pass


class _OtherOSError(_OneLine, OSError):
    pass


_OS_ERROR_CLASSES = {errno.ENOENT: _FileNotFound, errno.EISDIR: _IsADirectory,
                     errno.ENOTDIR: _NotADirectory, errno.EACCES: _PermissionDenied}


def _os_error(code, label, line):
    error = _OS_ERROR_CLASSES.get(code, _OtherOSError)(code, os.strerror(code), label)
    error.line = line
    return error


def _stat(label):
    try:
        return os.stat(label)
    except OSError as e:
        raise _os_error(e.errno, label, label + ": cannot open: " + os.strerror(e.errno)) from None


def _file_kind(mode):
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a pipe"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a regular file"


def _read_bytes(path):
    label = os.fspath(path)
    st = _stat(label)
    if stat.S_ISDIR(st.st_mode):
        raise _os_error(errno.EISDIR, label, label + ": expected a file, got a directory")
    # Only regular files: a pipe with no writer never opens, /dev/zero never ends.
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(label + ": expected a file, got " + _file_kind(st.st_mode))
    try:
        with open(label, "rb") as f:
            return label, f.read()
    except OSError as e:
        raise _os_error(e.errno, label, label + ": cannot open: " + os.strerror(e.errno)) from None


def _folder(path, what):
    label = os.fspath(path)
    if not stat.S_ISDIR(_stat(label).st_mode):
        raise _os_error(errno.ENOTDIR, label, label + ": expected a folder (" + what +
                        "), got a file")
    return label


def _resolve(base_file, relative):
    """A path named inside a file, relative to that file (absolute paths as they are)."""
    if os.path.isabs(relative):
        return relative
    return os.path.join(os.path.dirname(base_file), relative)


# --- JSON text -------------------------------------------------------------------------------

class _NotJson(Exception):
    def __init__(self, token, message):
        super().__init__(message)
        self.token = token
        self.message = message


def _refuse_constant(token):
    # Python reads NaN and Infinity; JSON and the C++ readers do not.
    raise _NotJson(token, "expected valid JSON, got " + token + " (not a JSON number)")


def _finite_float(token):
    value = float(token)
    if math.isinf(value):
        raise _NotJson(token, "expected a finite number, got %s (too large to represent)" % token)
    return value


def _bounded_int(token):
    # Past ~300 digits the C++ reader overflows a double; Python would refuse 4300 digits with
    # its own words.
    if len(token) > 300:
        raise _NotJson(token, "expected a finite number, got " + token[:40] +
                       "... (too large to represent)")
    return int(token)


def _line_col(text, offset):
    line = text.count("\n", 0, offset) + 1
    return "%d:%d" % (line, offset - (text.rfind("\n", 0, offset) + 1) + 1)


def _find_pointer(value, target_id, pointer=""):
    if id(value) == target_id:
        return pointer
    children = value.items() if isinstance(value, dict) else (
        enumerate(value) if isinstance(value, list) else ())
    for key, child in children:
        if isinstance(child, (dict, list)):
            found = _find_pointer(child, target_id, _child(pointer, key))
            if found is not None:
                return found
    return None


def _parse_json(data, label):
    """Bytes or text of one JSON document; label:LINE:COL for what is not JSON."""
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as e:
            prefix = data[:e.start].decode("utf-8", "replace")
            raise ValueError(label + ":" + _line_col(prefix, len(prefix)) +
                             ": expected valid JSON, got invalid UTF-8") from None
    else:
        text = data
    if text.startswith("\ufeff"):
        text = text[1:]
    duplicates = []

    def pairs(items):
        obj = dict(items)
        if len(obj) != len(items):
            seen = set()
            for key, _ in items:
                if key in seen:
                    duplicates.append((obj, key))
                    break
                seen.add(key)
        return obj

    try:
        value = json.loads(text, object_pairs_hook=pairs, parse_float=_finite_float,
                           parse_int=_bounded_int, parse_constant=_refuse_constant)
    except json.JSONDecodeError as e:
        if not text.strip(" \t\r\n"):
            what = "the file is empty"
        else:
            what = "a syntax error (" + e.msg[:1].lower() + e.msg[1:] + ")"
        raise ValueError("%s:%d:%d: expected valid JSON, got %s" % (label, e.lineno, e.colno, what)
                         ) from None
    except _NotJson as e:
        at = max(text.find(e.token), 0)
        raise ValueError(label + ":" + _line_col(text, at) + ": " + e.message) from None
    except RecursionError:
        raise ValueError(label + ": expected at most 64 levels of nesting, got more") from None
    if duplicates:
        obj, key = duplicates[0]
        where = _find_pointer(value, id(obj))
        pointer = _child(where, key) if where is not None else "/"
        raise ValueError('%s: %s: expected each key once, got a second "%s"'
                         % (label, pointer, key))
    return value


def _jsonl_values(data, label):
    """(line number, value) per non-blank line of a JSON-lines file."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise ValueError("%s:%d: expected valid JSON, got invalid UTF-8" % (label, line)) from None
    out = []
    for number, content in enumerate(text.split("\n"), start=1):
        if not content.strip(" \t\r"):
            continue
        try:
            value = _parse_json(content, label)
        except ValueError as e:
            # The parser counted within the one line it saw; name the file's line.
            message = str(e)
            prefix = label + ":1:"
            if message.startswith(prefix):
                message = "%s:%d:%s" % (label, number, message[len(prefix):])
            elif message.startswith(label + ": "):
                message = "%s:%d: %s" % (label, number, message[len(label) + 2:])
            raise ValueError(message) from None
        out.append((number, value))
    return out


# --- fields ----------------------------------------------------------------------------------

def _child(pointer, key):
    if isinstance(key, int):
        return "%s/%d" % (pointer, key)
    return pointer + "/" + key.replace("~", "~0").replace("/", "~1")


def _describe(value):
    """What a message says was found, as the C++ json::describe says it."""
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "an array of %d item%s" % (len(value), "" if len(value) == 1 else "s")
    text = json.dumps(value, ensure_ascii=False, separators=(",", ":"))
    return text if len(text) <= 60 else text[:57] + "..."


def _fail(source, pointer, expected, value):
    raise ValueError("%s: %s: expected %s, got %s" % (source, pointer or "/", expected,
                                                     _describe(value)))


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _finite(source, pointer, value, expected="a number"):
    if not _is_number(value):
        _fail(source, pointer, expected, value)
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        _fail(source, pointer, "a finite number", value)
    return number


def _integer(source, pointer, value, low, high):
    expected = "an integer from %d to %d" % (low, high)
    if isinstance(value, int) and not isinstance(value, bool):
        if low <= value <= high:
            return value
    elif isinstance(value, float) and value.is_integer() and low <= value <= high:
        return int(value)  # JSON does not tell 3.0 from 3
    _fail(source, pointer, expected, value)


def _numbers(source, pointer, value, count):
    expected = "an array of %d numbers" % count
    if not isinstance(value, list) or len(value) != count:
        _fail(source, pointer, expected, value)
    return [_finite(source, _child(pointer, i), v) for i, v in enumerate(value)]


class _Fields:
    """One JSON object's fields, read with the messages of the C++ ObjectReader."""

    def __init__(self, source, value, pointer=""):
        if not isinstance(value, dict):
            _fail(source, pointer, "an object", value)
        self.source = source
        self.value = value
        self.pointer = pointer

    def at(self, key):
        return _child(self.pointer, key)

    def get(self, key):
        return self.value.get(key, _ABSENT)

    def require(self, key, expected):
        if key not in self.value:
            raise ValueError("%s: %s: expected %s, got nothing (the field is missing)" %
                             (self.source, self.at(key), expected))
        return self.value[key]

    def fail(self, key, expected):
        _fail(self.source, self.at(key), expected, self.value[key])

    def number(self, key):
        return _finite(self.source, self.at(key), self.require(key, "a number"))

    def optional_number(self, key, default=None):
        v = self.get(key)
        return default if v is _ABSENT else _finite(self.source, self.at(key), v)

    def nullable_number(self, key):
        """Required, a number or null (None)."""
        v = self.require(key, "a number or null")
        return None if v is None else _finite(self.source, self.at(key), v, "a number or null")

    def positive(self, key):
        v = _finite(self.source, self.at(key), self.require(key, "a positive number"),
                    "a positive number")
        if not v > 0:
            self.fail(key, "a positive number")
        return v

    def integer(self, key, low, high):
        return _integer(self.source, self.at(key), self.require(key, "an integer"), low, high)

    def optional_integer(self, key, low, high, default=None):
        v = self.get(key)
        return default if v is _ABSENT else _integer(self.source, self.at(key), v, low, high)

    def boolean(self, key):
        v = self.require(key, "true or false")
        if not isinstance(v, bool):
            self.fail(key, "true or false")
        return v

    def string(self, key):
        """Required and non-empty, as the C++ readers want required strings."""
        v = self.require(key, "a non-empty string")
        if not isinstance(v, str) or not v:
            self.fail(key, "a non-empty string")
        return v

    def optional_string(self, key, default=None):
        v = self.get(key)
        if v is _ABSENT:
            return default
        if not isinstance(v, str):
            self.fail(key, "a string")
        return v

    def text(self, key):
        """Required, a string that may be empty."""
        v = self.require(key, "a string")
        if not isinstance(v, str):
            self.fail(key, "a string")
        return v

    def nullable_string(self, key):
        """Required, a string or null (None)."""
        v = self.require(key, "a string or null")
        if v is not None and not isinstance(v, str):
            self.fail(key, "a string or null")
        return v

    def word(self, key, words, extra=""):
        expected = "one of " + ", ".join(words) + extra
        v = self.require(key, expected)
        if v not in words:
            self.fail(key, expected)
        return v

    def optional_word(self, key, words, extra="", aliases=None):
        v = self.get(key)
        if v is _ABSENT:
            return None
        if isinstance(v, str) and aliases and v in aliases:
            return aliases[v]
        if not isinstance(v, str) or v not in words:
            self.fail(key, "one of " + ", ".join(words) + extra)
        return v

    def numbers(self, key, count):
        return _numbers(self.source, self.at(key),
                        self.require(key, "an array of %d numbers" % count), count)

    def optional_numbers(self, key, count):
        v = self.get(key)
        return None if v is _ABSENT else _numbers(self.source, self.at(key), v, count)

    def strings(self, key):
        """Optional array of non-empty strings; [] when absent."""
        v = self.get(key)
        if v is _ABSENT:
            return []
        if not isinstance(v, list):
            self.fail(key, "an array of strings")
        for i, s in enumerate(v):
            if not isinstance(s, str) or not s:
                _fail(self.source, _child(self.at(key), i), "a non-empty string", s)
        return v

    def object(self, key, expected):
        return _Fields(self.source, self.require(key, expected), self.at(key))

    def array(self, key, expected):
        v = self.require(key, expected)
        if not isinstance(v, list):
            self.fail(key, expected)
        return v

    def schema(self, schema):
        v = self.require("schema", '"%s"' % schema)
        if v != schema:
            self.fail("schema", '"%s"' % schema)


class Document(dict):
    """A JSON object exactly as the file holds it (every field, unknown ones included), with
    the NumPy arrays a reader derives from it as attributes. `path` is the file it came from."""

    path = None


def _document(value, label):
    doc = Document(value)
    doc.path = label
    return doc


def load_json(path, schema=None):
    """Any JSON file fsdvln writes (summary.json of a safety campaign, table or latency
    folders, bench output, a train config, ...).

    Returns a Document (a dict) when the top level is an object, else the value itself. With
    `schema`, the top level must be an object whose "schema" field is that string. Raises
    ValueError for text that is not JSON (FILE:LINE:COL) or another schema."""
    label, data = _read_bytes(path)
    value = _parse_json(data, label)
    if schema is not None:
        _Fields(label, value).schema(schema)
    return _document(value, label) if isinstance(value, dict) else value


def load_jsonl(path):
    """A JSON-lines file (timing.jsonl, events.jsonl, ...): a list of its values, one per
    non-blank line, objects as dicts. Errors name FILE:LINE:COL."""
    label, data = _read_bytes(path)
    return [value for _, value in _jsonl_values(data, label)]


def _jsonl_objects(path, schema=None):
    label, data = _read_bytes(path)
    out = []
    for number, value in _jsonl_values(data, label):
        source = "%s:%d" % (label, number)
        fields = _Fields(source, value)
        if schema is not None:
            fields.schema(schema)
        out.append((source, number, fields))
    return label, out


# --- worlds ----------------------------------------------------------------------------------

def _read_building(source, value, pointer):
    f = _Fields(source, value, pointer)
    building_id = f.string("id")
    if building_id == "ground":
        f.fail("id", 'an id other than "ground" (it names the ground)')
    shape = f.word("shape", _SHAPES)
    center = f.numbers("center", 2)
    size = f.numbers("size", 2)
    for i in range(2):
        if not (size[i] > 0 and size[i] <= _MAX_BUILDING_LENGTH):
            _fail(source, _child(f.at("size"), i), "a size from 0 to 2000 metres (exclusive of 0)",
                  value["size"][i])
    height = f.positive("height")
    if height > _MAX_BUILDING_LENGTH:
        f.fail("height", "a height from 0 to 2000 metres (exclusive of 0)")
    if shape in _ROUND_SHAPES and size[0] != size[1]:
        f.fail("size", "equal width and depth for a %s (its diameter twice)" % shape)
    yaw = f.optional_number("yaw_deg", 0.0)
    rgb = None
    if "rgb" in value:
        v = value["rgb"]
        if not isinstance(v, list) or len(v) != 3:
            f.fail("rgb", "an array of 3 integers from 0 to 255")
        for i, c in enumerate(v):
            if not (_is_number(c) and float(c).is_integer() and 0 <= c <= 255):
                _fail(source, _child(f.at("rgb"), i), "an integer from 0 to 255", c)
        rgb = tuple(int(c) for c in v)
    colour = f.optional_word("color", tuple(_COLOURS), " (or gray)", {"gray": "grey"})
    cut = (0.5, 0.5)
    if shape == "lshape":
        given = f.optional_numbers("cut", 2)
        if given is not None:
            for i in range(2):
                if not 0 < given[i] < 1:
                    _fail(source, _child(f.at("cut"), i), "a fraction in (0, 1)", value["cut"][i])
            cut = tuple(given)
    f.strings("tags")
    f.optional_string("name")
    if rgb is None:
        rgb = _COLOURS[colour or "grey"]
    if colour is None:
        colour = "grey" if "rgb" not in value else min(
            _COLOURS, key=lambda w: sum((a - b) ** 2 for a, b in zip(rgb, _COLOURS[w])))
    return {"id": building_id, "shape": shape, "center": center, "size": size, "height": height,
            "yaw_deg": yaw, "rgb": rgb, "color": colour, "cut": cut,
            "tags": value.get("tags", [])}


def _footprint_extent(b):
    """[xmin, ymin, xmax, ymax] of a building's footprint, as worlds/footprint.cpp turns it."""
    (cx, cy), (w, d) = b["center"], b["size"]
    hw, hd = w / 2, d / 2
    if b["shape"] in _ROUND_SHAPES:
        return [cx - hw, cy - hw, cx + hw, cy + hw]
    if b["shape"] == "lshape":
        x_cut, y_cut = hw - b["cut"][0] * w, hd - b["cut"][1] * d
        rects = [(-hw, x_cut, -hd, hd), (x_cut, hw, -hd, y_cut)]
    else:
        rects = [(-hw, hw, -hd, hd)]
    c, s = math.cos(math.radians(b["yaw_deg"])), math.sin(math.radians(b["yaw_deg"]))
    xs, ys = [], []
    for x0, x1, y0, y1 in rects:
        for qx, qy in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
            xs.append(cx + c * qx - s * qy)
            ys.append(cy + s * qx + c * qy)
    return [min(xs), min(ys), max(xs), max(ys)]


def _default_bounds(buildings):
    if not buildings:
        return [[-100.0, -100.0, 0.0], [100.0, 100.0, 150.0]]
    extents = np.array([_footprint_extent(b) for b in buildings])
    m = _MAX_WORLD_COORDINATE
    tallest = max(b["height"] for b in buildings)
    return [[max(-m, extents[:, 0].min() - 100), max(-m, extents[:, 1].min() - 100), 0.0],
            [min(m, extents[:, 2].max() + 100), min(m, extents[:, 3].max() + 100),
             max(150.0, tallest + 50)]]


def load_world(path):
    """A world, `fsdvln.world/1`.

    Returns a Document: the file's JSON object, with these attributes (B buildings, S streets):
    `ids` (list of B str), `index` (dict id -> building index), `shapes` (list of B shape
    words), `centers` (B, 2) float64, `sizes` (B, 2) float64 (width along the footprint's own
    x, depth), `heights` (B,) float64, `yaw_deg` (B,) float64 (0 when absent), `rgb` (B, 3)
    uint8 (the file's rgb, else its colour word's, else grey), `colors` (list of B colour
    words: the file's, `gray` read as `grey`, else the word nearest to rgb, else grey), `tags`
    (list of B lists), `bounds` (2, 3) float64 [min, max] (the file's, else the documented
    default from the footprints, turned ones by their corners), `bounds_given` (bool),
    `street_from`, `street_to` (S, 2) float64 and `street_width` (S,) float64.

    Checks the schema, each building's id (unique), shape word, centre, size, height, round
    shapes' equal sizes, rgb and colour word, and the streets' and bounds' numbers; not the
    overlaps, roofs or windows that `fsdvln world info` checks."""
    label, data = _read_bytes(path)
    f = _Fields(label, _parse_json(data, label))
    f.schema("fsdvln.world/1")
    f.optional_string("name")
    seed = f.get("seed")
    if seed is not _ABSENT and not (isinstance(seed, int) and not isinstance(seed, bool)
                                    and seed >= 0):
        f.fail("seed", "a non-negative integer")
    f.optional_word("style", _STYLES)
    raw = f.array("buildings", "an array of buildings")
    if len(raw) > _MAX_BUILDINGS:
        raise ValueError("%s: /buildings: expected at most %d buildings (the world limit), got %d"
                         % (label, _MAX_BUILDINGS, len(raw)))
    buildings = [_read_building(label, b, "/buildings/%d" % i) for i, b in enumerate(raw)]
    index = {}
    for i, b in enumerate(buildings):
        if b["id"] in index:
            raise ValueError('%s: /buildings/%d/id: expected an id no other building has, got "%s"'
                             " (also /buildings/%d/id)" % (label, i, b["id"], index[b["id"]]))
        index[b["id"]] = i
    streets = []
    if f.get("streets") is not _ABSENT:
        for i, s in enumerate(f.array("streets", "an array of streets")):
            sf = _Fields(label, s, "/streets/%d" % i)
            streets.append((sf.numbers("from", 2), sf.numbers("to", 2), sf.positive("width")))
    bounds_given = f.get("bounds") is not _ABSENT
    if bounds_given:
        bf = f.object("bounds", "an object {min, max}")
        bounds = [bf.numbers("min", 3), bf.numbers("max", 3)]
    else:
        bounds = _default_bounds(buildings)

    world = _document(f.value, label)
    world.ids = [b["id"] for b in buildings]
    world.index = index
    world.shapes = [b["shape"] for b in buildings]
    world.centers = np.array([b["center"] for b in buildings], np.float64).reshape(-1, 2)
    world.sizes = np.array([b["size"] for b in buildings], np.float64).reshape(-1, 2)
    world.heights = np.array([b["height"] for b in buildings], np.float64)
    world.yaw_deg = np.array([b["yaw_deg"] for b in buildings], np.float64)
    world.rgb = np.array([b["rgb"] for b in buildings], np.uint8).reshape(-1, 3)
    world.colors = [b["color"] for b in buildings]
    world.tags = [b["tags"] for b in buildings]
    world.bounds = np.array(bounds, np.float64)
    world.bounds_given = bounds_given
    world.street_from = np.array([s[0] for s in streets], np.float64).reshape(-1, 2)
    world.street_to = np.array([s[1] for s in streets], np.float64).reshape(-1, 2)
    world.street_width = np.array([s[2] for s in streets], np.float64)
    return world


# --- episodes --------------------------------------------------------------------------------

def _wrap_deg(deg):
    w = math.fmod(deg, 360.0)
    if w <= -180.0:
        w += 360.0
    if w > 180.0:
        w -= 360.0
    return w


def _action_ids(source, pointer, names):
    ids = []
    for i, name in enumerate(names):
        if isinstance(name, str) and name in _ACTION_IDS:
            ids.append(_ACTION_IDS[name])
        else:
            _fail(source, _child(pointer, i), "an action name (%s)" % ", ".join(ACTION_NAMES), name)
    return np.array(ids, np.int64)


def _read_pose(parent, key, expected):
    f = parent.object(key, expected)
    return f.numbers("position", 3), _wrap_deg(f.number("yaw_deg"))


def _read_episode(source, label, f):
    e = _document(f.value, label)
    f.string("episode_id")
    world = f.string("world")
    f.string("instruction")
    position, e.start_yaw_deg = _read_pose(f, "start", "an object {position, yaw_deg}")
    e.start_position = np.array(position, np.float64)
    goal = f.object("goal", "an object {position}")
    e.goal_position = np.array(goal.numbers("position", 3), np.float64)
    e.goal_radius_m = goal.positive("radius_m") if "radius_m" in goal.value else 20.0
    f.optional_string("split")
    e.reference_path = None
    if f.get("reference_path") is not _ABSENT:
        expected = "an array of [x, y, z, yaw_deg] poses"
        poses = f.array("reference_path", expected)
        if not poses:
            f.fail("reference_path", expected)
        rows = []
        for i, p in enumerate(poses):
            pointer = _child(f.at("reference_path"), i)
            if not isinstance(p, list) or len(p) != 4:
                _fail(source, pointer, "an array of 4 numbers [x, y, z, yaw_deg]", p)
            row = [_finite(source, _child(pointer, k), p[k]) for k in range(4)]
            row[3] = _wrap_deg(row[3])
            rows.append(row)
        e.reference_path = np.array(rows, np.float64)
    e.reference_actions = None
    if f.get("reference_actions") is not _ABSENT:
        expected = 'an array of action names ending with "stop"'
        names = f.array("reference_actions", expected)
        if not names:
            f.fail("reference_actions", expected)
        e.reference_actions = _action_ids(source, f.at("reference_actions"), names)
        if e.reference_actions[-1] != 0:
            _fail(source, _child(f.at("reference_actions"), len(names) - 1),
                  '"stop" as the last reference action', names[-1])
    if e.reference_path is not None and e.reference_actions is not None:
        moves = int(np.count_nonzero(e.reference_actions))
        if len(e.reference_path) != moves + 1:
            raise ValueError("%s: /: expected a reference_path of %d poses (the start, then one per"
                             " reference action other than stop), got %d poses"
                             % (source, moves + 1, len(e.reference_path)))
    f.strings("landmarks")
    if f.get("clauses") is not _ABSENT:
        for i, c in enumerate(f.array("clauses", "an array of {text, actions}")):
            cf = _Fields(source, c, _child(f.at("clauses"), i))
            cf.string("text")
            span = cf.require("actions", "an array [first, last]")
            if not (isinstance(span, list) and len(span) == 2 and
                    all(isinstance(x, int) and not isinstance(x, bool) for x in span) and
                    0 <= span[0] <= span[1]):
                cf.fail("actions", "[first, last], 0-based indices into reference_actions with "
                        "first <= last")
    e.max_steps = f.optional_integer("max_steps", 1, 1000000, 100)
    e.world_path = _resolve(label, world)
    return e


class Episodes(list):
    """The episodes of one file, in file order: a list of Documents. `path` is the file."""

    path = None

    def __repr__(self):
        return "<Episodes: %d from %s>" % (len(self), self.path)


def load_episodes(path):
    """An episode file: `fsdvln.episode/1` objects, one per line (blank lines skipped).

    Returns Episodes, a list of Documents in file order, each the line's JSON object with
    attributes `line` (its line number), `world_path` (the world file resolved against the
    episode file's folder), `start_position` (3,) float64, `start_yaw_deg` (float, wrapped to
    (-180, 180]), `goal_position` (3,) float64, `goal_radius_m` (float, 20 when absent),
    `reference_path` ((K, 4) float64 [x, y, z, yaw_deg], yaw wrapped; None without one),
    `reference_actions` ((A,) int64 action ids, see ACTION_NAMES; None without them) and
    `max_steps` (int, 100 when absent). The list itself has `path`, `ids` (list of str),
    `start_positions` (E, 3), `start_yaw_deg` (E,), `goal_positions` (E, 3), `goal_radius_m`
    (E,) float64 and `max_steps` (E,) int64.

    Errors name the line: `eps.jsonl:2: /start/yaw_deg: expected a number, got "east"`."""
    label, lines = _jsonl_objects(path, "fsdvln.episode/1")
    episodes = Episodes()
    episodes.path = label
    for source, number, fields in lines:
        e = _read_episode(source, label, fields)
        e.line = number
        episodes.append(e)
    episodes.ids = [e["episode_id"] for e in episodes]
    episodes.start_positions = np.array([e.start_position for e in episodes]).reshape(-1, 3)
    episodes.start_yaw_deg = np.array([e.start_yaw_deg for e in episodes], np.float64)
    episodes.goal_positions = np.array([e.goal_position for e in episodes]).reshape(-1, 3)
    episodes.goal_radius_m = np.array([e.goal_radius_m for e in episodes], np.float64)
    episodes.max_steps = np.array([e.max_steps for e in episodes], np.int64)
    return episodes


# --- trajectories and metrics ----------------------------------------------------------------

_REASONS = ("stop", "collision", "step_limit", "out_of_bounds")


def _nan(value):
    return math.nan if value is None else value


def load_trajectory(path):
    """A run dump's trajectory.json, `fsdvln.trajectory/1`.

    Returns a Document: the file's JSON object (the step records in "steps", as written), with
    attributes over its N step records (step 0, the start, first): `step` (N,) int64,
    `positions` (N, 3) float64, `yaw_deg` (N,) float64, `actions` (N,) int64 (the action that
    led to the step, an id of ACTION_NAMES; -1 for null, i.e. at step 0), `action_names` (list
    of N str or None), `altitude_m`, `sim_time_s` (N,) float64, `clearance_m` and
    `decision_ms` (N,) float64 (NaN for null), `collided`, `done` (N,) bool, `reasons` (list of
    N str or None) and `reason` (the last record's)."""
    label, data = _read_bytes(path)
    f = _Fields(label, _parse_json(data, label))
    f.schema("fsdvln.trajectory/1")
    f.nullable_string("episode_id")
    f.string("world")
    f.text("instruction")
    records = f.array("steps", "a non-empty array of step records")
    if not records:
        f.fail("steps", "a non-empty array of step records")
    columns = {name: [] for name in ("step", "action_names", "positions", "yaw_deg",
                                     "altitude_m", "clearance_m", "sim_time_s", "collided",
                                     "done", "reasons", "decision_ms")}
    for i, record in enumerate(records):
        r = _Fields(label, record, "/steps/%d" % i)
        action = r.nullable_string("action")
        if action is not None and action not in _ACTION_IDS:
            r.fail("action", "an action name (%s) or null" % ", ".join(ACTION_NAMES))
        reason = r.nullable_string("reason")
        if reason is not None and reason not in _REASONS:
            r.fail("reason", "null or one of " + ", ".join(_REASONS))
        position, yaw = _read_pose(r, "pose", "an object {position, yaw_deg}")
        # decision_ms is null until a policy fills it, and absent from older records.
        decision = r.nullable_number("decision_ms") if "decision_ms" in record else None
        for name, value in (("step", r.integer("step", 0, 10 ** 9)), ("action_names", action),
                            ("positions", position), ("yaw_deg", yaw),
                            ("altitude_m", r.number("altitude_m")),
                            ("clearance_m", _nan(r.nullable_number("clearance_m"))),
                            ("sim_time_s", r.number("sim_time_s")),
                            ("collided", r.boolean("collided")), ("done", r.boolean("done")),
                            ("reasons", reason), ("decision_ms", _nan(decision))):
            columns[name].append(value)
    t = _document(f.value, label)
    for name, dtype in (("step", np.int64), ("positions", np.float64), ("yaw_deg", np.float64),
                        ("altitude_m", np.float64), ("clearance_m", np.float64),
                        ("sim_time_s", np.float64), ("collided", bool), ("done", bool),
                        ("decision_ms", np.float64)):
        setattr(t, name, np.array(columns[name], dtype))
    t.action_names = columns["action_names"]
    t.actions = np.array([-1 if a is None else _ACTION_IDS[a] for a in t.action_names], np.int64)
    t.reasons = columns["reasons"]
    t.reason = t.reasons[-1]
    return t


def _check_metrics(source, value, pointer=""):
    f = _Fields(source, value, pointer)
    f.schema("fsdvln.metrics/1")
    f.string("convention")
    for key in ("ne_m", "path_length_m", "mission_time_s"):
        f.number(key)
    for key in ("success", "oracle_success", "collided"):
        f.boolean(key)
    for key in ("spl", "ndtw", "sdtw"):
        f.nullable_number(key)
    f.integer("steps", 0, 10 ** 9)
    return f.value


def load_metrics(path):
    """A run dump's metrics.json, `fsdvln.metrics/1` (one episode's metrics).

    Returns a Document, the file's JSON object as it is: `convention`, `ne_m`, `success`,
    `oracle_success`, `spl`, `ndtw`, `sdtw` (None for null), `path_length_m`, `steps`,
    `collided`, `mission_time_s`; each checked for its type."""
    label, data = _read_bytes(path)
    return _document(_check_metrics(label, _parse_json(data, label)), label)


# --- data sets -------------------------------------------------------------------------------

def _check_vocab(label, value):
    f = _Fields(label, value)
    f.schema("fsdvln.vocab/1")
    if f.get("config") is not _ABSENT:
        c = f.object("config", "an object {min_count, max_size}")
        c.optional_integer("min_count", 1, 1 << 30)
        c.optional_integer("max_size", 0, 1 << 30)
    tokens = f.require("tokens", "an array of token strings")
    if not isinstance(tokens, list) or len(tokens) < len(_VOCAB_SPECIALS):
        f.fail("tokens", "an array starting with the special tokens")
    index = {}
    for i, t in enumerate(tokens):
        pointer = "/tokens/%d" % i
        if not isinstance(t, str) or not t:
            _fail(label, pointer, "a non-empty string", t)
        if i < len(_VOCAB_SPECIALS) and t != _VOCAB_SPECIALS[i]:
            _fail(label, pointer, '"%s"' % _VOCAB_SPECIALS[i], t)
        if t in index:
            _fail(label, pointer, "a token that appears once", t)
        index[t] = i
    counts = [0] * len(tokens)
    if f.get("counts") is not _ABSENT:
        counts = f.value["counts"]
        if not isinstance(counts, list) or len(counts) != len(tokens):
            f.fail("counts", "an array as long as /tokens")
        for i, c in enumerate(counts):
            if not (isinstance(c, int) and not isinstance(c, bool) and c >= 0):
                _fail(label, "/counts/%d" % i, "a non-negative integer", c)
    vocab = _document(f.value, label)
    vocab.index = index
    vocab.counts = np.array(counts, np.int64)
    return vocab


def load_vocab(path):
    """A vocabulary, `fsdvln.vocab/1` (a data set's vocab.json).

    Returns a Document with attributes `index` (dict token -> id; ids are positions in
    "tokens", the five specials first) and `counts` ((V,) int64, zeros when absent). Checks the
    specials, that every token is a non-empty string appearing once, and the counts."""
    label, data = _read_bytes(path)
    return _check_vocab(label, _parse_json(data, label))


def load_manifest(path):
    """A data set's manifest.json, `fsdvln.manifest/1`.

    Returns a Document (the JSON object as it is) with attribute `splits`: dict split name ->
    {"path": the split file resolved against the manifest's folder, "episodes": int}. Checks
    the schema and each split's `file` and `episodes`; the rest is the build's record and is
    left as it is."""
    label, data = _read_bytes(path)
    f = _Fields(label, _parse_json(data, label))
    f.schema("fsdvln.manifest/1")
    splits = {}
    s = f.object("splits", "an object {train, val_seen, val_unseen}")
    for name in s.value:
        split = s.object(name, "an object {file, episodes, worlds}")
        splits[name] = {"path": _resolve(label, split.string("file")),
                        "episodes": split.integer("episodes", 0, 10 ** 9)}
    manifest = _document(f.value, label)
    manifest.splits = splits
    return manifest


class Dataset:
    """A data set folder (`fsdvln dataset build`): `path`, `manifest` (see load_manifest),
    `vocab` (see load_vocab; None without vocab.json), `splits` (dict split name -> split file
    path, from the manifest), `world_paths` (sorted paths of DIR/worlds/*.json). Episodes are
    read when asked: `episodes(split)` returns load_episodes of that split's file."""

    def __init__(self, path):
        self.path = _folder(path, "a data set")
        self.manifest = load_manifest(os.path.join(self.path, "manifest.json"))
        vocab = os.path.join(self.path, "vocab.json")
        self.vocab = load_vocab(vocab) if os.path.exists(vocab) else None
        self.splits = {name: s["path"] for name, s in self.manifest.splits.items()}
        worlds = os.path.join(self.path, "worlds")
        self.world_paths = sorted(os.path.join(worlds, n) for n in os.listdir(worlds)
                                  if n.endswith(".json")) if os.path.isdir(worlds) else []

    def episodes(self, split):
        if split not in self.splits:
            raise KeyError("%s: no split %r (the manifest names %s)" %
                           (self.path, split, ", ".join(self.splits)))
        return load_episodes(self.splits[split])

    def __repr__(self):
        return "<Dataset %s: %s>" % (self.path, ", ".join(
            "%s %d" % (n, s["episodes"]) for n, s in self.manifest.splits.items()))


def load_dataset(path):
    """A data set folder: a Dataset (manifest, vocabulary, split paths, episodes on demand)."""
    return Dataset(path)


# --- run dumps and evaluations ---------------------------------------------------------------

def _numbered(folder, pattern):
    """{number: path} of the files in `folder` whose names match `pattern` (one group)."""
    if not os.path.isdir(folder):
        return {}
    out = {}
    for name in os.listdir(folder):
        m = re.fullmatch(pattern, name)
        if m:
            out[int(m.group(1))] = os.path.join(folder, name)
    return dict(sorted(out.items()))


def _optional(path, reader):
    return reader(path) if os.path.exists(path) else None


class Run:
    """A run dump folder (`fsdvln play --out DIR`, `eval --dumps`, safety dumps).

    Attributes: `path`; `trajectory` (see load_trajectory); `metrics` (see load_metrics; None
    without a goal); `timing`, `events` (lists of the timing.jsonl / events.jsonl lines as
    dicts; None when the run wrote none); `frame_paths`, `depth_paths`, `depth_mm_paths` (lists
    of the files of frames/, depth/ and depth_mm/ in step order; [] when the folder was not
    dumped); `topdown_path`, `montage_path`, `video_path` (None when absent).

    Images are read when asked: `frame(step)` (H, W, 3) uint8 RGB, `depth(step, far=None)`
    (H, W) float32 metres from depth_mm/ (see load_depth), `depth_rgb(step)` the colour-mapped
    depth/ image (H, W, 3) uint8, `frames()` every frame stacked, (N, H, W, 3) uint8."""

    def __init__(self, path):
        self.path = _folder(path, "a run dump")
        self.trajectory = load_trajectory(self._file("trajectory.json"))
        self.metrics = _optional(self._file("metrics.json"), load_metrics)
        self.timing = _optional(self._file("timing.jsonl"), load_jsonl)
        self.events = _optional(self._file("events.jsonl"), load_jsonl)
        self._images = {folder: _numbered(self._file(folder), r"(\d{4,})\.png")
                        for folder in ("frames", "depth", "depth_mm")}
        self.frame_paths = list(self._images["frames"].values())
        self.depth_paths = list(self._images["depth"].values())
        self.depth_mm_paths = list(self._images["depth_mm"].values())
        self.topdown_path, self.montage_path, self.video_path = (
            self._file(name) if os.path.exists(self._file(name)) else None
            for name in ("topdown.png", "montage.png", "video.mp4"))

    def _file(self, name):
        return os.path.join(self.path, name)

    def _image(self, folder, step):
        path = self._images[folder].get(step)
        if path is None:
            path = os.path.join(self.path, folder, "%04d.png" % step)
            raise _os_error(errno.ENOENT, path, path + ": cannot open: No such file or directory")
        return path

    def frame(self, step):
        return load_frame(self._image("frames", step))

    def depth(self, step, far=None):
        return load_depth(self._image("depth_mm", step), far)

    def depth_rgb(self, step):
        return load_frame(self._image("depth", step))

    def frames(self):
        return np.stack([load_frame(p) for p in self.frame_paths]) if self.frame_paths else \
            np.zeros((0, 0, 0, 3), np.uint8)

    def __repr__(self):
        return "<Run %s: %d steps, %d frames>" % (self.path, len(self.trajectory.step),
                                                  len(self.frame_paths))


def load_run(path):
    """A run dump folder: a Run (trajectory, metrics, timing, image paths; images on demand)."""
    return Run(path)


# Summary schema -> the field that counts the folder's episodes.jsonl lines. A Python
# evaluation (fsdvln.EvalWriter) writes the same lines beside a summary of its own.
_EVAL_SCHEMAS = {"fsdvln.eval/1": "episodes", "fsdvln.eval_shard/1": "shard_episodes",
                 "fsdvln.python_eval/1": "episodes"}
_EVAL_COLUMNS = {  # episodes.jsonl metrics -> NumPy dtype; null becomes NaN
    "ne_m": np.float64, "success": bool, "oracle_success": bool, "spl": np.float64,
    "ndtw": np.float64, "sdtw": np.float64, "path_length_m": np.float64, "steps": np.int64,
    "collided": bool, "mission_time_s": np.float64,
}


class Evaluation:
    """An evaluation folder (`fsdvln eval --out DIR`), a shard folder of `eval --shard`, or the
    folder of a Python evaluation (fsdvln.EvalWriter).

    Attributes: `path`; `summary` (summary.json as a Document, schema `fsdvln.eval/1`,
    `fsdvln.eval_shard/1` or `fsdvln.python_eval/1`); `episodes` (the episodes.jsonl lines as
    dicts, in index order); `timing` (the timing.jsonl lines as dicts; None without the file);
    `table` (dict of NumPy arrays over the episodes: `index` int64, `steps` int64, `ne_m`,
    `spl`, `ndtw`, `sdtw`, `path_length_m`, `mission_time_s` float64 with NaN for null,
    `success`, `oracle_success`, `collided` bool, and `reason`, a list of str or None);
    `dump_paths` (dict episode index -> its run dump folder under dumps/). `run(index)` loads
    one dump (KeyError for an episode without one)."""

    def __init__(self, path):
        self.path = _folder(path, "an evaluation")
        summary_path = os.path.join(self.path, "summary.json")
        label, data = _read_bytes(summary_path)
        f = _Fields(label, _parse_json(data, label))
        schemas = " or ".join('"%s"' % name for name in _EVAL_SCHEMAS)
        schema = f.require("schema", schemas)
        if not isinstance(schema, str) or schema not in _EVAL_SCHEMAS:
            f.fail("schema", schemas)
        f.text("policy")
        count_key = _EVAL_SCHEMAS[schema]
        expected = f.integer(count_key, 0, 10 ** 9)
        self.summary = _document(f.value, label)

        episodes_path, lines = _jsonl_objects(os.path.join(self.path, "episodes.jsonl"))
        self.episodes = []
        for source, _, e in lines:
            e.integer("index", 0, 10 ** 9)
            e.string("episode_id")
            e.integer("steps", 0, 10 ** 9)
            e.nullable_string("reason")
            _check_metrics(source, e.require("metrics", "an fsdvln.metrics/1 object"),
                           "/metrics")
            self.episodes.append(e.value)
        if len(self.episodes) != expected:
            raise ValueError("%s: expected %d lines (summary.json's %s), got %d" % (
                episodes_path, expected, count_key, len(self.episodes)))
        self.timing = _optional(os.path.join(self.path, "timing.jsonl"), load_jsonl)
        self.table = {"index": np.array([e["index"] for e in self.episodes], np.int64)}
        for key, dtype in _EVAL_COLUMNS.items():
            values = [e["metrics"][key] for e in self.episodes]
            if dtype is np.float64:
                values = [_nan(v) for v in values]
            self.table[key] = np.array(values, dtype)
        self.table["reason"] = [e["reason"] for e in self.episodes]
        self.dump_paths = _numbered(os.path.join(self.path, "dumps"), r"(\d{5,})")

    def run(self, index):
        if index not in self.dump_paths:
            raise KeyError("%s: no run dump of episode %d (dumps of %s)" % (
                self.path, index, list(self.dump_paths) or "none"))
        return Run(self.dump_paths[index])

    def __repr__(self):
        return "<Evaluation %s: %s, %d episodes>" % (self.path, self.summary.get("policy"),
                                                     len(self.episodes))


def load_evaluation(path):
    """An evaluation (or shard) folder: an Evaluation (summary, episode lines, timing, a table
    of NumPy columns, dumps on demand)."""
    return Evaluation(path)


# --- training loss ---------------------------------------------------------------------------

_DECIMAL = re.compile(r"-?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_LOSS_FIELDS = ("stage", "step", "loss", "lr", "grad_norm", "samples_per_s")


def _quoted(text):
    return "'" + (text[:40] + "..." if len(text) > 40 else text) + "'"


def load_loss(path):
    """A training run's loss.csv (`fsdvln train`), or a run folder holding one.

    Returns a dict of (R,) NumPy arrays, one per column, in file order: `stage`, `step` int64;
    `loss`, `lr`, `grad_norm`, `samples_per_s` float64. Checked as `fsdvln figure loss` checks
    it: the exact header, 6 fields a row, stage 1 then 2, steps increasing, plain decimal
    numbers >= 0 (`RUN/loss.csv:LINE: FIELD: expected ..., got '...'`)."""
    label = os.fspath(path)
    if os.path.isdir(label):
        label = os.path.join(label, "loss.csv")
    label, data = _read_bytes(label)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(label + ": expected UTF-8 text, got other bytes") from None
    if not text:
        raise ValueError("%s:1: expected the header %s, got an empty file" % (label, _LOSS_HEADER))
    rows = text.split("\n")
    if text.endswith("\n"):
        rows.pop()
    if rows[0] != _LOSS_HEADER:
        raise ValueError("%s:1: expected the header %s, got %s" % (label, _LOSS_HEADER,
                                                                  _quoted(rows[0])))
    columns = [[] for _ in _LOSS_FIELDS]
    stage2_line = 0
    for line, row in enumerate(rows[1:], start=2):
        where = "%s:%d: " % (label, line)
        fields = row.split(",")
        if len(fields) != 6:
            raise ValueError(where + "expected 6 fields (%s), got %d%s" % (
                _LOSS_HEADER, 0 if not row else len(fields), " (an empty line)" if not row else ""))
        if fields[0] not in ("1", "2"):
            raise ValueError(where + "stage: expected 1 or 2, got " + _quoted(fields[0]))
        stage = int(fields[0])
        if stage == 2 and not stage2_line:
            stage2_line = line
        if stage == 1 and stage2_line:
            raise ValueError(where + "stage: expected 2 (stage 2 began at line %d), got 1"
                             % stage2_line)
        after = columns[1][-1] if columns[1] else 0
        step = int(fields[1]) if re.fullmatch(r"-?\d+", fields[1]) else -1
        if step <= after:
            raise ValueError(where + "step: expected an integer > %d%s, got %s" % (
                after, " (the step of line %d)" % (line - 1) if columns[1] else "",
                _quoted(fields[1])))
        columns[0].append(stage)
        columns[1].append(step)
        for k in range(2, 6):
            value = float(fields[k]) if _DECIMAL.fullmatch(fields[k]) else math.nan
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(where + "%s: expected a finite number >= 0, got %s" % (
                    _LOSS_FIELDS[k], _quoted(fields[k])))
            columns[k].append(value)
    if not columns[0]:
        raise ValueError(label + ": expected at least one row after the header, got none")
    return {name: np.array(values, np.int64 if k < 2 else np.float64)
            for k, (name, values) in enumerate(zip(_LOSS_FIELDS, columns))}


# --- model files (safetensors) ---------------------------------------------------------------

def _float8_e4m3_table():
    # PyTorch's float8_e4m3fn: bias 7, no infinities, S.1111.111 is NaN.
    table = np.empty(256, np.float32)
    for b in range(256):
        sign = -1.0 if b & 0x80 else 1.0
        exponent, mantissa = (b >> 3) & 15, b & 7
        if exponent == 15 and mantissa == 7:
            table[b] = math.nan
        elif exponent == 0:
            table[b] = sign * mantissa * 2.0 ** -9
        else:
            table[b] = sign * (1 + mantissa / 8) * 2.0 ** (exponent - 7)
    return table


_F8_E4M3 = None


def _bf16(raw):
    return (raw.view("<u2").astype(np.uint32) << 16).view(np.float32)


def _f8_e5m2(raw):
    return (raw.astype(np.uint16) << 8).view(np.float16).astype(np.float32)


def _f8_e4m3(raw):
    global _F8_E4M3
    if _F8_E4M3 is None:
        _F8_E4M3 = _float8_e4m3_table()
    return _F8_E4M3[raw]


# safetensors dtype -> (bytes per element, NumPy dtype of the stored bytes, conversion or None)
_DTYPES = {
    "BOOL": (1, np.bool_, None), "U8": (1, np.uint8, None), "I8": (1, np.int8, None),
    "F8_E5M2": (1, np.uint8, _f8_e5m2), "F8_E4M3": (1, np.uint8, _f8_e4m3),
    "I16": (2, "<i2", None), "U16": (2, "<u2", None), "F16": (2, "<f2", None),
    "BF16": (2, "<u2", _bf16), "I32": (4, "<i4", None), "U32": (4, "<u4", None),
    "F32": (4, "<f4", None), "F64": (8, "<f8", None), "I64": (8, "<i8", None),
    "U64": (8, "<u8", None),
}
_MODEL_SCHEMAS = {"fsdvln.agent_model/1": "fsdvln.agent_config/1",
                  "fsdvln.baseline_model/1": "fsdvln.baseline_config/1"}
# Metadata entries that hold a JSON document rather than a plain string.
_JSON_METADATA = ("config", "normalization", "vocab", "provenance", "train_config")


def _shape_text(shape):
    return "[" + ", ".join(str(d) for d in shape) + "]"


def _is_count(value):
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _parse_header(text, label):
    duplicates = []

    def pairs(items):
        obj = dict(items)
        if len(obj) != len(items):
            seen = set()
            for key, _ in items:
                if key in seen:
                    duplicates.append(key)
                seen.add(key)
        return obj

    try:
        header = json.loads(text.decode("utf-8"), object_pairs_hook=pairs,
                            parse_constant=_refuse_constant)
    except UnicodeDecodeError as e:
        raise ValueError("%s: corrupt header at byte %d: invalid UTF-8" % (label, 8 + e.start)
                         ) from None
    except json.JSONDecodeError as e:
        # e.pos counts characters; the header's bytes start after the 8-byte length.
        byte = 8 + len(e.doc[:e.pos].encode("utf-8"))
        raise ValueError("%s: corrupt header at byte %d: %s" % (label, byte, e.msg)) from None
    except _NotJson as e:
        raise ValueError("%s: corrupt header: %s is not a JSON number" % (label, e.token)) from None
    except RecursionError:
        raise ValueError(label + ": corrupt header: nested too deeply") from None
    if duplicates:
        raise ValueError('%s: corrupt header: duplicate key "%s"' % (label, duplicates[0]))
    if not isinstance(header, dict):
        raise ValueError("%s: corrupt header: expected a JSON object, got %s" % (
            label, _describe(header)))
    return header


class Model:
    """A model file in the safetensors layout (agent and baseline models, training
    checkpoints, or any safetensors file).

    Attributes: `path`; `tensors` (dict name -> np.ndarray in file order: the dtype's NumPy
    twin, little-endian, shape as in the header; read-only views into the file's bytes, so use
    `.copy()` to change one; BF16, F8_E5M2 and F8_E4M3 have no NumPy dtype and come as float32
    copies); `dtypes` (dict name -> safetensors dtype, e.g. "F32"); `metadata` (the raw
    `__metadata__` string -> string map); `schema` (metadata "fsdvln", e.g.
    "fsdvln.agent_model/1"; None without it); `config`, `normalization`, `vocab`, `provenance`,
    `train_config` (the metadata entries that hold JSON, parsed; None when absent), also
    together in `parsed`; `parameter_count` (elements over every tensor); `header_bytes`
    (the header length N)."""

    def __init__(self, path):
        label, data = _read_bytes(path)
        self.path = label
        if len(data) < 8:
            raise ValueError("%s: truncated: %d bytes, shorter than the 8-byte header length" % (
                label, len(data)))
        (n,) = struct.unpack("<Q", data[:8])
        if n > len(data) - 8:
            raise ValueError("%s: truncated: the header is %d bytes but the file has %d after the"
                             " length" % (label, n, len(data) - 8))
        if n > 100 << 20:
            raise ValueError(label + ": corrupt: header longer than 100 MB")
        header = _parse_header(data[8:8 + n], label)
        self.header_bytes = n
        data_size = len(data) - 8 - n
        self.metadata = {}
        entries = []
        for name, entry in header.items():
            if name == "__metadata__":
                if not isinstance(entry, dict):
                    raise ValueError("%s: __metadata__ must be an object, got %s" % (
                        label, _describe(entry)))
                for key, value in entry.items():
                    if not isinstance(value, str):
                        raise ValueError('%s: __metadata__ "%s" must be a string, got %s' % (
                            label, key, _describe(value)))
                self.metadata = dict(entry)
                continue
            entries.append(self._check_entry(label, name, entry, len(data), data_size))
        entries.sort(key=lambda e: e[3])
        at = 0
        for name, _, _, begin, end in entries:
            if begin != at:
                raise ValueError('%s: corrupt: tensor "%s" does not start where the previous one'
                                 " ends (byte %d)" % (label, name, at))
            at = end
        if at != data_size:
            raise ValueError("%s: corrupt: the tensors cover %d bytes of a %d-byte data section"
                             % (label, at, data_size))
        self.tensors = {}
        self.dtypes = {}
        for name, dtype, shape, begin, end in entries:
            size, stored, convert = _DTYPES[dtype]
            array = np.frombuffer(data, stored, (end - begin) // size, 8 + n + begin)
            if convert is not None:
                array = convert(array)
            self.tensors[name] = array.reshape(shape)
            self.dtypes[name] = dtype
        self.schema = self.metadata.get("fsdvln")
        self.parsed = {}
        for key in _JSON_METADATA:
            if key not in self.metadata:
                continue
            try:
                self.parsed[key] = _parse_json(self.metadata[key],
                                               '%s (metadata "%s")' % (label, key))
            except ValueError:
                # Only our own files promise JSON there; another tool's "config" may be text.
                if self.schema is not None:
                    raise
        self._check_model_metadata(label)
        for key in _JSON_METADATA:
            setattr(self, key, self.parsed.get(key))

    @staticmethod
    def _check_entry(label, name, entry, file_size, data_size):
        where = '%s: tensor "%s": ' % (label, name)
        if not isinstance(entry, dict):
            raise ValueError(where + "expected an object, got " + _describe(entry))
        for key in entry:
            if key not in ("dtype", "shape", "data_offsets"):
                raise ValueError(where + 'unknown field "%s"' % key)
        dtype, shape, offsets = entry.get("dtype"), entry.get("shape"), entry.get("data_offsets")
        if not isinstance(dtype, str):
            raise ValueError(where + "expected a string dtype")
        if not isinstance(shape, list):
            raise ValueError(where + "expected a shape array")
        if not (isinstance(offsets, list) and len(offsets) == 2 and all(map(_is_count, offsets))):
            raise ValueError(where + "expected data_offsets [begin, end]")
        if dtype not in _DTYPES:
            raise ValueError(where + 'unknown dtype "%s"' % dtype)
        count = 1
        for i, d in enumerate(shape):
            if not _is_count(d):
                raise ValueError(where + "shape entries must be non-negative integers")
            count *= d
            if count > file_size:
                raise ValueError(where + "shape %s exceeds the file" % _shape_text(shape[:i + 1]))
        begin, end = offsets
        if begin > end or end - begin != count * _DTYPES[dtype][0]:
            raise ValueError(where + "data_offsets [%d, %d] do not hold shape %s of %s" % (
                begin, end, _shape_text(shape), dtype))
        if end > data_size:
            raise ValueError('%s: truncated: tensor "%s" ends at byte %d of a %d-byte data section'
                             % (label, name, end, data_size))
        return name, dtype, tuple(shape), begin, end

    def _check_model_metadata(self, label):
        config_schema = _MODEL_SCHEMAS.get(self.schema)
        if config_schema is None:
            return
        # What readModelMetadata (agent/model/model_file.cpp) requires of a model file.
        for key in ("config", "vocab", "normalization", "provenance"):
            if key not in self.metadata:
                raise ValueError('%s: __metadata__: expected a "%s" entry, got none' % (label, key))
        _Fields('%s (metadata "config")' % label, self.parsed["config"]).schema(config_schema)
        _check_vocab('%s (metadata "vocab")' % label, self.parsed["vocab"])
        _Fields('%s (metadata "normalization")' % label, self.parsed["normalization"])
        if not isinstance(self.parsed["provenance"], dict):
            raise ValueError('%s (metadata "provenance"): expected a JSON object' % label)

    @property
    def parameter_count(self):
        return sum(int(t.size) for t in self.tensors.values())

    def __repr__(self):
        return "<Model %s: %s, %d tensors, %d parameters>" % (
            self.path, self.schema, len(self.tensors), self.parameter_count)


def load_model(path):
    """A model file (safetensors layout, docs/formats.md "Model files"): a Model.

    Checked as agent/nn/safetensors.cpp checks it: the header length against the file, the
    header's JSON (keys once each), `__metadata__` strings, each tensor entry's fields, a known
    dtype, shape x dtype size == its byte length, offsets contiguous from 0 to the end of the
    data. An agent or baseline model (metadata "fsdvln") must also have its config (of the
    matching schema), vocab, normalization and provenance entries."""
    return Model(path)


# --- images (PNG) ----------------------------------------------------------------------------

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}
_PNG_COLOURS = {0: "grey", 2: "RGB", 3: "palette", 4: "grey+alpha", 6: "RGBA"}


def _unfilter_average(line, prev, bpp):
    cur = bytearray(line.tobytes())
    up = prev.tobytes()
    for i in range(len(cur)):
        left = cur[i - bpp] if i >= bpp else 0
        cur[i] = (cur[i] + ((left + up[i]) >> 1)) & 0xFF
    return np.frombuffer(bytes(cur), np.uint8)


def _unfilter_paeth(line, prev, bpp):
    cur = bytearray(line.tobytes())
    up = prev.tobytes()
    for i in range(len(cur)):
        a = cur[i - bpp] if i >= bpp else 0
        b = up[i]
        c = up[i - bpp] if i >= bpp else 0
        p = a + b - c
        pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
        cur[i] = (cur[i] + (a if pa <= pb and pa <= pc else (b if pb <= pc else c))) & 0xFF
    return np.frombuffer(bytes(cur), np.uint8)


def _check_ihdr(ihdr, label):
    width, height, depth, colour, compression, filter_method, interlace = ihdr
    if colour not in _PNG_CHANNELS or depth not in (8, 16):
        raise ValueError("%s: unsupported PNG: %d-bit %s (the reader takes 8- and 16-bit grey, "
                         "grey+alpha, RGB and RGBA)" % (label, depth, _PNG_COLOURS.get(
                             colour, "colour type %d" % colour)))
    if interlace:
        raise ValueError(label + ": unsupported PNG: interlaced (Adam7); fsdvln writes none")
    if compression or filter_method or not width or not height:
        raise ValueError("%s: corrupt PNG: IHDR %dx%d, compression %d, filter method %d" % (
            label, width, height, compression, filter_method))


def _decode_png(data, label):
    """(array, bit depth, colour type) of a non-interlaced 8- or 16-bit PNG."""
    if data[:8] != _PNG_SIGNATURE:
        raise ValueError(label + ": expected a PNG file, got " +
                         ("an empty file" if not data else "other bytes"))
    pos, ihdr, idat = 8, None, []
    while True:
        if pos + 8 > len(data):
            raise ValueError("%s: truncated PNG: it ends at byte %d without an IEND chunk" % (
                label, len(data)))
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        name = kind.decode("latin-1")
        end = pos + 12 + length
        if end > len(data):
            raise ValueError("%s: truncated PNG: chunk %s at byte %d needs %d bytes, the file has"
                             " %d" % (label, name, pos, length + 12, len(data) - pos))
        body = data[pos + 8:pos + 8 + length]
        if zlib.crc32(kind + body) != struct.unpack(">I", data[end - 4:end])[0]:
            raise ValueError("%s: corrupt PNG: chunk %s at byte %d fails its CRC" % (label, name,
                                                                                     pos))
        if ihdr is None and kind != b"IHDR":
            raise ValueError("%s: corrupt PNG: expected IHDR first, got %s" % (label, name))
        if kind == b"IHDR":
            if length != 13:
                raise ValueError("%s: corrupt PNG: IHDR of %d bytes, expected 13" % (label, length))
            ihdr = struct.unpack(">IIBBBBB", body)
            _check_ihdr(ihdr, label)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
        elif not kind[0] & 0x20 and kind != b"PLTE":
            # An unknown critical chunk changes the pixels; PLTE is only a suggestion in RGB.
            raise ValueError("%s: unsupported PNG: critical chunk %s" % (label, name))
        pos = end
    width, height, depth, colour = ihdr[:4]
    channels = _PNG_CHANNELS[colour]
    bpp = channels * depth // 8
    stride = width * bpp
    expected = height * (stride + 1)
    inflater = zlib.decompressobj()
    try:
        raw = inflater.decompress(b"".join(idat), expected)
    except zlib.error as e:
        raise ValueError("%s: corrupt PNG: the image data does not inflate (%s)" % (label, e)
                         ) from None
    if len(raw) != expected:
        raise ValueError("%s: corrupt PNG: the image data holds %d bytes, a %dx%d image needs %d"
                         % (label, len(raw), width, height, expected))
    rows = np.frombuffer(raw, np.uint8).reshape(height, stride + 1)
    out = np.empty((height, stride), np.uint8)
    prev = np.zeros(stride, np.uint8)
    for r in range(height):
        filter_type, line = rows[r, 0], rows[r, 1:]
        if filter_type == 0:
            out[r] = line
        elif filter_type == 1:  # Sub: a running sum along the row, per byte of the pixel
            out[r] = np.cumsum(line.reshape(width, bpp), axis=0, dtype=np.uint8).reshape(stride)
        elif filter_type == 2:
            out[r] = line + prev
        elif filter_type == 3:
            out[r] = _unfilter_average(line, prev, bpp)
        elif filter_type == 4:
            out[r] = _unfilter_paeth(line, prev, bpp)
        else:
            raise ValueError("%s: corrupt PNG: row %d has filter type %d, expected 0 to 4" % (
                label, r, filter_type))
        prev = out[r]
    image = out if depth == 8 else out.view(">u2").astype(np.uint16)
    image = image.reshape(height, width, channels)
    return (image[:, :, 0] if channels == 1 else image), depth, colour


def load_png(path):
    """A PNG image (8- or 16-bit grey, grey+alpha, RGB or RGBA; not interlaced; every filter
    type): (H, W) for grey, else (H, W, C) with C = 2, 3 or 4; uint8 or uint16 as the file's
    bit depth; row 0 at the top; channels in the file's order (RGB)."""
    label, data = _read_bytes(path)
    return _decode_png(data, label)[0]


def load_frame(path):
    """An RGB frame (frames/NNNN.png, depth/NNNN.png, topdown.png, montage.png, `world render
    --out`): (H, W, 3) uint8 RGB. Raises ValueError for a PNG that is not 8-bit RGB."""
    label, data = _read_bytes(path)
    image, depth, colour = _decode_png(data, label)
    if depth != 8 or colour != 2:
        raise ValueError("%s: expected an 8-bit RGB PNG, got %d-bit %s" % (
            label, depth, _PNG_COLOURS[colour]))
    return image


def load_depth(path, far=None):
    """A millimetre depth image (depth_mm/NNNN.png, `world render --depth-mm`): (H, W) float32
    metres along the optical axis. The file clamps at 65535 mm, so 65.535 stands for "65.535 m
    or farther" (max_range included); with `far` (e.g. np.inf or the camera's max_range) those
    pixels read `far` instead. Raises ValueError for a PNG that is not 16-bit grey."""
    label, data = _read_bytes(path)
    image, depth, colour = _decode_png(data, label)
    if depth != 16 or colour != 0:
        raise ValueError("%s: expected a 16-bit grey PNG (millimetres), got %d-bit %s" % (
            label, depth, _PNG_COLOURS[colour]))
    metres = image.astype(np.float32) / np.float32(1000)
    if far is not None:
        metres[image == 65535] = far
    return metres
