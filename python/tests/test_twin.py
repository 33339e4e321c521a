"""The PyTorch twin of the fast system (python/examples/fsd_torch.py) against the C++
(fsdvln._core.fast_sample, fast::FastInference on an explicit noise): the same inputs and the
same initial noise x^K give the same chunk.

The criterion, per call: the L2-relative error of the normalised chunk,
||twin - C++||_2 / ||C++||_2 <= 1e-4, and the same actions. Not an element-wise relative
error: the C++ computes in float32 and is itself only accurate to about 1e-5 to 7e-5 absolute
(measured against the same DDIM loop over fast::FastSystem<double>, which the float64 twin
matches to 1e-13), so a component near 0 (|b| ~ 1e-3) can show an element-wise relative
difference of 1e-3 between any two correct float32 implementations. Measured over 1000 random
calls per model (docs/python.md, "The PyTorch twin"): L2-relative at most 8.3e-5 (float32
twin) and 2.6e-5 (float64 twin), 99th percentile below 1e-5.
"""

import math
import pathlib
import sys

import numpy as np
import pytest

import fsdvln

torch = pytest.importorskip("torch", reason="the PyTorch twin needs torch (python3-torch)")
_core = pytest.importorskip(
    "fsdvln._core", reason="needs the compiled module fsdvln._core: build the target "
    "fsdvln_python (-DFSDVLN_PYTHON=ON) and put BUILD/python on PYTHONPATH")

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "examples"))
import fsd_torch  # noqa: E402

TOLERANCE = 1e-4
MODELS = {"fsd-default": 1, "fsd-h2": 2, "fsd-h4": 4}  # name -> horizon H


def l2_relative(a, b):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-12))


@pytest.fixture(scope="module")
def models_dir(source_dir):
    return source_dir / "models"


_twins = {}


def twin(path, dtype):
    key = (str(path), dtype)
    if key not in _twins:
        _twins[key] = fsd_torch.FastSystem.from_file(str(path), dtype=dtype)
    return _twins[key]


def random_state(rng):
    """State features in the data set's ranges (agent/fast/state.h), yaw consistent."""
    yaw = rng.uniform(-math.pi, math.pi)
    return [rng.uniform(-40, 160), rng.uniform(-80, 80), rng.uniform(-15, 25), math.sin(yaw),
            math.cos(yaw), rng.uniform(2, 45), float(rng.integers(0, 6)), rng.uniform(0, 80),
            float(rng.integers(0, 45))]


def random_cases(rng, horizon, count, dim=64):
    """(vlsf, state, previous, noise): VL_sf random normal (8 tokens as the slow system gives,
    and 1 or 17), previous actions of every length 0-12 (more than the N = 4 the AED sees), and
    noise sometimes scaled up so that predictions reach the clip range."""
    cases = []
    for i in range(count):
        m = (8, 1, 17)[i % 3]
        vlsf = rng.standard_normal((m, dim)).astype(np.float32)
        previous = [int(a) for a in rng.integers(0, 8, size=i % 13)]
        noise = rng.standard_normal((horizon, 4)) * (3.0 if i % 5 == 4 else 1.0)
        cases.append((vlsf, random_state(rng), previous, noise.astype(np.float32)))
    return cases


def check_case(path, net, case):
    vlsf, state, previous, noise = case
    ref = _core.fast_sample(str(path), vlsf, state, previous, noise)
    normalized, vectors, actions = net.sample(torch.from_numpy(vlsf), state, previous,
                                              torch.from_numpy(noise))
    b = ref["normalized"]
    assert normalized.shape == b.shape == (net.horizon, 4)
    err = l2_relative(normalized.double().numpy(), b)
    assert err <= TOLERANCE, "L2-relative error %.3g > %g (previous %s, %d VL_sf tokens)" % (
        err, TOLERANCE, previous, len(vlsf))
    assert actions == ref["actions"]
    # Physical units: |dz_i| <= ||dz|| <= 1e-4 ||b||, times the dimension's std (the clip of
    # the denormalisation only shrinks a difference).
    std = np.asarray(net.normalization["action"]["std"])
    bound = std * TOLERANCE * np.linalg.norm(b) + 1e-12
    assert np.all(np.abs(vectors.numpy() - ref["vectors"]) <= bound)
    return err


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64], ids=["float32", "float64"])
@pytest.mark.parametrize("name", list(MODELS))
def test_twin_gives_the_cpp_chunk_on_the_same_noise(models_dir, name, dtype):
    path = models_dir / (name + ".safetensors")
    net = twin(path, dtype)
    assert net.horizon == MODELS[name]
    rng = np.random.default_rng(20 + MODELS[name])
    errors = [check_case(path, net, c) for c in random_cases(rng, net.horizon, 40)]
    print("%s %s: max L2-relative %.3g over %d calls" % (name, dtype, max(errors), len(errors)))


@pytest.mark.parametrize("name", list(MODELS))
def test_twin_on_the_slow_systems_vlsf(models_dir, name):
    # VL_sf as the C++ slow system makes it (a random frame and a flat one), not random normal.
    path = models_dir / (name + ".safetensors")
    encoder = _core.SlowEncoder(str(path))
    encoder.reset("fly forward to the tall glass tower, then turn left and stop")
    rng = np.random.default_rng(3)
    frames = [(rng.random((encoder.size, encoder.size, 3)) * 255).astype(np.uint8),
              np.full((encoder.size, encoder.size, 3), 128, dtype=np.uint8)]
    net = twin(path, torch.float32)
    for frame in frames:
        vlsf = encoder.encode(frame)
        for _, state, previous, noise in random_cases(rng, net.horizon, 6):
            check_case(path, net, (vlsf, state, previous, noise))


def test_twin_loads_every_fast_tensor_by_name(models_dir):
    path = models_dir / "fsd-default.safetensors"
    model = fsdvln.load_model(str(path))
    net = twin(path, torch.float32)
    names = {n[len("fast."):] for n in model.tensors if n.startswith("fast.")}
    assert set(net.state_dict()) == names
    for name, value in net.state_dict().items():
        assert np.array_equal(value.numpy(), model.tensors["fast." + name])
    # Strict: a missing tensor is an error, not a silently random weight.
    state = {n: torch.from_numpy(model.tensors["fast." + n].copy()) for n in names}
    state.pop("dit.blocks.1.attn.q.weight")
    fresh = fsd_torch.FastSystem(model.config["fast"], model.config["slow"]["dim"],
                                 model.normalization)
    with pytest.raises(RuntimeError, match="dit.blocks.1.attn.q.weight"):
        fresh.load_state_dict(state, strict=True)


def test_the_twins_schedule_and_threshold_table():
    assert fsd_torch.sampling_steps(1000, 4) == [999, 749, 499, 249]
    assert fsd_torch.sampling_steps(1000, 1) == [999]
    assert fsd_torch.alpha_bar(999, 1000) == 0.0
    assert 0.99 < fsd_torch.alpha_bar(0, 1000) <= 1.0
    # Every primitive's vector decodes to itself (docs/internals/agent.md, "Action vectors").
    for a in range(8):
        assert fsd_torch.decode_action(fsd_torch.encode_action(a)) == a
    assert fsd_torch.decode_action([4.4, 0, 0, 0]) == 1
    assert fsd_torch.decode_action([4.5, 0, 0, 0]) == 6
    assert fsd_torch.decode_action([3, 30, 0, 0.49]) == 1  # a tie goes to forward
    assert fsd_torch.decode_action([0, -10, 0.9, 0]) == 3


def test_fast_sample_refuses_bad_inputs_with_one_line(models_dir):
    path = str(models_dir / "fsd-h2.safetensors")
    good = dict(vlsf=np.zeros((8, 64), np.float32), state=[0.0] * 9, previous=[1, 2],
                noise=np.zeros((2, 4), np.float32))
    assert _core.fast_sample(path, **good)["actions"] != []
    bad = [
        (dict(vlsf=np.zeros((8, 63), np.float32)),
         "vlsf: expected a float32 array of shape (M, 64)"),
        (dict(vlsf=np.zeros((8, 64))), "got float64 array"),
        (dict(vlsf=np.zeros((0, 64), np.float32)), "vlsf"),
        (dict(state=[0.0] * 8), "state: expected a sequence of 9 numbers"),
        (dict(state=[0.0] * 8 + [float("nan")]), "state[8] (steps): expected a finite number"),
        (dict(previous=[1, 8]), "previous[1]: expected an action id 0-7"),
        (dict(previous=[1.0]), "previous[0]"),
        (dict(noise=np.zeros((1, 4), np.float32)),
         "noise: expected a float32 array of shape (2, 4)"),
        (dict(noise=np.zeros((4, 2), np.float32)), "noise"),
    ]
    for change, message in bad:
        args = dict(good, **change)
        with pytest.raises(ValueError) as e:
            _core.fast_sample(path, **args)
        assert message in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ValueError, match="cannot open"):
        _core.fast_sample(str(models_dir / "no-such.safetensors"), **good)
    with pytest.raises(ValueError, match="agent_model"):
        _core.fast_sample(str(models_dir / "seq2seq.safetensors"), **good)


def test_seeds_are_any_integer_in_range_and_refused_in_one_line_otherwise(models_dir):
    path = str(models_dir / "fsd-default.safetensors")
    assert _core.mix_seed(np.uint64(2**64 - 1), 3) == _core.mix_seed(2**64 - 1, np.int8(3))
    assert _core.mix_seed(0, 1) != _core.mix_seed(1, 0)
    a = _core.fast_noise(path, np.int64(7))
    assert a.shape == (1, 4) and a.dtype == np.float32
    assert np.array_equal(a, _core.fast_noise(path, 7))
    for call, name in [(lambda: _core.mix_seed(2**64, 0), "mix_seed: seed"),
                       (lambda: _core.mix_seed(0, -1), "mix_seed: index"),
                       (lambda: _core.mix_seed(1.5, 0), "mix_seed: seed"),
                       (lambda: _core.fast_noise(path, -1), "fast_noise: seed"),
                       (lambda: _core.fast_noise(path, True), "fast_noise: seed")]:
        with pytest.raises(ValueError) as e:
            call()
        assert str(e.value).startswith(name + ": expected an integer from 0 to 2^64 - 1, got ")
        assert "\n" not in str(e.value)
