"""What a run writes: trajectory.json and metrics.json, run dump folders, evaluation (and
shard) folders, and a training run's loss.csv. Images of a dump are read by png.py when
asked."""

import errno
import math
import os
import re

import numpy as np

from ._base import (_Fields, _document, _folder, _jsonl_objects, _os_error, _parse_json,
                    _read_bytes, load_jsonl)
from .episodes import ACTION_NAMES, _ACTION_IDS, _read_pose
from .png import load_depth, load_frame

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

_LOSS_HEADER = "stage,step,loss,lr,grad_norm,samples_per_s"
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
