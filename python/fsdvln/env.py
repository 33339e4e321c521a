"""fsdvln.Env: the simulator as a Gymnasium-style environment (reset/step), without depending
on gymnasium. The simulator, the renderer and the metrics are the C++ ones (fsdvln._core); this
file only shapes their output into the observation, reward and info of the Gymnasium API.
The manual: docs/python.md."""

import copy
import json
import operator
import os

import numpy as np

from .readers import ACTION_NAMES

_ACTION_IDS = {name: i for i, name in enumerate(ACTION_NAMES)}


class Discrete:
    """The action space: integers 0 .. n-1 (names in `names`), as gymnasium.spaces.Discrete."""

    def __init__(self, n, names):
        self.n = n
        self.names = tuple(names)
        self.shape = ()
        self.dtype = np.dtype(np.int64)

    def sample(self, rng=None):
        rng = rng if rng is not None else np.random.default_rng()
        return int(rng.integers(self.n))

    def contains(self, x):
        return isinstance(x, (int, np.integer)) and 0 <= int(x) < self.n

    def __repr__(self):
        return "Discrete(%d)" % self.n


class Box:
    """An array space: shape, dtype and bounds, as gymnasium.spaces.Box."""

    def __init__(self, low, high, shape, dtype):
        self.low = low
        self.high = high
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and x.dtype == self.dtype

    def __repr__(self):
        return "Box(%s, %s, %s, %s)" % (self.low, self.high, self.shape, self.dtype)


class Reward:
    """The reward of a step (docs/python.md "Rewards"): `progress` per metre the 3-D distance to
    the goal shrank (negative when it grew), `collision` on the step that collided,
    `out_of_bounds` on the step that left the world's bounds, `success` when the episode ends
    as a success in the Env's metric convention, `step` on every action. Without a goal only
    `collision`, `out_of_bounds` and `step` apply."""

    FIELDS = ("progress", "collision", "out_of_bounds", "success", "step")

    def __init__(self, progress=1.0, collision=-10.0, out_of_bounds=-10.0, success=10.0,
                 step=0.0):
        self.progress = progress
        self.collision = collision
        self.out_of_bounds = out_of_bounds
        self.success = success
        self.step = step

    @classmethod
    def of(cls, value):
        if value is None:
            return cls()
        if isinstance(value, Reward):
            return value
        if not isinstance(value, dict):
            raise ValueError("Env: reward: expected a dict with keys among %s or a Reward, got %s"
                             % (", ".join(cls.FIELDS), type(value).__name__))
        for key, v in value.items():
            if key not in cls.FIELDS:
                raise ValueError("Env: reward: /%s: expected one of %s" % (key, ", ".join(cls.FIELDS)))
            if (isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.number))
                    or not np.isfinite(v)):
                raise ValueError("Env: reward: /%s: expected a finite number, got %r" % (key, v))
        return cls(**{k: float(v) for k, v in value.items()})

    def as_dict(self):
        return {k: getattr(self, k) for k in self.FIELDS}


def _core():
    try:
        from . import _core as core
    except ImportError as error:
        raise ImportError(
            "fsdvln.Env needs the compiled module fsdvln._core, which is not importable here (%s): "
            "build fsdvln with -DFSDVLN_PYTHON=ON and put BUILD/python on PYTHONPATH "
            "(docs/python.md)" % error) from None
    return core


def _action_id(action):
    expected = "step: action: expected an action id 0-7 or a name (%s), got " % ", ".join(ACTION_NAMES)
    if isinstance(action, str):
        if action not in _ACTION_IDS:
            raise ValueError(expected + "'%s'" % action)
        return _ACTION_IDS[action]
    # Any integer: Python's, NumPy's, a 0-d integer array or tensor (what a policy's argmax
    # gives), through __index__; floats and booleans are not actions.
    if isinstance(action, (bool, np.bool_)):
        raise ValueError(expected + repr(action))
    try:
        a = operator.index(action)
    except TypeError:
        a = None
    if a is None and getattr(action, "shape", None) == () and hasattr(action, "item"):
        item = action.item()
        a = item if isinstance(item, int) and not isinstance(item, bool) else None
    if a is None or not 0 <= a < len(ACTION_NAMES):
        raise ValueError(expected + (repr(action) if a is None else str(a)))
    return a


def _plain(value):
    """Arguments as JSON: NumPy (and torch) scalars and arrays become numbers and lists."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (str, bool, type(None))):
        return value
    if isinstance(value, (np.generic, np.ndarray)) or hasattr(value, "tolist"):
        return _plain(value.tolist())
    return value


class Env:
    """One UAV in one world, stepped by the 8 actions (DESIGN.md, "Action set").

    Env(path, index=0, camera=None, frames=True, depth=False, metrics="textbook", reward=None,
        start=None, goal=None, instruction=None, max_steps=None)

    path: an episode file (.jsonl: start, goal, instruction and reference of each episode; the
    episode is `index`, reset(options={"index": i}) moves to another) or a world file (.json:
    then `start` is required and `goal`, `instruction` are optional). `camera`: a dict of width,
    height, fov_deg, pitch_deg, max_range (default 224 x 224, 90 deg, pitch -10, 100 m).
    `frames`: obs["rgb"]; `depth`: obs["depth"] (ray-cast, metres along the optical axis).
    `metrics`: the convention of info["metrics"]. `reward`: a dict of Reward's fields.
    start: (x, y, z, yaw_deg) or {"position": [x, y, z], "yaw_deg": yaw}; goal: (x, y, z) or
    {"position": [...], "radius_m": r}; these, `instruction` and `max_steps` replace the
    episode's own."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, path, index=0, camera=None, frames=True, depth=False, metrics="textbook",
                 reward=None, start=None, goal=None, instruction=None, max_steps=None,
                 render_thread=True):
        core = _core()
        options = {"index": _plain(index), "camera": camera, "frames": frames, "depth": depth,
                   "metrics": metrics, "render_thread": render_thread}
        if start is not None:
            options["start"] = _pose(start)
        if goal is not None:
            options["goal"] = _goal(goal)
        if instruction is not None:
            options["instruction"] = instruction
        if max_steps is not None:
            options["max_steps"] = max_steps
        self.reward_config = Reward.of(reward)
        options = _plain(options)
        for key, value in options.items():
            try:
                json.dumps(value, allow_nan=False)
            except (TypeError, ValueError):
                raise ValueError("Env: /%s: expected finite numbers, strings, booleans, lists "
                                 "and dicts, got %r" % (key, value)) from None
        text = json.dumps(options, allow_nan=False)
        self.path = os.fspath(path)
        self._sim = core.Simulation(self.path, text)
        cam = self._sim.camera
        self.camera = cam
        self.render_mode = "rgb_array"
        self.state_names = tuple(core.Simulation.state_names)
        self.action_names = ACTION_NAMES
        self.action_space = Discrete(len(ACTION_NAMES), ACTION_NAMES)
        spaces = {"state": Box(-np.inf, np.inf, (len(self.state_names),), np.float64)}
        if self._sim.frames:
            spaces["rgb"] = Box(0, 255, (cam["height"], cam["width"], 3), np.uint8)
        if self._sim.depth:
            spaces["depth"] = Box(0.0, cam["max_range"], (cam["height"], cam["width"]), np.float32)
        self.observation_space = spaces
        self.np_random = np.random.default_rng()
        self._obs = None
        self._episode = None

    def _live(self):
        if self._sim is None:
            raise ValueError("Env: closed (close() was called): make a new Env")
        return self._sim

    def __copy__(self):
        raise TypeError("an Env cannot be copied (it owns a simulator and a GL context): make "
                        "another Env")

    def __deepcopy__(self, memo):
        return self.__copy__()

    @property
    def episodes(self):
        """How many episodes the episode file holds (0 for a world file)."""
        return self._live().episodes

    @property
    def index(self):
        return self._live().index

    def _buffers(self):
        cam = self.camera
        rgb = np.empty((cam["height"], cam["width"], 3), np.uint8) if self._sim.frames else None
        depth = np.empty((cam["height"], cam["width"]), np.float32) if self._sim.depth else None
        return rgb, depth

    def _observation(self, rgb, depth):
        obs = {"state": np.asarray(self._sim.state(), dtype=np.float64)}
        if rgb is not None:
            obs["rgb"] = rgb
        if depth is not None:
            obs["depth"] = depth
        self._obs = obs
        return obs

    def _info(self, record, distance):
        if self._episode is None:  # a reset interrupted between the simulator and here
            self._episode = json.loads(self._sim.episode())
        e = self._episode
        info = {"step": record, "index": self._sim.index, "episode_id": e.get("episode_id", ""),
                "world": e.get("world", ""), "instruction": e.get("instruction", ""),
                "goal": e.get("goal") if self._sim.has_goal else None,
                "distance_to_goal_m": distance, "actions": self._sim.actions()}
        if record["done"]:
            info["reason"] = record["reason"]
            metrics = self._sim.metrics()
            info["metrics"] = json.loads(metrics) if metrics is not None else None
            dumped = self._sim.dumped()
            if dumped is not None:
                info["dump"] = dumped
        return info

    def reset(self, seed=None, options=None):
        """Starts the episode (options={"index": i} another of the file's; {"dump": DIR} records
        the episode into a run dump DIR, {"force": True} replacing an earlier one). The simulator
        is deterministic; `seed` seeds self.np_random (what action_space.sample may use), as
        Gymnasium's reset does. Returns (obs, info)."""
        sim = self._live()
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        if options is not None and not isinstance(options, dict):
            raise ValueError("reset: options: expected a dict (keys index, dump, force), got %s"
                             % type(options).__name__)
        options = dict(options or {})
        index = options.pop("index", -1)
        dump = options.pop("dump", None)
        force = options.pop("force", False)
        if options:
            raise ValueError("reset: options: expected keys among index, dump, force, got %s"
                             % ", ".join(sorted(map(str, options))))
        try:
            index = None if isinstance(index, (bool, np.bool_)) else operator.index(index)
        except TypeError:
            index = None
        if index is None or not -1 <= index < 2**31:
            raise ValueError("reset: options[\"index\"]: expected an episode index, got %r"
                             % (index,))
        rgb, depth = self._buffers()
        self._episode = None  # until the reset succeeds
        record = json.loads(sim.reset(index, os.fspath(dump) if dump else "", bool(force), rgb,
                                      depth))
        self._episode = json.loads(sim.episode())
        return self._observation(rgb, depth), self._info(record, sim.distance_to_goal())

    def step(self, action):
        """One action (an id 0-7 or its name). Returns (obs, reward, terminated, truncated, info):
        terminated when the episode ended by stop, collision or leaving the bounds, truncated at
        the step limit."""
        sim = self._live()
        a = _action_id(action)
        rgb, depth = self._buffers()
        text, before, after = sim.step(a, rgb, depth)
        record = json.loads(text)
        info = self._info(record, after)
        r = self.reward_config
        reward = r.step
        if before is not None and after is not None:
            reward += r.progress * (before - after)
        if record["collided"]:
            reward += r.collision
        if record["reason"] == "out_of_bounds":
            reward += r.out_of_bounds
        if record["done"] and info.get("metrics") and info["metrics"]["success"]:
            reward += r.success
        truncated = record["reason"] == "step_limit"
        terminated = record["done"] and not truncated
        return self._observation(rgb, depth), float(reward), terminated, truncated, info

    def render(self):
        """The last observation's frame (frames=True), as Gymnasium's rgb_array mode."""
        if self._obs is None or "rgb" not in self._obs:
            return None
        return self._obs["rgb"]

    def close(self):
        """Frees the simulator and the GL context now rather than at garbage collection; any
        later call raises ValueError."""
        self._sim = None

    def _last_record(self):
        """The current waypoint's step record as the simulator holds it (None before a reset)."""
        text = self._live().record()
        return json.loads(text) if text is not None else None


def _sequence(value, name, expected):
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise ValueError("Env: /%s: expected %s, got %r" % (name, expected, value))
    return list(_plain(value))


def _pose(value):
    if isinstance(value, dict):
        return value
    v = _sequence(value, "start", "(x, y, z) or (x, y, z, yaw_deg)")
    if len(v) not in (3, 4):
        raise ValueError("Env: /start: expected (x, y, z) or (x, y, z, yaw_deg), got %r" % (value,))
    return {"position": v[:3], "yaw_deg": v[3] if len(v) == 4 else 0.0}


def _goal(value):
    if isinstance(value, dict):
        return value
    v = _sequence(value, "goal", "(x, y, z)")
    if len(v) != 3:
        raise ValueError("Env: /goal: expected (x, y, z), got %r" % (value,))
    return {"position": v}
