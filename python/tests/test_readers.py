"""The pure-Python readers (fsdvln.readers) against what the fsdvln command writes and says.

Each reader is checked on real output (shipped models, a played scenario, an oracle
evaluation, a data set, a training run, the example worlds) against an independent source:
the command's own summaries (`model info --json`, `world info --json`), the raw JSON, or
geometry (depth of a flat world). Malformed inputs must give the one-line errors of the C++
readers, compared with the command's own message where it reads the same file.
"""

import csv
import errno
import json
import math
import os
import pathlib
import shutil
import struct
import zlib

import numpy as np
import pytest

import fsdvln
from fsdvln import readers

# Collected before the fixtures exist, so that every shipped model and example world is a case.
SOURCE = pathlib.Path(os.environ.get("FSDVLN_SOURCE_DIR") or pathlib.Path(__file__).parents[2])
MODEL_NAMES = sorted(p.stem for p in (SOURCE / "models").glob("*.safetensors"))
EXAMPLE_WORLDS = sorted(p.stem for p in (SOURCE / "worlds" / "examples").glob("*.json"))

# agent/model/fsd_model.cpp: the parts `model info` counts an agent model's parameters by.
AGENT_PARTS = {
    "slow.text": ("slow.tok_embed.", "slow.num_embed.", "slow.text_pos.", "slow.text_blocks.",
                  "slow.text_norm."),
    "slow.vision": ("slow.patch_embed.", "slow.image_pos."),
    "slow.fusion": ("slow.queries", "slow.fusion_blocks.", "slow.out_norm."),
    "fast.sed": ("fast.sed.",), "fast.aed": ("fast.aed.",), "fast.dit": ("fast.dit.",),
    "fast.add": ("fast.add.",),
}


def cxx_error(done):
    """The C++ one-line error of a failed run, without its "fsdvln: error: " prefix."""
    assert done.returncode == 1, done.stderr
    lines = [l for l in done.stderr.splitlines() if l.startswith("fsdvln: error: ")]
    assert len(lines) == 1, done.stderr
    return lines[0][len("fsdvln: error: "):]


def one_line_error(kind, call, *args):
    with pytest.raises(kind) as info:
        call(*args)
    message = str(info.value)
    assert "\n" not in message
    return message


# --- fixtures: real output of the command ----------------------------------------------------

@pytest.fixture(scope="module")
def demo_run(run_fsdvln, source_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("play") / "run"
    run_fsdvln("play", source_dir / "scenarios" / "demo.json", "--out", out, "--quiet",
               check=True)
    return out


CLAMPED = np.float32(65.535)  # what 65535 mm reads: 65.535 m or farther
FLAT = {"altitude": 20.0, "yaw_deg": 30.0, "pitch_deg": -30.0, "width": 64, "height": 48,
        "fov_deg": 90.0}


@pytest.fixture(scope="module")
def flat_run(run_fsdvln, tmp_path_factory):
    """A run dump over a world without buildings: its depth is the ground plane's."""
    folder = tmp_path_factory.mktemp("flat")
    (folder / "flat.json").write_text('{"schema": "fsdvln.world/1", "buildings": []}\n')
    scenario = {
        "schema": "fsdvln.scenario/1", "world": "flat.json",
        "start": {"position": [0, 0, FLAT["altitude"]], "yaw_deg": FLAT["yaw_deg"]},
        "script": ["stop"],
        "camera": {"width": FLAT["width"], "height": FLAT["height"], "fov_deg": FLAT["fov_deg"],
                   "pitch_deg": FLAT["pitch_deg"]},
    }
    (folder / "flat_scenario.json").write_text(json.dumps(scenario))
    run_fsdvln("play", folder / "flat_scenario.json", "--out", folder / "run", "--quiet",
               check=True)
    return folder / "run"


@pytest.fixture(scope="module")
def oracle_eval(run_fsdvln, demo_data, tmp_path_factory):
    out = tmp_path_factory.mktemp("eval") / "ev"
    run_fsdvln("eval", "--data", demo_data / "val_seen.jsonl", "--policy", "oracle", "--limit",
               "3", "--dumps", "1", "--quiet", "--out", out, check=True)
    return out


TINY_TRAINING = {
    "schema": "fsdvln.train_config/1", "preset": "tiny", "episodes": 8,
    "stage1": {"steps": 3, "episodes": 2, "samples": 2, "warmup": 1},
    "stage2": {"steps": 2, "episodes": 2, "samples": 2, "warmup": 1},
    "log_every": 1, "checkpoint_every": 1000,
}


@pytest.fixture(scope="module")
def training_runs(run_fsdvln, demo_data, tmp_path_factory):
    """(finished run, run stopped after 2 steps with its checkpoint) of a 5-step training."""
    folder = tmp_path_factory.mktemp("train")
    (folder / "tiny.json").write_text(json.dumps(TINY_TRAINING))
    for name, extra in (("done", []), ("stopped", ["--stop-after", "2"])):
        run_fsdvln("train", "--data", demo_data, "--out", folder / name, "--config",
                   folder / "tiny.json", "--quiet", *extra, check=True)
    return folder / "done", folder / "stopped"


# --- models ----------------------------------------------------------------------------------

def raw_header(path):
    data = path.read_bytes()
    (n,) = struct.unpack("<Q", data[:8])
    return data, n, data[8:8 + n].decode("utf-8")


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_shipped_model_matches_model_info(name, source_dir, run_fsdvln):
    path = source_dir / "models" / (name + ".safetensors")
    info = json.loads(run_fsdvln("model", "info", "--json", path, check=True).stdout)
    model = fsdvln.load_model(path)

    assert model.schema == info["model_schema"]
    assert model.parameter_count == info["total_parameters"]
    assert model.config == info["config"]
    assert model.provenance == info["provenance"]
    assert len(model.vocab["tokens"]) == info["vocab_size"]
    assert model.vocab["tokens"][:5] == ["<pad>", "<unk>", "<bos>", "<eos>", "<num>"]
    for kind in ("action", "state"):
        assert model.normalization[kind]["dims"] == info["normalization"][kind]["dims"]
        np.testing.assert_allclose(model.normalization[kind]["mean"],
                                   info["normalization"][kind]["mean"], rtol=1e-6)
    assert model.metadata["format"] == "pt"
    assert set(model.dtypes.values()) == {"F32"}
    for tensor in model.tensors.values():
        assert tensor.dtype == np.float32 and np.isfinite(tensor).all()

    parts = {p["part"]: p["params"] for p in info["parameters"]}
    if model.schema == "fsdvln.agent_model/1":
        counted = {part: sum(t.size for n, t in model.tensors.items() if n.startswith(prefixes))
                   for part, prefixes in AGENT_PARTS.items()}
        assert counted == parts
        slow, fast = model.config["slow"], model.config["fast"]
        t = model.tensors
        assert t["slow.tok_embed.weight"].shape == (info["vocab_size"], slow["dim"])
        assert t["slow.text_pos.weight"].shape == (slow["max_text_tokens"], slow["dim"])
        assert t["slow.patch_embed.proj.weight"].shape == (slow["dim"], 3, slow["patch"],
                                                           slow["patch"])
        assert t["slow.image_pos.weight"].shape == ((slow["image_size"] // slow["patch"]) ** 2,
                                                    slow["dim"])
        assert t["fast.aed.chunk_pos.weight"].shape == (fast["horizon"], fast["dim"])
        blocks = {n.split(".")[3] for n in t if n.startswith("fast.dit.blocks.")}
        assert len(blocks) == fast["blocks"]
    else:
        policy = model.config["policy"]
        assert list(parts) == [policy]
        if policy in ("seq2seq", "cma"):
            assert model.tensors[policy + ".tok_embed.weight"].shape == (
                info["vocab_size"], model.config["dim"])
            assert model.tensors[policy + ".text_lstm.weight_hh"].shape == (
                4 * model.config["hidden"], model.config["hidden"])


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_shipped_model_bytes_and_header_layout(name, source_dir):
    """The tensors are the file's bytes, and the header is laid out as formats.md says the
    reference writer lays it out."""
    path = source_dir / "models" / (name + ".safetensors")
    model = fsdvln.load_model(path)
    data, n, text = raw_header(path)
    header = json.loads(text)

    assert n % 8 == 0 and n == model.header_bytes
    assert text.rstrip(" ") == json.dumps(header, separators=(",", ":"), ensure_ascii=False)
    assert len(text) - len(text.rstrip(" ")) < 8
    assert list(header)[0] == "__metadata__"
    assert list(header["__metadata__"]) == sorted(header["__metadata__"])
    names = [k for k in header if k != "__metadata__"]
    assert names == sorted(names)  # all F32: ordered by name
    assert list(model.tensors) == names
    at = 0
    for tensor_name in names:
        begin, end = header[tensor_name]["data_offsets"]
        assert begin == at
        at = end
        tensor = model.tensors[tensor_name]
        assert list(tensor.shape) == header[tensor_name]["shape"]
        assert tensor.tobytes() == data[8 + n + begin:8 + n + end]
        assert not tensor.flags.writeable
    assert at == len(data) - 8 - n


def test_training_checkpoint_and_trained_model(training_runs):
    done, stopped = training_runs
    model = fsdvln.load_model(done / "model.safetensors")
    assert model.schema == "fsdvln.agent_model/1"
    assert model.config["slow"]["dim"] == 32  # the tiny preset
    assert model.provenance["made_by"] == "fsdvln train"
    assert model.provenance["train_config"]["stage1"]["steps"] == 3

    checkpoint = fsdvln.load_model(stopped / "checkpoint.safetensors")
    assert checkpoint.schema == "fsdvln.train_checkpoint/1"
    assert checkpoint.metadata["stage"] == "1" and checkpoint.metadata["step"] == "2"
    assert checkpoint.train_config["schema"] == "fsdvln.train_config/1"
    assert checkpoint.config is None and checkpoint.vocab is None
    params = {n[len("param."):] for n in checkpoint.tensors if n.startswith("param.")}
    assert set(model.tensors) <= params
    moments = {n[len("adam_m."):] for n in checkpoint.tensors if n.startswith("adam_m.")}
    assert moments and moments <= params
    for n in moments:
        assert checkpoint.tensors["adam_v." + n].shape == checkpoint.tensors["param." + n].shape


def safetensors_bytes(tensors, metadata=None, pad=True):
    """A safetensors file written here, independently of the readers: tensors is a list of
    (name, dtype, shape, raw bytes) in data order."""
    header = {}
    if metadata is not None:
        header["__metadata__"] = metadata
    at = 0
    for name, dtype, shape, raw in tensors:
        header[name] = {"dtype": dtype, "shape": list(shape), "data_offsets": [at, at + len(raw)]}
        at += len(raw)
    text = json.dumps(header, separators=(",", ":")).encode()
    if pad:
        text += b" " * (-len(text) % 8)
    return struct.pack("<Q", len(text)) + text + b"".join(t[3] for t in tensors)


def test_every_safetensors_dtype(tmp_path):
    rng = np.random.default_rng(3)
    plain = {
        "BOOL": np.array([True, False, True]), "U8": np.array([0, 7, 255], np.uint8),
        "I8": np.array([-128, 0, 127], np.int8), "I16": np.array([-2, 30000], "<i2"),
        "U16": np.array([1, 65535], "<u2"), "F16": np.array([0.5, -2.25, 65504], "<f2"),
        "I32": np.array([[-5, 6], [7, 2 ** 31 - 1]], "<i4"), "U32": np.array([2 ** 32 - 1], "<u4"),
        "F32": rng.standard_normal((2, 3, 4)).astype("<f4"), "F64": np.array([math.pi], "<f8"),
        "I64": np.array([-(2 ** 62), 5], "<i8"), "U64": np.array([2 ** 64 - 1], "<u8"),
    }
    tensors = [(dtype, dtype, a.shape, a.tobytes()) for dtype, a in plain.items()]
    # BF16 is the top half of a float32: these values are exact in it.
    bf16 = np.array([1.0, -2.5, 3.140625, 0.0], np.float32)
    tensors.append(("BF16", "BF16", (4,), (bf16.view("<u4") >> 16).astype("<u2").tobytes()))
    # Bytes of known float8 values: E5M2 is the top byte of a float16, E4M3 (fn) has bias 7.
    e5m2 = {0x3C: 1.0, 0xC0: -2.0, 0x7B: 57344.0, 0x7C: math.inf, 0x01: 2.0 ** -16}
    e4m3 = {0x38: 1.0, 0x7E: 448.0, 0x01: 2.0 ** -9, 0xB8: -1.0, 0x7F: math.nan, 0x00: 0.0}
    tensors.append(("F8_E5M2", "F8_E5M2", (5,), bytes(e5m2)))
    tensors.append(("F8_E4M3", "F8_E4M3", (6,), bytes(e4m3)))
    tensors.append(("scalar", "F32", (), struct.pack("<f", 2.5)))
    tensors.append(("empty", "F32", (0, 3), b""))
    path = tmp_path / "all.safetensors"
    path.write_bytes(safetensors_bytes(tensors, {"note": "every dtype"}))

    model = fsdvln.load_model(path)
    assert model.metadata == {"note": "every dtype"}
    assert model.schema is None and model.config is None
    for dtype, expected in plain.items():
        got = model.tensors[dtype]
        assert got.dtype == expected.dtype.newbyteorder("=") and got.shape == expected.shape
        np.testing.assert_array_equal(got, expected)
        assert model.dtypes[dtype] == dtype
    np.testing.assert_array_equal(model.tensors["BF16"], bf16)
    assert model.tensors["BF16"].dtype == np.float32
    np.testing.assert_array_equal(model.tensors["F8_E5M2"], list(e5m2.values()))
    np.testing.assert_array_equal(model.tensors["F8_E4M3"], list(e4m3.values()))
    assert model.tensors["scalar"].shape == () and model.tensors["scalar"] == 2.5
    assert model.tensors["empty"].shape == (0, 3)
    assert model.parameter_count == sum(a.size for a in plain.values()) + 4 + 5 + 6 + 1


def test_bf16_agrees_with_torch(tmp_path):
    torch = pytest.importorskip("torch")
    values = torch.tensor([0.1, -7.3, 1e-3, 3e38, -0.0], dtype=torch.bfloat16)
    raw = values.view(torch.int16).numpy().astype("<i2").tobytes()
    path = tmp_path / "bf16.safetensors"
    path.write_bytes(safetensors_bytes([("x", "BF16", (5,), raw)]))
    np.testing.assert_array_equal(fsdvln.load_model(path).tensors["x"],
                                  values.float().numpy())


TWO = [("bias", "F32", (2,), struct.pack("<2f", 1, -2)),
       ("weight", "F32", (2, 2), struct.pack("<4f", 0.5, 0.25, -1, 3))]


def test_documented_two_tensor_example(tmp_path):
    path = tmp_path / "model.safetensors"
    path.write_bytes(safetensors_bytes(TWO, {"format": "pt"}))
    assert path.read_bytes()[:8] == bytes([0x98, 0, 0, 0, 0, 0, 0, 0])  # N = 152, as documented
    model = fsdvln.load_model(path)
    np.testing.assert_array_equal(model.tensors["bias"], [1, -2])
    np.testing.assert_array_equal(model.tensors["weight"], [[0.5, 0.25], [-1, 3]])
    with pytest.raises(ValueError):
        model.tensors["weight"][0, 0] = 7  # read-only views of the file's bytes
    copy = model.tensors["weight"].copy()
    copy[0, 0] = 7
    assert model.tensors["weight"][0, 0] == 0.5


def edited_header(edit, metadata=None, tensors=TWO, extra=b""):
    def build():
        data = safetensors_bytes(tensors, metadata)
        (n,) = struct.unpack("<Q", data[:8])
        header = json.loads(data[8:8 + n])
        edit(header)
        text = json.dumps(header, separators=(",", ":")).encode()
        return struct.pack("<Q", len(text)) + text + data[8 + n:] + extra
    return build


MALFORMED_MODELS = [
    ("short", lambda: b"\x05\0\0\0\0", "m.safetensors: truncated: 5 bytes, shorter than the 8-byte"
     " header length"),
    ("header_past_end", lambda: struct.pack("<Q", 1000) + safetensors_bytes(TWO)[8:],
     "m.safetensors: truncated: the header is 1000 bytes but the file has 144 after the length"),
    ("data_cut", lambda: safetensors_bytes(TWO)[:-4],
     'm.safetensors: truncated: tensor "weight" ends at byte 24 of a 20-byte data section'),
    ("bad_dtype", edited_header(lambda h: h["weight"].update(dtype="F33")),
     'm.safetensors: tensor "weight": unknown dtype "F33"'),
    ("wrong_shape", edited_header(lambda h: h["weight"].update(shape=[2, 3])),
     'm.safetensors: tensor "weight": data_offsets [8, 24] do not hold shape [2, 3] of F32'),
    ("negative_shape", edited_header(lambda h: h["weight"].update(shape=[2, -2])),
     'm.safetensors: tensor "weight": shape entries must be non-negative integers'),
    ("gap", edited_header(lambda h: h["weight"].update(data_offsets=[12, 28]),
                          extra=b"\0" * 4),
     'm.safetensors: corrupt: tensor "weight" does not start where the previous one ends'
     " (byte 8)"),
    ("bytes_left_over", edited_header(lambda h: None, extra=b"\0" * 8),
     "m.safetensors: corrupt: the tensors cover 24 bytes of a 32-byte data section"),
    ("unknown_entry_field", edited_header(lambda h: h["bias"].update(extra=1)),
     'm.safetensors: tensor "bias": unknown field "extra"'),
    ("offsets_not_a_pair", edited_header(lambda h: h["bias"].update(data_offsets=[0])),
     'm.safetensors: tensor "bias": expected data_offsets [begin, end]'),
    ("metadata_not_string", edited_header(lambda h: h["__metadata__"].update(format=1), {}),
     'm.safetensors: __metadata__ "format" must be a string, got 1'),
    ("duplicate_tensor", lambda: safetensors_bytes(TWO).replace(b'"bias"', b'"weight"'),
     'm.safetensors: corrupt header: duplicate key "weight"'),
    ("header_not_object", lambda: struct.pack("<Q", 8) + b"[1,2]   ",
     "m.safetensors: corrupt header: expected a JSON object, got an array of 2 items"),
]


@pytest.mark.parametrize("build,expected", [c[1:] for c in MALFORMED_MODELS],
                         ids=[c[0] for c in MALFORMED_MODELS])
def test_malformed_model_file(build, expected, tmp_path, monkeypatch, run_fsdvln):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "m.safetensors").write_bytes(build())
    assert one_line_error(ValueError, fsdvln.load_model, "m.safetensors") == expected
    # The C++ reader of the same file says the same line.
    done = run_fsdvln("model", "info", "m.safetensors", cwd=tmp_path)
    assert cxx_error(done) == expected


def test_model_header_that_is_not_json(tmp_path, run_fsdvln):
    path = tmp_path / "m.safetensors"
    data = safetensors_bytes(TWO)
    path.write_bytes(data.replace(b'"bias":', b'"bias" ', 1))
    # The byte of the file where ':' was expected: the '{' after the blank.
    at = data.index(b'"bias":') + len(b'"bias" ')
    where = "%s: corrupt header at byte %d: " % (path, at)
    assert one_line_error(ValueError, fsdvln.load_model, path) == where + "Expecting ':' delimiter"
    # The C++ reader names the same byte (in its JSON parser's words after it).
    assert cxx_error(run_fsdvln("model", "info", path)).startswith(where)


def agent_model_metadata(source_dir):
    return fsdvln.load_model(source_dir / "models" / "random.safetensors").metadata


@pytest.mark.parametrize("edit,expected", [
    (lambda m: m.pop("vocab"), 'm.safetensors: __metadata__: expected a "vocab" entry, got none'),
    (lambda m: m.update(config='{"schema": "fsdvln.baseline_config/1",, }'),
     'm.safetensors (metadata "config"):1:39: expected valid JSON, got a syntax error (expecting'
     " property name enclosed in double quotes)"),
    (lambda m: m.update(config='{"schema": "fsdvln.agent_config/1"}'),
     'm.safetensors (metadata "config"): /schema: expected "fsdvln.baseline_config/1", got'
     ' "fsdvln.agent_config/1"'),
    (lambda m: m.update(provenance="[]"),
     'm.safetensors (metadata "provenance"): expected a JSON object'),
    (lambda m: m.update(vocab='{"schema": "fsdvln.vocab/1", "tokens": ["<pad>"]}'),
     'm.safetensors (metadata "vocab"): /tokens: expected an array starting with the special'
     " tokens, got an array of 1 item"),
], ids=["missing_vocab", "config_not_json", "config_schema", "provenance", "vocab"])
def test_malformed_model_metadata(edit, expected, source_dir, tmp_path, monkeypatch):
    metadata = agent_model_metadata(source_dir)
    edit(metadata)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "m.safetensors").write_bytes(safetensors_bytes(
        [("random.stop_probability", "F32", (1,), struct.pack("<f", 0.1))], metadata))
    assert one_line_error(ValueError, fsdvln.load_model, "m.safetensors") == expected


# --- run dumps -------------------------------------------------------------------------------

def test_run_dump_of_the_demo_scenario(demo_run, source_dir):
    run = fsdvln.load_run(demo_run)
    raw = json.loads((demo_run / "trajectory.json").read_text())
    script = json.loads((source_dir / "scenarios" / "demo.json").read_text())["script"]
    t = run.trajectory

    assert t == raw  # the Document is the file's JSON
    np.testing.assert_array_equal(t.positions, [s["pose"]["position"] for s in raw["steps"]])
    np.testing.assert_array_equal(t.yaw_deg, [s["pose"]["yaw_deg"] for s in raw["steps"]])
    assert t.positions.shape == (len(script) + 1, 3) and t.positions.dtype == np.float64
    assert t.action_names == [None] + script
    assert t.actions.tolist() == [-1] + [fsdvln.ACTION_NAMES.index(a) for a in script]
    assert t.actions.dtype == np.int64
    assert t.step.tolist() == list(range(len(script) + 1))
    assert t.reason == "stop" and t.done.tolist() == [False] * len(script) + [True]
    assert not t.collided.any()
    np.testing.assert_array_equal(t.altitude_m, t.positions[:, 2])
    assert (np.diff(t.sim_time_s) >= 0).all() and np.isfinite(t.clearance_m).all()
    assert np.isnan(t.decision_ms).all()  # script playback is not timed
    # The demo climbs 5 x 3 m from 2 m, then flies north: 12 x 9 m.
    assert t.positions[5, 2] == pytest.approx(17.0)
    assert t.positions[17, 1] - t.positions[5, 1] == pytest.approx(108.0)

    assert run.metrics == json.loads((demo_run / "metrics.json").read_text())
    assert run.metrics["success"] is True and run.metrics["steps"] == len(script)
    assert run.timing is None and run.events is None
    assert run.topdown_path.endswith("topdown.png") and run.video_path is None
    assert len(run.frame_paths) == len(run.depth_mm_paths) == len(script) + 1
    assert run.frame_paths[3].endswith(os.path.join("frames", "0003.png"))

    frame = run.frame(0)
    assert frame.shape == (224, 224, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 200
    # Row 0 is the top: sky there, ground (and buildings) at the bottom.
    assert not np.array_equal(frame[0].mean(axis=0), frame[-1].mean(axis=0))
    assert not np.array_equal(run.frame(0), run.frame(10))
    stack = run.frames()
    assert stack.shape == (len(script) + 1, 224, 224, 3)
    np.testing.assert_array_equal(stack[10], run.frame(10))

    for step in (0, 10, len(script)):
        depth = run.depth(step)
        assert depth.shape == (224, 224) and depth.dtype == np.float32
        assert depth.min() >= 0 and depth.max() <= CLAMPED
        near = depth < CLAMPED
        assert near.mean() > 0.2  # the ground and buildings ahead
        colour = run.depth_rgb(step)
        # The colour map is black only at max_range: nothing nearer than 65.535 m is black.
        assert colour[near].max(axis=1).min() > 0
        far = run.depth(step, far=np.inf)
        assert np.isinf(far[~near]).all()
        np.testing.assert_array_equal(far[near], depth[near])

    top = fsdvln.load_frame(run.topdown_path)
    assert top.ndim == 3 and top.shape[2] == 3 and top.shape[0] > 500


def test_depth_mm_is_the_ground_plane_of_a_flat_world(flat_run):
    """The ray-cast depth of a world without buildings, against the camera model's geometry."""
    run = fsdvln.load_run(flat_run)
    depth = run.depth(0)
    w, h = FLAT["width"], FLAT["height"]
    assert depth.shape == (h, w)
    f = (w / 2) / math.tan(math.radians(FLAT["fov_deg"]) / 2)
    pitch = math.radians(FLAT["pitch_deg"])
    for v in range(h):
        b = (v + 0.5 - h / 2) / f
        down = b * math.cos(pitch) - math.sin(pitch)  # the ray's fall per metre along the axis
        metres = min(FLAT["altitude"] / down, 100.0) if down > 0 else 100.0
        expected = min(round(metres * 1000), 65535) / 1000
        np.testing.assert_allclose(depth[v], expected, atol=2e-3, err_msg="row %d" % v)
    centre = depth[h // 2 - 1: h // 2 + 1].mean()
    assert centre == pytest.approx(FLAT["altitude"] / math.sin(-pitch), abs=0.5)
    # The frame agrees: blue sky above the horizon (row 5.5 here), the ground where it is near.
    frame = run.frame(0).astype(int)
    assert frame.shape == (h, w, 3)
    assert (frame[:5, :, 2] > frame[:5, :, 0] + 30).all()
    ground = frame[depth < 40]
    assert len(ground) >= w * h / 2 and (ground[:, 2] < ground[:, 1]).all()


def test_run_folder_errors(tmp_path, demo_run):
    assert one_line_error(FileNotFoundError, fsdvln.load_run, tmp_path / "none") == (
        "%s: cannot open: No such file or directory" % (tmp_path / "none"))
    (tmp_path / "file").write_text("x")
    assert one_line_error(NotADirectoryError, fsdvln.load_run, tmp_path / "file") == (
        "%s: expected a folder (a run dump), got a file" % (tmp_path / "file"))
    (tmp_path / "empty").mkdir()
    message = one_line_error(FileNotFoundError, fsdvln.load_run, tmp_path / "empty")
    assert message == "%s: cannot open: No such file or directory" % (
        tmp_path / "empty" / "trajectory.json")
    with pytest.raises(FileNotFoundError) as info:
        fsdvln.load_run(demo_run).frame(99)
    assert str(info.value).endswith("frames/0099.png: cannot open: No such file or directory")


# --- evaluations, episodes, data sets --------------------------------------------------------

def raw_lines(path):
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def test_oracle_evaluation(oracle_eval, demo_data):
    ev = fsdvln.load_evaluation(oracle_eval)
    episodes = raw_lines(demo_data / "val_seen.jsonl")[:3]

    assert ev.summary == json.loads((oracle_eval / "summary.json").read_text())
    assert ev.summary["policy"] == "oracle" and ev.summary["episodes"] == 3
    assert ev.episodes == raw_lines(oracle_eval / "episodes.jsonl")
    assert [e["episode_id"] for e in ev.episodes] == [e["episode_id"] for e in episodes]
    assert ev.table["index"].tolist() == [0, 1, 2]
    assert ev.table["steps"].tolist() == [len(e["reference_actions"]) for e in episodes]
    assert ev.table["success"].dtype == bool and ev.table["success"].all()
    assert not ev.table["collided"].any()
    np.testing.assert_array_equal(ev.table["ne_m"], 0.0)
    np.testing.assert_array_equal(ev.table["spl"], 1.0)
    assert ev.table["reason"] == ["stop"] * 3
    assert [t["index"] for t in ev.timing] == [0, 1, 2]
    assert all(t["decision_ms"] is None for t in ev.timing)  # oracle playback is not timed
    assert list(ev.dump_paths) == [0]

    run = ev.run(0)
    reference = np.array(episodes[0]["reference_path"])
    # The oracle flies the reference: one waypoint per pose, then stop where it ends.
    np.testing.assert_allclose(run.trajectory.positions[:-1], reference[:, :3], atol=1e-5)
    np.testing.assert_allclose(run.trajectory.positions[-1], episodes[0]["goal"]["position"],
                               atol=1e-5)
    assert run.trajectory["episode_id"] == episodes[0]["episode_id"]
    assert run.metrics == ev.episodes[0]["metrics"]
    with pytest.raises(KeyError):
        ev.run(2)


def test_episode_file(demo_data):
    path = demo_data / "train.jsonl"
    episodes = fsdvln.load_episodes(path)
    raw = raw_lines(path)
    manifest = json.loads((demo_data / "manifest.json").read_text())

    assert len(episodes) == manifest["splits"]["train"]["episodes"] == len(raw) == 32
    assert episodes == raw and episodes.ids == [e["episode_id"] for e in raw]
    np.testing.assert_array_equal(episodes.start_positions, [e["start"]["position"] for e in raw])
    np.testing.assert_array_equal(episodes.goal_positions, [e["goal"]["position"] for e in raw])
    np.testing.assert_array_equal(episodes.start_yaw_deg, [e["start"]["yaw_deg"] for e in raw])
    np.testing.assert_array_equal(episodes.goal_radius_m, 20.0)
    np.testing.assert_array_equal(episodes.max_steps, 100)
    for e, r in zip(episodes, raw):
        assert e.reference_path.shape == (len(r["reference_path"]), 4)
        np.testing.assert_array_equal(e.reference_path, r["reference_path"])
        assert [fsdvln.ACTION_NAMES[i] for i in e.reference_actions] == r["reference_actions"]
        assert e.reference_actions[-1] == 0
        assert len(e.reference_path) == np.count_nonzero(e.reference_actions) + 1
        assert os.path.samefile(e.world_path, demo_data / r["world"])
    assert [e.line for e in episodes] == list(range(1, 33))
    world = fsdvln.load_world(episodes[0].world_path)
    assert world["style"] == "downtown"


def test_episode_yaws_are_wrapped_in_the_arrays(demo_data, tmp_path):
    episode = episode_lines(demo_data, 1)[0]
    episode["start"]["yaw_deg"] = 270
    episode["reference_path"][0][3] = -180
    episode["reference_path"][1][3] = 540
    path = tmp_path / "eps.jsonl"
    path.write_text(json.dumps(episode) + "\n")
    e = fsdvln.load_episodes(path)[0]
    assert e.start_yaw_deg == -90 and e["start"]["yaw_deg"] == 270  # the dict stays as written
    assert e.reference_path[0, 3] == 180 and e.reference_path[1, 3] == 180


def test_data_set_folder(demo_data):
    ds = fsdvln.load_dataset(demo_data)
    assert sorted(ds.splits) == ["train", "val_seen", "val_unseen"]
    assert ds.manifest["seed"] == 7 and ds.manifest["schema"] == "fsdvln.manifest/1"
    assert len(ds.vocab["tokens"]) == ds.manifest["vocab"]["size"]
    assert ds.vocab.index["<unk>"] == 1 and ds.vocab.counts.dtype == np.int64
    assert ds.vocab.counts[:5].tolist() == [0] * 5 and (ds.vocab.counts[5:] > 0).all()
    assert [os.path.basename(p) for p in ds.world_paths] == ["downtown.json", "harbor.json"]
    unseen = ds.episodes("val_unseen")
    assert len(unseen) == 4 and {e["world"] for e in unseen} == {"worlds/harbor.json"}
    with pytest.raises(KeyError):
        ds.episodes("test")
    # The vocabulary a model was trained on is the data set's.
    assert fsdvln.load_vocab(demo_data / "vocab.json") == ds.vocab


def test_training_loss(training_runs):
    done, stopped = training_runs
    loss = fsdvln.load_loss(done)
    with open(done / "loss.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(loss) == ["stage", "step", "loss", "lr", "grad_norm", "samples_per_s"]
    assert loss["stage"].tolist() == [1, 1, 1, 2, 2] and loss["step"].tolist() == [1, 2, 3, 4, 5]
    assert loss["step"].dtype == np.int64 and loss["loss"].dtype == np.float64
    for column in ("loss", "lr", "grad_norm", "samples_per_s"):
        np.testing.assert_array_equal(loss[column], [float(r[column]) for r in rows])
    assert fsdvln.load_loss(stopped / "loss.csv")["step"].tolist() == [1, 2]


LOSS_HEADER = "stage,step,loss,lr,grad_norm,samples_per_s"


@pytest.mark.parametrize("text,expected", [
    ("", "loss.csv:1: expected the header stage,step,loss,lr,grad_norm,samples_per_s, got an"
     " empty file"),
    ("stage,step,loss\n1,1,0.5\n", "loss.csv:1: expected the header stage,step,loss,lr,grad_norm,"
     "samples_per_s, got 'stage,step,loss'"),
    ("H\n1,1,0.5,0.1,1,100\n1,2,0.5,0.1,1\n", "loss.csv:3: expected 6 fields (stage,step,loss,lr,"
     "grad_norm,samples_per_s), got 5"),
    ("H\n1,1,0.5,0.1,1,100\n\n", "loss.csv:3: expected 6 fields (stage,step,loss,lr,grad_norm,"
     "samples_per_s), got 0 (an empty line)"),
    ("H\n2,1,0.5,0.1,1,100\n1,2,0.5,0.1,1,100\n", "loss.csv:3: stage: expected 2 (stage 2 began"
     " at line 2), got 1"),
    ("H\n1,2,0.5,0.1,1,100\n1,2,0.5,0.1,1,100\n", "loss.csv:3: step: expected an integer > 2 (the"
     " step of line 2), got '2'"),
    ("H\n1,1,nan,0.1,1,100\n", "loss.csv:2: loss: expected a finite number >= 0, got 'nan'"),
    ("H\n1,1,0.5,+0.1,1,100\n", "loss.csv:2: lr: expected a finite number >= 0, got '+0.1'"),
    ("H\n1,1,0.5,0.1,-1,100\n", "loss.csv:2: grad_norm: expected a finite number >= 0, got '-1'"),
    ("H\n", "loss.csv: expected at least one row after the header, got none"),
], ids=["empty", "header", "fields", "blank_line", "stage_back", "step_not_increasing", "nan",
        "plus_sign", "negative", "no_rows"])
def test_malformed_loss_csv(text, expected, tmp_path, monkeypatch, run_fsdvln):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "loss.csv").write_text(text.replace("H\n", LOSS_HEADER + "\n"))
    assert one_line_error(ValueError, fsdvln.load_loss, "loss.csv") == expected
    done = run_fsdvln("figure", "loss", ".", "--out", "fig.png", cwd=tmp_path)
    assert cxx_error(done) == "./" + expected


# --- worlds ----------------------------------------------------------------------------------

@pytest.mark.parametrize("name", EXAMPLE_WORLDS)
def test_example_world_matches_world_info(name, source_dir, run_fsdvln):
    path = source_dir / "worlds" / "examples" / (name + ".json")
    info = json.loads(run_fsdvln("world", "info", "--json", path, check=True).stdout)
    world = fsdvln.load_world(path)
    raw = json.loads(path.read_text())

    assert world == raw
    assert len(world.ids) == info["buildings"] == world.centers.shape[0]
    assert {s: world.shapes.count(s) for s in info["shapes"]} == info["shapes"]
    assert len(world.street_width) == info["streets"]
    assert world.heights.max() == info["tallest_m"]
    assert world.bounds_given == (not info["bounds"]["default"])
    np.testing.assert_allclose(world.bounds, [info["bounds"]["min"], info["bounds"]["max"]],
                               rtol=0, atol=1e-9)
    landmarks = [i for i, tags in enumerate(world.tags) if "landmark" in tags]
    assert [world.ids[i] for i in landmarks] == [l["id"] for l in info["landmarks"]]
    for field, array in (("center", world.centers), ("height", world.heights)):
        np.testing.assert_array_equal(array[landmarks], [l[field] for l in info["landmarks"]])
    for i, b in enumerate(raw["buildings"]):
        assert world.index[b["id"]] == i
        np.testing.assert_array_equal(world.sizes[i], b["size"])
        assert world.yaw_deg[i] == b.get("yaw_deg", 0)
    assert world.rgb.dtype == np.uint8 and world.rgb.shape == (len(world.ids), 3)


def test_world_colours_and_default_bounds(tmp_path, run_fsdvln):
    path = tmp_path / "w.json"
    path.write_text(json.dumps({"schema": "fsdvln.world/1", "note": "kept", "buildings": [
        {"id": "a", "shape": "box", "center": [0, 0], "size": [10, 10], "height": 5,
         "rgb": [200, 45, 30]},
        {"id": "b", "shape": "tree", "center": [30, 0], "size": [8, 8], "height": 9,
         "color": "gray"},
        {"id": "c", "shape": "box", "center": [60, 0], "size": [4, 2], "height": 300,
         "yaw_deg": 90},
        {"id": "d", "shape": "lshape", "center": [-40, 50], "size": [10, 10], "height": 5,
         "color": "blue", "rgb": [1, 2, 3], "cut": [0.5, 0.5], "yaw_deg": 45}]}))
    world = fsdvln.load_world(path)
    assert world["note"] == "kept"
    assert world.colors == ["red", "grey", "grey", "blue"]
    assert world.rgb.tolist() == [[200, 45, 30], [128, 128, 128], [128, 128, 128], [1, 2, 3]]
    # Default bounds: the footprints' extent + 100 m, z up to the tallest + 50. c is turned
    # 90 degrees: 2 m along x. The L-shape turned 45 degrees reaches 5 sqrt(2) m west of its
    # centre, but north only 5 / sqrt(2) m: its removed corner would have reached 5 sqrt(2).
    r = 5 * math.sqrt(2)
    np.testing.assert_allclose(world.bounds, [[-40 - r - 100, -105, 0],
                                              [61 + 100, 50 + r / 2 + 100, 350]])
    assert not world.bounds_given
    info = json.loads(run_fsdvln("world", "info", "--json", path, check=True).stdout)
    np.testing.assert_allclose(world.bounds, [info["bounds"]["min"], info["bounds"]["max"]],
                               rtol=0, atol=1e-9)


# --- JSON errors, in the C++ readers' words --------------------------------------------------

BUILDING = '{"id": "a", "shape": "box", "center": [0, 0], "size": [10, 10], "height": 5}'
WORLD_CASES = [
    ("wrong_schema", '{"schema": "fsdvln.world/2", "buildings": []}',
     'w.json: /schema: expected "fsdvln.world/1", got "fsdvln.world/2"'),
    ("no_schema", '{"buildings": []}',
     'w.json: /schema: expected "fsdvln.world/1", got nothing (the field is missing)'),
    ("missing_height", '{"schema": "fsdvln.world/1", "buildings": [%s]}' % BUILDING.replace(
        ', "height": 5', ""),
     "w.json: /buildings/0/height: expected a positive number, got nothing (the field is"
     " missing)"),
    ("negative_height", '{"schema": "fsdvln.world/1", "buildings": [%s]}' % BUILDING.replace(
        '"height": 5', '"height": -3'),
     "w.json: /buildings/0/height: expected a positive number, got -3"),
    ("unknown_shape", '{"schema": "fsdvln.world/1", "buildings": [%s]}' % BUILDING.replace(
        '"box"', '"cube"'),
     'w.json: /buildings/0/shape: expected one of box, cylinder, tiered, pagoda, lshape, dome,'
     ' house, tree, got "cube"'),
    ("center_too_short", '{"schema": "fsdvln.world/1", "buildings": [%s]}' % BUILDING.replace(
        "[0, 0]", "[0]"),
     "w.json: /buildings/0/center: expected an array of 2 numbers, got an array of 1 item"),
    ("buildings_not_array", '{"schema": "fsdvln.world/1", "buildings": {}}',
     "w.json: /buildings: expected an array of buildings, got an object"),
    ("duplicate_key", '{"schema": "fsdvln.world/1", "buildings": [{"id": "a", "id": "b"}]}',
     'w.json: /buildings/0/id: expected each key once, got a second "id"'),
    ("duplicate_id", '{"schema": "fsdvln.world/1", "buildings": [%s, %s]}' % (
        BUILDING, BUILDING.replace("[0, 0]", "[50, 0]")),
     'w.json: /buildings/1/id: expected an id no other building has, got "a" (also'
     " /buildings/0/id)"),
    ("empty", "", "w.json:1:1: expected valid JSON, got the file is empty"),
    ("too_large", '{"schema": "fsdvln.world/1", "buildings": [], "x": 1e999}',
     "w.json:1:52: expected a finite number, got 1e999 (too large to represent)"),
    ("not_an_object", "[1, 2]", "w.json: /: expected an object, got an array of 2 items"),
]


@pytest.mark.parametrize("text,expected", [c[1:] for c in WORLD_CASES],
                         ids=[c[0] for c in WORLD_CASES])
def test_malformed_world_as_the_command_says(text, expected, tmp_path, monkeypatch, run_fsdvln):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "w.json").write_text(text)
    assert one_line_error(ValueError, fsdvln.load_world, "w.json") == expected
    assert cxx_error(run_fsdvln("world", "info", "w.json", cwd=tmp_path)) == expected


def test_text_that_is_not_json(tmp_path, monkeypatch, run_fsdvln):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "w.json").write_text('{\n  "schema": "fsdvln.world/1",\n  "buildings": [tru]\n}')
    message = one_line_error(ValueError, fsdvln.load_world, "w.json")
    assert message.startswith("w.json:3:17: expected valid JSON, got ")
    # The C++ parser names the line too (its column is the last byte it read).
    assert cxx_error(run_fsdvln("world", "info", "w.json", cwd=tmp_path)).startswith(
        "w.json:3:")
    (tmp_path / "w.json").write_text('{"schema": "fsdvln.world/1",\n  "buildings": [],\n'
                                     '  "x": 1e999}')
    assert one_line_error(ValueError, fsdvln.load_world, "w.json") == (
        "w.json:3:8: expected a finite number, got 1e999 (too large to represent)")
    assert cxx_error(run_fsdvln("world", "info", "w.json", cwd=tmp_path)) == (
        "w.json:3:8: expected a finite number, got 1e999 (too large to represent)")
    (tmp_path / "w.json").write_text('{"schema": "fsdvln.world/1", "buildings": [], "x": NaN}')
    assert one_line_error(ValueError, fsdvln.load_world, "w.json") == (
        "w.json:1:52: expected valid JSON, got NaN (not a JSON number)")
    (tmp_path / "w.json").write_bytes(b'{"schema": "fsdvln.world/1", "name": "\xff"}')
    assert one_line_error(ValueError, fsdvln.load_world, "w.json") == (
        "w.json:1:39: expected valid JSON, got invalid UTF-8")


def test_missing_file_and_folder(tmp_path, monkeypatch, run_fsdvln):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FileNotFoundError) as info:
        fsdvln.load_world("nope.json")
    assert str(info.value) == "nope.json: cannot open: No such file or directory"
    assert info.value.errno == errno.ENOENT and info.value.filename == "nope.json"
    assert cxx_error(run_fsdvln("world", "info", "nope.json", cwd=tmp_path)) == str(info.value)
    (tmp_path / "d").mkdir()
    with pytest.raises(IsADirectoryError) as info:
        fsdvln.load_world("d")
    assert str(info.value) == "d: expected a file, got a directory"
    assert cxx_error(run_fsdvln("world", "info", "d", cwd=tmp_path)) == str(info.value)
    for loader in (fsdvln.load_episodes, fsdvln.load_model, fsdvln.load_png, fsdvln.load_loss,
                   fsdvln.load_trajectory, fsdvln.load_json):
        with pytest.raises(FileNotFoundError):
            loader("nope")


def episode_lines(demo_data, count=3):
    return [json.loads(l) for l in (demo_data / "val_seen.jsonl").read_text().splitlines()][:count]


def edit_episode(index, edit):
    def apply(lines):
        edit(lines[index])
        return lines
    return apply


EPISODE_CASES = [
    ("wrong_type", edit_episode(0, lambda e: e["start"].update(yaw_deg="east")),
     'eps.jsonl:1: /start/yaw_deg: expected a number, got "east"'),
    ("missing_instruction", edit_episode(1, lambda e: e.pop("instruction")),
     "eps.jsonl:2: /instruction: expected a non-empty string, got nothing (the field is missing)"),
    ("wrong_schema", edit_episode(2, lambda e: e.update(schema="fsdvln.episode/0")),
     'eps.jsonl:3: /schema: expected "fsdvln.episode/1", got "fsdvln.episode/0"'),
    ("bad_action", edit_episode(0, lambda e: e["reference_actions"].__setitem__(1, "jump")),
     'eps.jsonl:1: /reference_actions/1: expected an action name (stop, forward_3, turn_left,'
     ' turn_right, ascend, descend, forward_6, forward_9), got "jump"'),
    ("no_stop", edit_episode(0, lambda e: e["reference_actions"].__setitem__(-1, "ascend")),
     None),
    ("path_count", edit_episode(1, lambda e: e["reference_path"].pop()), None),
    ("goal_radius", edit_episode(0, lambda e: e["goal"].update(radius_m=0)),
     "eps.jsonl:1: /goal/radius_m: expected a positive number, got 0"),
    ("max_steps", edit_episode(2, lambda e: e.update(max_steps=2.5)),
     "eps.jsonl:3: /max_steps: expected an integer from 1 to 1000000, got 2.5"),
]


@pytest.mark.parametrize("edit,expected", [c[1:] for c in EPISODE_CASES],
                         ids=[c[0] for c in EPISODE_CASES])
def test_malformed_episode_as_the_command_says(edit, expected, demo_data, tmp_path, monkeypatch,
                                               run_fsdvln):
    monkeypatch.chdir(tmp_path)
    lines = edit(episode_lines(demo_data))
    (tmp_path / "eps.jsonl").write_text("".join(json.dumps(l) + "\n" for l in lines))
    message = one_line_error(ValueError, fsdvln.load_episodes, "eps.jsonl")
    said = cxx_error(run_fsdvln("eval", "--data", "eps.jsonl", "--policy", "oracle", "--out",
                                "ev", "--quiet", cwd=tmp_path))
    assert message == said
    if expected is not None:
        assert message == expected
    assert not (tmp_path / "ev").exists()


def test_episode_lines_that_are_not_json(tmp_path, demo_data):
    first = json.dumps(episode_lines(demo_data, 1)[0])
    path = tmp_path / "eps.jsonl"
    path.write_text(first + "\n\n  \n" + '{"schema": "fsdvln.episode/1",, "x": 1}\n')
    message = one_line_error(ValueError, fsdvln.load_episodes, path)
    assert message.startswith("%s:4:31: expected valid JSON, got a syntax error" % path)
    path.write_text(first + "\n" + '{"schema": "fsdvln.episode/1", "a": 1, "a": 2}\n')
    assert one_line_error(ValueError, fsdvln.load_episodes, path) == (
        '%s:2: /a: expected each key once, got a second "a"' % path)
    path.write_text("\n" + first + "\n\n")
    assert [e.line for e in fsdvln.load_episodes(path)] == [2]


def test_malformed_trajectory_metrics_and_vocab(tmp_path, demo_run, demo_data):
    trajectory = json.loads((demo_run / "trajectory.json").read_text())
    path = tmp_path / "trajectory.json"
    for edit, expected in [
        (lambda t: t["steps"][2].update(action="hover"),
         "/steps/2/action: expected an action name (stop, forward_3, turn_left, turn_right,"
         ' ascend, descend, forward_6, forward_9) or null, got "hover"'),
        (lambda t: t["steps"][1]["pose"].pop("yaw_deg"),
         "/steps/1/pose/yaw_deg: expected a number, got nothing (the field is missing)"),
        (lambda t: t["steps"][0].update(collided=0), "/steps/0/collided: expected true or false,"
         " got 0"),
        (lambda t: t.update(steps=[]), "/steps: expected a non-empty array of step records, got"
         " an array of 0 items"),
        (lambda t: t.update(schema="fsdvln.metrics/1"),
         '/schema: expected "fsdvln.trajectory/1", got "fsdvln.metrics/1"'),
    ]:
        t = json.loads(json.dumps(trajectory))
        edit(t)
        path.write_text(json.dumps(t))
        assert one_line_error(ValueError, fsdvln.load_trajectory, path) == "%s: %s" % (path,
                                                                                        expected)

    metrics = json.loads((demo_run / "metrics.json").read_text())
    path = tmp_path / "metrics.json"
    for key, value, expected in [("success", "yes", 'expected true or false, got "yes"'),
                                 ("spl", "1", 'expected a number or null, got "1"'),
                                 ("steps", -1, "expected an integer from 0 to 1000000000, got -1")]:
        path.write_text(json.dumps(dict(metrics, **{key: value})))
        assert one_line_error(ValueError, fsdvln.load_metrics, path) == "%s: /%s: %s" % (
            path, key, expected)

    vocab = json.loads((demo_data / "vocab.json").read_text())
    path = tmp_path / "vocab.json"
    for edit, expected in [
        (lambda v: v["tokens"].__setitem__(0, "<unk>"), '/tokens/0: expected "<pad>", got "<unk>"'),
        (lambda v: v["tokens"].append(v["tokens"][7]),
         '/tokens/%d: expected a token that appears once, got "%s"' % (len(vocab["tokens"]),
                                                                       vocab["tokens"][7])),
        (lambda v: v["counts"].pop(), "/counts: expected an array as long as /tokens, got an"
         " array of %d items" % (len(vocab["tokens"]) - 1)),
    ]:
        v = json.loads(json.dumps(vocab))
        edit(v)
        path.write_text(json.dumps(v))
        assert one_line_error(ValueError, fsdvln.load_vocab, path) == "%s: %s" % (path, expected)


def test_evaluation_folder_errors(oracle_eval, tmp_path):
    copy = tmp_path / "ev"
    shutil.copytree(oracle_eval, copy)
    lines = (copy / "episodes.jsonl").read_text().splitlines()
    (copy / "episodes.jsonl").write_text("\n".join(lines[:2]) + "\n")
    assert one_line_error(ValueError, fsdvln.load_evaluation, copy) == (
        "%s: expected 3 lines (summary.json's episodes), got 2" % (copy / "episodes.jsonl"))
    broken = json.loads(lines[1])
    broken["metrics"]["ne_m"] = None
    (copy / "episodes.jsonl").write_text("\n".join([lines[0], json.dumps(broken), lines[2]]))
    assert one_line_error(ValueError, fsdvln.load_evaluation, copy) == (
        "%s:2: /metrics/ne_m: expected a number, got null" % (copy / "episodes.jsonl"))
    os.remove(copy / "timing.jsonl")
    (copy / "episodes.jsonl").write_text("\n".join(lines) + "\n")
    assert fsdvln.load_evaluation(copy).timing is None
    # A Python evaluation (fsdvln.EvalWriter) holds the same lines beside its own summary.
    summary = {"schema": "fsdvln.python_eval/1", "policy": "mine", "episodes": 3,
               "convention": "textbook"}
    (copy / "summary.json").write_text(json.dumps(summary))
    assert fsdvln.load_evaluation(copy).table["success"].all()
    (copy / "summary.json").write_text(json.dumps(dict(summary, schema="fsdvln.safety/1")))
    assert one_line_error(ValueError, fsdvln.load_evaluation, copy) == (
        '%s: /schema: expected "fsdvln.eval/1" or "fsdvln.eval_shard/1" or'
        ' "fsdvln.python_eval/1", got "fsdvln.safety/1"' % (copy / "summary.json"))


def test_generic_json_readers(oracle_eval, tmp_path):
    summary = fsdvln.load_json(oracle_eval / "summary.json", schema="fsdvln.eval/1")
    assert summary["metrics"]["episodes"] == 3 and isinstance(summary, dict)
    message = one_line_error(ValueError, fsdvln.load_json, oracle_eval / "summary.json",
                             "fsdvln.safety/1")
    assert message == '%s: /schema: expected "fsdvln.safety/1", got "fsdvln.eval/1"' % (
        oracle_eval / "summary.json")
    assert len(fsdvln.load_jsonl(oracle_eval / "timing.jsonl")) == 3
    (tmp_path / "x.jsonl").write_text('{"a": 1}\n[1, 2\n')
    assert one_line_error(ValueError, fsdvln.load_jsonl, tmp_path / "x.jsonl").startswith(
        "%s:2:" % (tmp_path / "x.jsonl"))


# --- PNG -------------------------------------------------------------------------------------

def png_bytes(image, depth, colour, filters=(0, 1, 2, 3, 4), interlace=0, chunks=()):
    """A PNG written here with a chosen filter per row (cycling through `filters`)."""
    h, w = image.shape[:2]
    pixels = image.astype(">u2" if depth == 16 else np.uint8).reshape(h, -1).view(np.uint8)
    channels = 1 if image.ndim == 2 else image.shape[2]
    bpp = channels * depth // 8
    raw = bytearray()
    prev = [0] * pixels.shape[1]
    for r in range(h):
        row = [int(x) for x in pixels[r]]
        kind = filters[r % len(filters)]
        raw.append(kind)
        for i, x in enumerate(row):
            a = row[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if kind == 0:
                pred = 0
            elif kind == 1:
                pred = a
            elif kind == 2:
                pred = b
            elif kind == 3:
                pred = (a + b) // 2
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            raw.append((x - pred) % 256)
        prev = row

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(
            ">I", zlib.crc32(kind + body))

    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, colour, 0,
                                                            0, interlace))
    for kind, body in chunks:
        out += chunk(kind, body)
    data = zlib.compress(bytes(raw), 9)
    out += chunk(b"IDAT", data[:len(data) // 2]) + chunk(b"IDAT", data[len(data) // 2:])
    return out + chunk(b"IEND", b"")


@pytest.mark.parametrize("depth", [8, 16])
@pytest.mark.parametrize("colour,channels", [(0, 1), (2, 3), (4, 2), (6, 4)])
@pytest.mark.parametrize("filters", [(0,), (1,), (2,), (3,), (4,), (0, 1, 2, 3, 4)])
@pytest.mark.parametrize("values", [None, 3])
def test_png_decoder_round_trip(depth, colour, channels, filters, values, tmp_path):
    rng = np.random.default_rng(depth * 100 + colour)
    shape = (9, 7) if channels == 1 else (9, 7, channels)
    # Few distinct values make ties in the Paeth predictor, where its order of preference shows.
    high = 2 ** depth if values is None else values
    image = rng.integers(0, high, shape).astype(np.uint16 if depth == 16 else np.uint8)
    image[0, 0] = 2 ** depth - 1  # the extremes wrap in every predictor
    image[-1, -1] = 0
    path = tmp_path / "x.png"
    path.write_bytes(png_bytes(image, depth, colour, filters,
                               chunks=[(b"tEXt", b"Comment\0ancillary, skipped")]))
    decoded = fsdvln.load_png(path)
    assert decoded.dtype == image.dtype and decoded.shape == image.shape
    np.testing.assert_array_equal(decoded, image)


def test_frames_and_depth_need_their_kind_of_png(tmp_path):
    grey16 = np.array([[0, 1000, 65535]], np.uint16)
    rgb = np.zeros((2, 3, 3), np.uint8)
    (tmp_path / "d.png").write_bytes(png_bytes(grey16, 16, 0))
    (tmp_path / "f.png").write_bytes(png_bytes(rgb, 8, 2))
    np.testing.assert_allclose(fsdvln.load_depth(tmp_path / "d.png"), [[0, 1, 65.535]])
    np.testing.assert_array_equal(fsdvln.load_depth(tmp_path / "d.png", far=100.0),
                                  np.array([[0, 1, 100]], np.float32))
    assert one_line_error(ValueError, fsdvln.load_frame, tmp_path / "d.png") == (
        "%s: expected an 8-bit RGB PNG, got 16-bit grey" % (tmp_path / "d.png"))
    assert one_line_error(ValueError, fsdvln.load_depth, tmp_path / "f.png") == (
        "%s: expected a 16-bit grey PNG (millimetres), got 8-bit RGB" % (tmp_path / "f.png"))


def test_malformed_png(tmp_path):
    image = np.arange(12, dtype=np.uint8).reshape(2, 2, 3)
    good = png_bytes(image, 8, 2)
    path = tmp_path / "x.png"
    cases = [
        (b"", "expected a PNG file, got an empty file"),
        (b"GIF89a" + good[6:], "expected a PNG file, got other bytes"),
        (good[:45], "truncated PNG: chunk IDAT at byte 33 needs"),
        (good[:33], "truncated PNG: it ends at byte 33 without an IEND chunk"),
        (good[:20] + bytes([good[20] ^ 1]) + good[21:], "corrupt PNG: chunk IHDR at byte 8 fails"
         " its CRC"),
        (png_bytes(image, 8, 2, interlace=1), "unsupported PNG: interlaced (Adam7)"),
        (png_bytes(image[:, :, 0], 8, 3, chunks=[(b"PLTE", bytes(range(36)))]),
         "unsupported PNG: 8-bit palette"),
        (png_bytes(image[:, :, 0] > 5, 1, 0), "unsupported PNG: 1-bit grey"),
        (png_bytes(image, 8, 2, filters=(7,)), "corrupt PNG: row 0 has filter type 7, expected"
         " 0 to 4"),
    ]
    for data, expected in cases:
        path.write_bytes(data)
        message = one_line_error(ValueError, fsdvln.load_png, path)
        assert message.startswith("%s: %s" % (path, expected)), message


def test_the_shipped_files_are_found():
    assert {"fsd-default", "seq2seq", "cma", "reactive", "random"} <= set(MODEL_NAMES)
    assert {"demo", "downtown", "harbor"} <= set(EXAMPLE_WORLDS)


def test_public_names():
    assert set(readers.__all__) <= set(fsdvln.__all__)
    for name in ("load_episodes", "load_trajectory", "load_world", "load_metrics", "load_model",
                 "load_evaluation", "load_run", "load_png", "load_depth", "load_loss"):
        assert callable(getattr(fsdvln, name))
