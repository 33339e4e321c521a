"""fsdvln.Env against the command: the same episodes.jsonl as `fsdvln eval`, the same frames as
`fsdvln play`, observations that own their pixels, rewards as documented, errors as the
command words them, Envs on threads with the GIL released."""

import json
import os
import threading
import time

import numpy as np
import pytest

fsdvln = pytest.importorskip("fsdvln")
if not fsdvln.HAVE_CORE:
    pytest.skip("needs the compiled module fsdvln._core", allow_module_level=True)


def fly_reference(env, index):
    obs, info = env.reset(options={"index": index})
    for name in env._episode["reference_actions"]:
        obs, reward, terminated, truncated, info = env.step(name)
        if terminated or truncated:
            break
    return info


def error_line(done):
    lines = [l for l in done.stderr.splitlines() if l.startswith("fsdvln: error: ")]
    assert len(lines) == 1, done.stderr
    return lines[0][len("fsdvln: error: "):]


@pytest.mark.parametrize("split", ["val_seen", "val_unseen"])
def test_eval_writer_gives_the_bytes_of_fsdvln_eval(demo_data, run_fsdvln, tmp_path, split):
    data = demo_data / (split + ".jsonl")
    run_fsdvln("eval", "--data", data, "--policy", "oracle", "--out", tmp_path / "cli",
               "--metrics", "aerialvln", "--quiet", check=True)
    env = fsdvln.Env(data, frames=False, metrics="aerialvln")
    with fsdvln.EvalWriter(tmp_path / "py", data, "python:oracle") as writer:
        for i in range(env.episodes):
            fly_reference(env, i)
            writer.add(env)
    cli = (tmp_path / "cli" / "episodes.jsonl").read_bytes()
    assert cli.count(b"\n") == env.episodes
    assert (tmp_path / "py" / "episodes.jsonl").read_bytes() == cli
    summary = json.loads((tmp_path / "py" / "summary.json").read_text())
    assert summary["schema"] == "fsdvln.python_eval/1"
    assert summary["episodes"] == env.episodes and summary["convention"] == "aerialvln"


def test_a_silent_policy_writes_a_null_reason_like_fsdvln_eval(demo_data, tmp_path):
    data = demo_data / "val_seen.jsonl"
    env = fsdvln.Env(data, frames=False)
    env.reset()
    env.step("forward_3")
    with fsdvln.EvalWriter(tmp_path / "py", data, "python:two") as writer:
        writer.add(env)
    line = json.loads((tmp_path / "py" / "episodes.jsonl").read_text())
    assert line["reason"] is None and line["steps"] == 1
    assert line["metrics"]["success"] is False


def test_eval_writer_refuses_what_it_must_not_replace(demo_data, tmp_path):
    data = demo_data / "val_seen.jsonl"
    other = tmp_path / "other"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    with pytest.raises(ValueError, match="exists"):
        fsdvln.EvalWriter(other, data, "p")
    with pytest.raises(ValueError, match="not a Python evaluation folder"):
        fsdvln.EvalWriter(other, data, "p", force=True)
    assert (other / "keep.txt").read_text() == "mine"
    # An exception inside the block leaves nothing behind.
    with pytest.raises(RuntimeError):
        with fsdvln.EvalWriter(tmp_path / "half", data, "p"):
            raise RuntimeError("policy crashed")
    assert sorted(os.listdir(tmp_path)) == ["other"]


def test_observations_own_their_pixels(demo_data):
    env = fsdvln.Env(demo_data / "val_seen.jsonl", camera={"width": 64, "height": 48})
    obs0, info = env.reset()
    assert obs0["rgb"].shape == (48, 64, 3) and obs0["rgb"].dtype == np.uint8
    assert env.observation_space["rgb"].shape == (48, 64, 3)
    kept = obs0["rgb"].copy()
    obs1, *_ = env.step("turn_left")
    assert np.array_equal(obs0["rgb"], kept)
    assert not np.array_equal(obs1["rgb"], kept)  # a 30 degree turn sees something else
    assert obs1["rgb"].base is not obs0["rgb"].base or obs1["rgb"].base is None
    assert env.render() is obs1["rgb"]


def test_frames_and_depth_are_the_run_dumps(source_dir, run_fsdvln, tmp_path):
    scenario = source_dir / "scenarios" / "collision.json"
    doc = json.loads(scenario.read_text())
    run_fsdvln("play", scenario, "--out", tmp_path / "play", "--quiet", check=True)
    start = doc["start"]
    env = fsdvln.Env(source_dir / "worlds" / "examples" / "demo.json", depth=True,
                     start=start["position"] + [start["yaw_deg"]],
                     instruction=doc["instruction"])
    obs, info = env.reset(options={"dump": tmp_path / "env"})
    seen = [obs]
    for name in doc["script"]:
        obs, reward, terminated, truncated, info = env.step(name)
        seen.append(obs)
        if terminated or truncated:
            break
    assert info["reason"] == "collision" and info["metrics"] is None
    assert info["dump"] == str(tmp_path / "env")
    frames = sorted(os.listdir(tmp_path / "play" / "frames"))
    assert len(frames) == len(seen)
    for n, o in enumerate(seen):
        png = fsdvln.load_frame(tmp_path / "play" / "frames" / frames[n])
        assert np.array_equal(o["rgb"], png), "frame %d" % n
        assert (tmp_path / "env" / "frames" / frames[n]).read_bytes() == \
            (tmp_path / "play" / "frames" / frames[n]).read_bytes()
        mm = fsdvln.load_depth(tmp_path / "play" / "depth_mm" / frames[n])
        assert o["depth"].dtype == np.float32
        near = mm < 65.535  # 16-bit millimetres end at 65.535 m
        assert near.any()
        assert np.max(np.abs(o["depth"][near] - mm[near])) <= 0.0006  # rounded to the mm
        assert np.all(o["depth"][~near] >= 65.535)
    play = json.loads((tmp_path / "play" / "trajectory.json").read_text())
    mine = json.loads((tmp_path / "env" / "trajectory.json").read_text())
    assert play["steps"] == mine["steps"]


def test_rewards_follow_their_definition(demo_data):
    reward = {"progress": 2.0, "collision": -7.0, "success": 5.0, "step": -0.5}
    env = fsdvln.Env(demo_data / "val_seen.jsonl", frames=False, reward=reward)
    obs, info = env.reset()
    goal = np.array(info["goal"]["position"])
    before = info["distance_to_goal_m"]
    assert before == pytest.approx(np.linalg.norm(np.array(info["step"]["pose"]["position"]) - goal))
    total = 0.0
    for name in env._episode["reference_actions"]:
        obs, r, terminated, truncated, info = env.step(name)
        after = info["distance_to_goal_m"]
        expected = -0.5 + 2.0 * (before - after) + (5.0 if info.get("metrics", {}) and
                                                     info["metrics"]["success"] else 0.0)
        assert r == pytest.approx(expected, abs=1e-9)
        before = after
        total += r
    assert terminated and not truncated and info["metrics"]["success"]


def test_a_collision_is_penalised_and_terminates(source_dir):
    doc = json.loads((source_dir / "scenarios" / "collision.json").read_text())
    start = doc["start"]
    env = fsdvln.Env(source_dir / "worlds" / "examples" / "demo.json", frames=False,
                     start=start["position"] + [start["yaw_deg"]], goal=(100, 25, 20))
    env.reset()
    rewards = []
    for name in doc["script"]:
        obs, r, terminated, truncated, info = env.step(name)
        rewards.append(r)
        if terminated:
            break
    assert info["reason"] == "collision" and info["step"]["collided"]
    assert info["metrics"]["success"] is False
    progress = info["distance_to_goal_m"]
    assert rewards[-1] < -10.0 + 9.0 + 1e-9  # -10 plus at most the 9 m of progress of a move
    with pytest.raises(ValueError, match=r"the episode has ended \(collision at step"):
        env.step("stop")
    assert progress is not None


def test_step_limit_truncates(demo_data):
    env = fsdvln.Env(demo_data / "val_seen.jsonl", frames=False, max_steps=3)
    env.reset()
    flags = [env.step("turn_left")[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]


def test_state_is_the_fast_systems_features(demo_data):
    env = fsdvln.Env(demo_data / "val_seen.jsonl", frames=False)
    obs, info = env.reset()
    assert env.state_names[:3] == ("forward_m", "left_m", "up_m")
    assert obs["state"].shape == (9,) and obs["state"].dtype == np.float64
    obs, *_ = env.step("forward_6")
    assert obs["state"][0] == pytest.approx(6.0) and obs["state"][1] == pytest.approx(0.0)
    obs, *_ = env.step("turn_left")
    obs, *_ = env.step("ascend")
    assert obs["state"][2] == pytest.approx(3.0)
    assert obs["state"][list(env.state_names).index("steps")] == 3
    assert env.step("stop")[4]["actions"] == [6, 2, 4, 0]


def test_bad_inputs_raise_the_commands_message(source_dir, run_fsdvln, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "fsdvln.world/1", "buildings": [{"id": "a", "shape": "box", '
                   '"center": [0, 0], "size": [10, 10], "height": -3}]}')
    cli = error_line(run_fsdvln("world", "info", bad))
    with pytest.raises(ValueError) as e:
        fsdvln.Env(bad, start=(0, 0, 20))
    assert str(e.value) == cli
    episodes = tmp_path / "bad.jsonl"
    episodes.write_text('{"episode_id": "x", "world": "w.json"}\n')
    with pytest.raises(ValueError, match=r"bad\.jsonl:1: "):
        fsdvln.Env(episodes)
    with pytest.raises(ValueError, match="no such file"):
        fsdvln.Env(tmp_path / "missing.jsonl")
    world = source_dir / "worlds" / "examples" / "demo.json"
    with pytest.raises(ValueError, match=r"^Env: /start: expected a start pose"):
        fsdvln.Env(world)
    with pytest.raises(ValueError, match=r"^Env: /camera/width: expected an integer"):
        fsdvln.Env(world, start=(0, 0, 20), camera={"width": 5000})
    with pytest.raises(ValueError, match=r"^Env: /camera/pitch_deg: "):
        fsdvln.Env(world, start=(0, 0, 20), camera={"pitch_deg": 120})
    with pytest.raises(ValueError, match=r"^Env: /metrics: expected one of textbook"):
        fsdvln.Env(world, start=(0, 0, 20), metrics="nope")
    with pytest.raises(ValueError, match=r"^Env: /start: expected finite numbers"):
        fsdvln.Env(world, start=(0, 0, float("nan")))
    with pytest.raises(ValueError, match=r"^Env: reward: /speed: expected one of"):
        fsdvln.Env(world, start=(0, 0, 20), reward={"speed": 1})
    env = fsdvln.Env(world, start=(0, 0, 20), frames=False)
    with pytest.raises(ValueError, match="call reset"):
        env.step(1)
    env.reset()
    for action in (8, -1, 1.5, "fly", None, True):
        with pytest.raises(ValueError, match=r"^step: action: expected an action id 0-7"):
            env.step(action)
    assert env.step(np.int64(1))[4]["step"]["step"] == 1
    with pytest.raises(ValueError, match=r"expected 0 for an Env made from a world file"):
        env.reset(options={"index": 2})
    with pytest.raises(ValueError, match=r"expected keys among index, dump, force"):
        env.reset(options={"idx": 2})


def test_a_world_file_flies_without_a_goal(source_dir):
    env = fsdvln.Env(source_dir / "worlds" / "examples" / "demo.json", frames=False,
                     start=(-10, 25, 20, 0), instruction="look around")
    obs, info = env.reset(seed=3)
    assert info["goal"] is None and info["distance_to_goal_m"] is None
    assert info["instruction"] == "look around" and env.episodes == 0
    obs, r, terminated, truncated, info = env.step("stop")
    assert terminated and r == 0.0 and info["metrics"] is None
    a = env.action_space.sample(env.np_random)
    env.reset(seed=3)
    assert env.action_space.sample(env.np_random) == a


def test_envs_on_threads_render_as_alone(demo_data):
    data = demo_data / "val_seen.jsonl"
    script = ["forward_3", "turn_left", "ascend", "forward_6", "turn_right", "forward_3"]

    def fly(env, index, out):
        obs, info = env.reset(options={"index": index})
        frames = [obs["rgb"]]
        for name in script:
            obs, *_ = env.step(name)
            frames.append(obs["rgb"])
        out[index] = frames

    alone = {}
    for i in range(2):
        fly(fsdvln.Env(data, camera={"width": 96, "height": 96}), i, alone)
    together = {}
    envs = [fsdvln.Env(data, camera={"width": 96, "height": 96}) for _ in range(2)]
    threads = [threading.Thread(target=fly, args=(envs[i], i, together)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(2):
        assert all(np.array_equal(a, b) for a, b in zip(alone[i], together[i]))
    # One Env from a thread other than the one that made it keeps rendering the same frames.
    moved = {}
    t = threading.Thread(target=fly, args=(envs[0], 0, moved))
    t.start()
    t.join()
    assert all(np.array_equal(a, b) for a, b in zip(alone[0], moved[0]))


def test_one_env_refuses_two_threads_at_once(demo_data):
    env = fsdvln.Env(demo_data / "val_seen.jsonl", camera={"width": 224, "height": 224}, depth=True)
    env.reset()
    errors, stop = [], threading.Event()

    def hammer():
        while not stop.is_set():
            try:
                env.reset()
            except ValueError as e:
                errors.append(str(e))

    t = threading.Thread(target=hammer)
    t.start()
    deadline = time.monotonic() + 20
    while not errors and time.monotonic() < deadline:
        try:
            env.reset()
        except ValueError as e:
            errors.append(str(e))
    stop.set()
    t.join()
    assert errors and errors[0].startswith("Env: in use by another thread")


def test_the_gil_is_released_while_the_simulator_works(demo_data):
    # Depth at 224 x 224 costs milliseconds per step: another Python thread must run meanwhile.
    env = fsdvln.Env(demo_data / "val_seen.jsonl", frames=False, depth=True)
    env.reset()
    sim = env._sim
    inside, ticks, stop = [], [], threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())

    t = threading.Thread(target=tick)
    t.start()
    depth = np.empty((224, 224), np.float32)
    for _ in range(10):
        t0 = time.perf_counter()
        sim.reset(-1, "", False, None, depth)
        inside.append((t0, time.perf_counter()))
    stop.set()
    t.join()
    during = sum(1 for x in ticks if any(a < x < b for a, b in inside))
    assert during > 100, "the other thread ran %d times inside 10 resets" % during


def test_a_failed_reset_leaves_an_env_to_reset_again(demo_data, tmp_path):
    # Episode 1 names a world that is not there: its reset fails, and the Env is not left on
    # episode 0's flight with episode 1's goal (nor with a freed simulator).
    first = (demo_data / "val_seen.jsonl").read_text().splitlines()[0]
    doc = json.loads(first)
    broken = dict(doc, episode_id="broken", world="missing.json")
    episodes = tmp_path / "two.jsonl"
    doc["world"] = os.path.relpath(demo_data / doc["world"], tmp_path)
    episodes.write_text(json.dumps(doc) + "\n" + json.dumps(broken) + "\n")
    env = fsdvln.Env(episodes, camera={"width": 32, "height": 32})
    env.reset()
    env.step("forward_3")
    with pytest.raises(ValueError, match="missing.json"):
        env.reset(options={"index": 1})
    with pytest.raises(ValueError, match="call reset"):
        env.step("forward_3")
    obs, info = env.reset(options={"index": 0})
    assert info["episode_id"] == doc["episode_id"] and info["step"]["step"] == 0
    # A dump folder that is there already: refused in Python's words, nothing flown.
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "mine.txt").write_text("keep")
    with pytest.raises(ValueError) as e:
        env.reset(options={"dump": tmp_path / "taken"})
    assert "--force" not in str(e.value)
    with pytest.raises(ValueError, match="call reset"):
        env.step("forward_3")
    assert (tmp_path / "taken" / "mine.txt").read_text() == "keep"
    env.reset(options={"dump": tmp_path / "dump"})
    info = env.step("stop")[4]
    assert info["dump"] == str(tmp_path / "dump")
    env.reset()
    assert "dump" not in env.step("stop")[4]


def test_keywords_are_checked_and_numpy_values_welcome(demo_data):
    data = demo_data / "val_seen.jsonl"
    for kwargs, message in [
            ({"camera": {"widht": 64}}, r"^Env: /camera/widht: expected one of width, height"),
            ({"goal": {"position": [0, 0, 10], "radius": 3}}, r"^Env: /goal/radius: expected one"),
            ({"start": {"position": [0, 0, 10], "yaw": 3}}, r"^Env: /start/yaw: expected one"),
            ({"start": "1234"}, r"^Env: /start: expected \(x, y, z\)"),
            ({"goal": (1e300, 0, 0)}, r"^Env: /goal/position: expected coordinates within"),
            ({"index": 2**40}, r"^Env: /index: expected"),
            ({"max_steps": 0}, r"^Env: /max_steps: expected")]:
        with pytest.raises(ValueError, match=message):
            fsdvln.Env(data, frames=False, **kwargs)
    env = fsdvln.Env(data, index=np.int64(1), camera={"width": np.int64(40), "height": 32},
                     max_steps=np.int32(5), start={"position": np.zeros(3) + 10},
                     reward={"collision": np.int64(-5)})
    obs, info = env.reset()
    assert obs["rgb"].shape == (32, 40, 3) and info["index"] == 1
    assert info["step"]["pose"]["position"] == [10.0, 10.0, 10.0]
    assert env.step(np.array(1))[4]["actions"] == [1]
    for action in (2**40, np.uint64(2**63), -2**40):
        with pytest.raises(ValueError, match=r"^step: action: expected an action id 0-7"):
            env.step(action)
    with pytest.raises(ValueError, match=r"^reset: options\[\"index\"\]: expected"):
        env.reset(options={"index": 2**40})
    with pytest.raises(ValueError, match=r"^reset: options: expected a dict"):
        env.reset(options=[("index", 1)])
    with pytest.raises(TypeError, match="cannot be copied"):
        __import__("copy").copy(env)
    env.close()
    for call in (env.reset, lambda: env.step(1), lambda: env.episodes):
        with pytest.raises(ValueError, match=r"^Env: closed"):
            call()


def test_eval_writer_checks_what_it_is_given(demo_data, tmp_path):
    data = demo_data / "val_seen.jsonl"
    with pytest.raises(ValueError, match="no such file"):
        fsdvln.EvalWriter(tmp_path / "out", tmp_path / "nope.jsonl", "p")
    with pytest.raises(ValueError, match="got a directory"):
        fsdvln.EvalWriter(tmp_path / "out", demo_data, "p")
    with pytest.raises(ValueError, match=r"extra: expected keys other than"):
        fsdvln.EvalWriter(tmp_path / "out", data, "p", extra={"schema": "mine/1"})
    env = fsdvln.Env(data, frames=False)
    writer = fsdvln.EvalWriter(tmp_path / "out", data, "p")
    with pytest.raises(ValueError, match=r"has no episode \(reset\(\) it first\)"):
        writer.add(env)
    other = fsdvln.Env(demo_data / "val_unseen.jsonl", frames=False)
    other.reset()
    with pytest.raises(ValueError, match="this writer's episodes are"):
        writer.add(other)
    env.reset()
    env.step("stop")
    writer.add(env)
    with pytest.raises(ValueError, match="was added already"):
        writer.add(env)
    writer.close()
    assert sorted(os.listdir(tmp_path)) == ["out"]


def test_a_step_interrupted_in_python_keeps_the_reward_right(demo_data):
    env = fsdvln.Env(demo_data / "val_seen.jsonl", frames=False)
    obs, info = env.reset()
    env._sim.step(1, None, None)  # what a KeyboardInterrupt right after the C++ step leaves
    before = env._sim.distance_to_goal()
    obs, r, *_, info = env.step("forward_3")
    assert r == pytest.approx(before - info["distance_to_goal_m"], abs=1e-9)
    assert info["actions"] == [1, 1] and info["step"]["step"] == 2
