"""World files (`fsdvln.world/1`): buildings, streets and bounds as NumPy arrays, with the
footprint extents that give the default bounds as worlds/footprint.cpp does."""

import math

import numpy as np

from ._base import (_ABSENT, _Fields, _child, _document, _fail, _is_number, _parse_json,
                    _read_bytes)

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
