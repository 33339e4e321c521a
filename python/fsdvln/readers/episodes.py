"""Episode files (`fsdvln.episode/1`, one per line) and the action names whose positions are
the action ids; trajectories read the same poses and action names."""

import math

import numpy as np

from ._base import _ABSENT, _Fields, _child, _document, _fail, _finite, _jsonl_objects, _resolve

# Ids are positions (DESIGN.md, "Action set").
ACTION_NAMES = ("stop", "forward_3", "turn_left", "turn_right", "ascend", "descend", "forward_6",
                "forward_9")
_ACTION_IDS = {name: i for i, name in enumerate(ACTION_NAMES)}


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
