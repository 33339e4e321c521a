"""A PyTorch twin of FSD-VLN's fast system (agent/fast, paper Sec. 3.2): SED, AED, the DiT and
ADD as torch.nn.Modules that load an fsd model file by its parameter names, and the inference
call of fast::FastInference (K deterministic DDIM passes from a given noise, clipping,
denormalisation, the threshold table). python/tests/test_twin.py checks it against the C++
(fsdvln._core.fast_sample) on the same inputs and noise; docs/python.md, "The PyTorch twin".

    import torch
    from fsd_torch import FastSystem
    fast = FastSystem.from_file("models/fsd-default.safetensors")
    normalized, vectors, actions = fast.sample(vlsf, obs["state"], previous, noise)

vlsf is VL_sf [M, dim] (fsdvln.SlowEncoder(...).encode(rgb)), state the 9 raw features of
fast::StateVector (the Env's obs["state"]), previous the executed action ids oldest first, and
noise the normalised x^K [H, 4] (torch.randn(H, 4) for a fresh sample). FastSystem.forward is
the batched training-time pass (fast::FastSystem::forward), differentiable, for training in
PyTorch.

Imports torch, NumPy and fsdvln's pure-Python readers only (PYTHONPATH=BUILD/python, or the
source tree's python/ folder).
"""

import math

import numpy as np
import torch
from torch import nn
import torch.nn.functional as F

from fsdvln import load_model

__all__ = [
    "ACTION_NAMES", "STATE_NAMES", "SED", "AED", "DiT", "ADD", "FastSystem", "alpha_bar",
    "sampling_steps", "sinusoidal_embedding", "encode_action", "decode_action",
]

# agent/fast/actions.h and state.h.
ACTION_DIM = 4  # forward_m, yaw_deg, climb_m, stop
STATE_DIM = 9
STEP_DIM = 32  # the AED's diffusion-step embedding (ActionEncoder::kStepDim)
HISTORY_INPUT = 5  # an action vector and the "there was an action" flag
ACTION_NAMES = ("stop", "forward_3", "turn_left", "turn_right", "ascend", "descend",
                "forward_6", "forward_9")
STATE_NAMES = ("forward_m", "left_m", "up_m", "sin_yaw", "cos_yaw", "altitude_m", "turns",
               "since_turn_m", "steps")
# encodeAction: [forward_m, yaw_deg, climb_m, stop] of each primitive, by id.
_ACTION_VECTORS = ((0, 0, 0, 1), (3, 0, 0, 0), (0, 30, 0, 0), (0, -30, 0, 0), (0, 0, 3, 0),
                   (0, 0, -3, 0), (6, 0, 0, 0), (9, 0, 0, 0))
# The threshold table (decodeAction).
STOP_THRESHOLD = 0.5
FORWARD6_THRESHOLD, FORWARD9_THRESHOLD = 4.5, 7.5
FORWARD_UNIT_M, YAW_UNIT_DEG, CLIMB_UNIT_M = 3.0, 30.0, 3.0


def encode_action(action_id):
    """The physical action vector [forward_m, yaw_deg, climb_m, stop] of a primitive."""
    return _ACTION_VECTORS[action_id]


def decode_action(v):
    """The primitive (an id 0-7) a physical action vector maps to through the threshold table:
    stop >= 0.5 is stop; otherwise the largest of max(forward, 0) / 3, |yaw| / 30, |climb| / 3
    (ties in that order) picks forward_3/6/9 (by 4.5 and 7.5 m), a turn or a climb."""
    forward, yaw, climb, stop = (float(x) for x in v)
    if stop >= STOP_THRESHOLD:
        return 0
    f, y, c = max(forward, 0.0) / FORWARD_UNIT_M, abs(yaw) / YAW_UNIT_DEG, abs(climb) / CLIMB_UNIT_M
    if f >= y and f >= c:
        if forward < FORWARD6_THRESHOLD:
            return 1
        return 6 if forward < FORWARD9_THRESHOLD else 7
    if y >= c:
        return 2 if yaw > 0 else 3
    return 4 if climb > 0 else 5


# --- the diffusion schedule (agent/fast/diffusion.cpp) -----------------------------------------

def _cosine_f(t):
    c = math.cos(math.pi / 2 * (t + 0.008) / 1.008)
    return c * c


def alpha_bar(k, train_steps):
    """Cumulative alpha of the cosine schedule at step k; exactly 0 at the last step."""
    if k == train_steps - 1:
        return 0.0
    return min(max(_cosine_f((k + 1) / train_steps) / _cosine_f(0.0), 0.0), 1.0)


def sampling_steps(train_steps, sample_steps):
    """The steps DDIM visits, noisiest first: floor((K - i) T / K) - 1."""
    return [(sample_steps - i) * train_steps // sample_steps - 1 for i in range(sample_steps)]


def sinusoidal_embedding(steps, dim, max_period=10000.0, dtype=torch.float32):
    """[cos(t f_i), sin(t f_i)], f_i = max_period^(-i / half), per step: [len(steps), dim].
    Computed in float64 and rounded once, as nn::sinusoidalEmbedding does."""
    half = dim // 2
    t = torch.as_tensor(steps, dtype=torch.float64).reshape(-1, 1)
    f = torch.exp(-math.log(max_period) * torch.arange(half, dtype=torch.float64) / half)
    return torch.cat([torch.cos(t * f), torch.sin(t * f)], dim=1).to(dtype)


# --- the modules ------------------------------------------------------------------------------

class Mlp3(nn.Module):
    """fc1 -> SiLU -> fc2 (agent/fast/encoders.h)."""

    def __init__(self, inp, hidden, out):
        super().__init__()
        self.fc1 = nn.Linear(inp, hidden)
        self.fc2 = nn.Linear(hidden, out)

    def forward(self, x):
        return self.fc2(F.silu(self.fc1(x)))


class PositionEmbedding(nn.Module):
    """Learned positions, weight [length, dim] (nn::PositionEmbedding)."""

    def __init__(self, length, dim):
        super().__init__()
        self.weight = nn.Parameter(torch.zeros(length, dim))


class SED(Mlp3):
    """The state encoder: normalised state [..., 9] -> the state token [..., dim]."""

    def __init__(self, dim):
        super().__init__(STATE_DIM, dim, dim)


class ADD(Mlp3):
    """The action decoder: the DiT's chunk outputs [..., dim] -> clean normalised actions."""

    def __init__(self, dim):
        super().__init__(dim, dim, ACTION_DIM)


class AED(nn.Module):
    """The action encoder. Chunk: [noisy action, sinusoidal step embedding (32)] -> MLP "action"
    -> + chunk_pos[h]. History: [normalised action, 1] (zeros before the first action) -> MLP
    "history" -> + history_pos[slot], slot 0 the most recent."""

    def __init__(self, dim, history, horizon):
        super().__init__()
        self.action = Mlp3(ACTION_DIM + STEP_DIM, dim, dim)
        self.history = Mlp3(HISTORY_INPUT, dim, dim)
        self.chunk_pos = PositionEmbedding(horizon, dim)
        self.history_pos = PositionEmbedding(history, dim)

    def step_terms(self, steps):
        """The step embedding's part of the first layer, with its bias: [B, dim]. The C++
        computes it once per pass at construction ("stepTerms") and adds it to W[:, :4] x, so
        the twin sums in the same two parts."""
        w = self.action.fc1.weight
        emb = sinusoidal_embedding(steps, STEP_DIM, dtype=w.dtype).to(w.device)
        return emb @ w[:, ACTION_DIM:].T + self.action.fc1.bias

    def forward_chunk(self, noisy, steps):
        """noisy [B, H, 4], steps B values -> [B, H, dim]."""
        w = self.action.fc1.weight
        hidden = noisy @ w[:, :ACTION_DIM].T + self.step_terms(steps)[:, None, :]
        h = noisy.shape[1]
        return self.action.fc2(F.silu(hidden)) + self.chunk_pos.weight[:h]

    def forward_history(self, history):
        """history [B, N, 5] -> [B, N, dim]."""
        return self.history(history) + self.history_pos.weight[:history.shape[1]]


class Attention(nn.Module):
    """Multi-head attention with separate q, k, v, o projections (nn::MultiHeadAttention):
    heads split the features in order (head h: features h dh .. (h + 1) dh), scores scaled by
    1 / sqrt(dh), softmax over the keys."""

    def __init__(self, dim, heads, context_dim=None):
        super().__init__()
        self.heads = heads
        kv = context_dim or dim
        self.q = nn.Linear(dim, dim)
        self.k = nn.Linear(kv, dim)
        self.v = nn.Linear(kv, dim)
        self.o = nn.Linear(dim, dim)

    def forward(self, x, context=None):
        src = x if context is None else context
        b, n, d = x.shape
        m, dh = src.shape[1], d // self.heads
        q = self.q(x).reshape(b, n, self.heads, dh).transpose(1, 2)
        k = self.k(src).reshape(b, m, self.heads, dh).transpose(1, 2)
        v = self.v(src).reshape(b, m, self.heads, dh).transpose(1, 2)
        scores = (q @ k.transpose(-1, -2)) * (1.0 / math.sqrt(dh))
        out = torch.softmax(scores, dim=-1) @ v
        return self.o(out.transpose(1, 2).reshape(b, n, d))


class MLP(nn.Module):
    """fc1 -> GELU (the tanh form) -> fc2, the DiT blocks' MLP (nn::Mlp)."""

    def __init__(self, dim, hidden):
        super().__init__()
        self.fc1 = nn.Linear(dim, hidden)
        self.fc2 = nn.Linear(hidden, dim)

    def forward(self, x):
        return self.fc2(F.gelu(self.fc1(x), approximate="tanh"))


def _norm(x):
    # No affine parameters, eps 1e-6, the biased variance: DiT's LayerNorm.
    return F.layer_norm(x, (x.shape[-1],), eps=1e-6)


def _modulate(x, shift, scale):
    return x * (1 + scale[:, None, :]) + shift[:, None, :]


class DiTBlock(nn.Module):
    """adaLN-Zero DiT block: (shift, scale, gate) x 2 = adaLN_modulation(cond) (SiLU, Linear);
    x + gate1 attn(modulate(norm(x))), then + gate2 mlp(modulate(norm(x))). A cross block's
    attention takes its keys and values from the context (VL_sf)."""

    def __init__(self, dim, heads, mlp_hidden, context_dim, cross):
        super().__init__()
        self.cross = cross
        self.attn = Attention(dim, heads, context_dim if cross else None)
        self.mlp = MLP(dim, mlp_hidden)
        self.adaLN_modulation = nn.Sequential(nn.SiLU(), nn.Linear(dim, 6 * dim))

    def forward(self, x, cond, context):
        sh1, sc1, g1, sh2, sc2, g2 = self.adaLN_modulation(cond).chunk(6, dim=-1)
        a = _modulate(_norm(x), sh1, sc1)
        x = x + g1[:, None, :] * self.attn(a, context if self.cross else None)
        return x + g2[:, None, :] * self.mlp(_modulate(_norm(x), sh2, sc2))


class TimestepEmbedder(nn.Module):
    """t -> sinusoidal(freq_dim) -> mlp (Linear, SiLU, Linear)."""

    def __init__(self, dim, freq_dim):
        super().__init__()
        self.freq_dim = freq_dim
        self.mlp = nn.Sequential(nn.Linear(freq_dim, dim), nn.SiLU(), nn.Linear(dim, dim))

    def forward(self, steps):
        w = self.mlp[0].weight
        return self.mlp(sinusoidal_embedding(steps, self.freq_dim, dtype=w.dtype).to(w.device))


class FinalLayer(nn.Module):
    """(shift, scale) = adaLN_modulation(cond); linear(modulate(norm(x)))."""

    def __init__(self, dim, out_dim):
        super().__init__()
        self.adaLN_modulation = nn.Sequential(nn.SiLU(), nn.Linear(dim, 2 * dim))
        self.linear = nn.Linear(dim, out_dim)

    def forward(self, x, cond):
        shift, scale = self.adaLN_modulation(cond).chunk(2, dim=-1)
        return self.linear(_modulate(_norm(x), shift, scale))


class DiT(nn.Module):
    """The DiT of the fast system: blocks alternate cross-attention to VL_sf (even blocks) and
    self-attention over [state, history, chunk], all conditioned on the diffusion step; the
    final layer maps to the latent d_f (= dim) that ADD decodes."""

    def __init__(self, dim, heads, blocks, mlp_hidden, context_dim, freq_dim):
        super().__init__()
        self.t_embedder = TimestepEmbedder(dim, freq_dim)
        self.blocks = nn.ModuleList(
            [DiTBlock(dim, heads, mlp_hidden, context_dim, b % 2 == 0) for b in range(blocks)])
        self.final_layer = FinalLayer(dim, dim)

    def forward(self, x, steps, context):
        cond = self.t_embedder(steps)
        for block in self.blocks:
            x = block(x, cond, context)
        return self.final_layer(x, cond)


class FastSystem(nn.Module):
    """The fast system: sed, aed, dit, add, named as the C++ names them (fast::FastSystem::
    addParams, under "fast." in an agent model file), with the model's configuration and
    normalisation statistics.

    from_file(path) builds one from an fsd model file; sample(...) is one inference call of
    fast::FastInference; forward(...) is the batched training pass."""

    PREFIX = "fast."

    def __init__(self, config, context_dim, normalization):
        super().__init__()
        c = self.config = dict(config)
        self.dim, self.history, self.horizon = c["dim"], c["history"], c["horizon"]
        self.train_steps = c["diffusion"]["train_steps"]
        self.sample_steps = c["diffusion"]["sample_steps"]
        self.context_dim = context_dim
        self.sed = SED(self.dim)
        self.aed = AED(self.dim, self.history, self.horizon)
        self.dit = DiT(self.dim, c["heads"], c["blocks"], c["mlp_hidden"], context_dim,
                       c["freq_dim"])
        self.add = ADD(self.dim)
        self.normalization = normalization
        self._stats = {}
        for part, dims in (("action", ACTION_DIM), ("state", STATE_DIM)):
            n = normalization[part]
            stats = {k: np.asarray(n[k], dtype=np.float64) for k in ("mean", "std", "low", "high")}
            if any(v.shape != (dims,) for v in stats.values()):
                raise ValueError("normalization/%s: expected %d dimensions" % (part, dims))
            self._stats[part] = stats

    @classmethod
    def from_file(cls, path, dtype=torch.float32, device="cpu"):
        """The fast system of an fsd model file (metadata config "fast", the slow system's dim
        as the context width, the normalisation), its weights by name: every "fast.*" tensor
        loaded, strictly (a missing or extra name, or a wrong shape, raises)."""
        model = load_model(path)
        if model.config is None or "fast" not in model.config or model.normalization is None:
            raise ValueError("%s: not an fsd agent model (no fast config or normalization)" % path)
        net = cls(model.config["fast"], model.config["slow"]["dim"], model.normalization)
        state = {name[len(cls.PREFIX):]: torch.from_numpy(np.array(t, dtype=np.float32))
                 for name, t in model.tensors.items() if name.startswith(cls.PREFIX)}
        net.load_state_dict(state, strict=True)
        return net.to(dtype=dtype, device=device).eval()

    @property
    def _dtype(self):
        return self.sed.fc1.weight.dtype

    @property
    def _device(self):
        return self.sed.fc1.weight.device

    # -- normalisation (fast::Normalizer): clip to [low, high], then (x - mean) / std, in float64
    # and rounded once, as the C++ does.

    def normalize_state(self, state):
        s = self._stats["state"]
        x = np.asarray(state, dtype=np.float64)
        if x.shape != (STATE_DIM,):
            raise ValueError("state: expected %d features (%s)" % (STATE_DIM,
                                                                   ", ".join(STATE_NAMES)))
        return (np.clip(x, s["low"], s["high"]) - s["mean"]) / s["std"]

    def normalize_action(self, vector):
        s = self._stats["action"]
        return (np.clip(np.asarray(vector, dtype=np.float64), s["low"], s["high"]) -
                s["mean"]) / s["std"]

    def denormalize_action(self, z):
        """Normalised [..., 4] -> physical units, float64: clip(z std + mean, low, high)."""
        s = self._stats["action"]
        return np.clip(np.asarray(z, dtype=np.float64) * s["std"] + s["mean"], s["low"], s["high"])

    def clip_range(self):
        """The clean prediction's range in normalised units (low, high), [4] each."""
        s = self._stats["action"]
        return (s["low"] - s["mean"]) / s["std"], (s["high"] - s["mean"]) / s["std"]

    def history_inputs(self, previous):
        """The AED's history input [N, 5] (fast::historyInputs): the last N of `previous`
        (oldest first), the most recent in slot 0, each [normalised vector, 1]; zeros before
        the first action."""
        out = np.zeros((self.history, HISTORY_INPUT), dtype=np.float64)
        for slot, a in enumerate(reversed(list(previous)[-self.history:])):
            a = int(a)
            if not 0 <= a < len(ACTION_NAMES):
                raise ValueError("previous: action id %d outside 0-7" % a)
            out[slot, :ACTION_DIM] = self.normalize_action(encode_action(a))
            out[slot, ACTION_DIM] = 1.0
        return out

    # -- the network

    def forward(self, states, history, noisy, steps, context):
        """The predicted clean chunk [B, H, 4] (fast::FastSystem::forward): states [B, 9] and
        history [B, N, 5] normalised, noisy [B, H, 4] the noised normalised chunk, steps the B
        diffusion steps, context VL_sf [B, M, context_dim]. The sequence is [state token, N
        history tokens, H chunk tokens]."""
        s = self.sed(states)[:, None, :]
        tokens = torch.cat([s, self.aed.forward_history(history),
                            self.aed.forward_chunk(noisy, steps)], dim=1)
        out = self.dit(tokens, steps, context)
        return self.add(out[:, 1 + self.history:])

    @torch.no_grad()
    def sample(self, vlsf, state, previous, noise, sample_steps=None):
        """One inference call (fast::FastInference::sample on a given noise): K DDIM passes
        (eta = 0) from x^K = noise [H, 4] (normalised), each clean prediction clipped to the
        data's range; the last pass's prediction is the chunk. vlsf [M, context_dim]; state
        the 9 raw features; previous the executed action ids, oldest first. Returns
        (normalized [H, 4] tensor, vectors [H, 4] float64 tensor in physical units, actions:
        a list of H ids)."""
        dtype, device = self._dtype, self._device
        vl = torch.as_tensor(vlsf, dtype=dtype, device=device)
        if vl.dim() != 2 or vl.shape[1] != self.context_dim:
            raise ValueError("vlsf: expected [M, %d]" % self.context_dim)
        x = torch.as_tensor(noise, dtype=dtype, device=device).clone()
        if tuple(x.shape) != (self.horizon, ACTION_DIM):
            raise ValueError("noise: expected [%d, %d]" % (self.horizon, ACTION_DIM))
        K = sample_steps or self.sample_steps
        steps = sampling_steps(self.train_steps, K)
        alphas = [alpha_bar(k, self.train_steps) for k in steps]
        s = torch.as_tensor(self.normalize_state(state), device=device).to(dtype)[None]
        h = torch.as_tensor(self.history_inputs(previous), device=device).to(dtype)[None]
        lo, hi = (torch.as_tensor(v, device=device).to(dtype) for v in self.clip_range())
        x0 = None
        for i, k in enumerate(steps):
            x0 = self.forward(s, h, x[None], [float(k)], vl[None])[0]
            x0 = torch.minimum(torch.maximum(x0, lo), hi)
            if i + 1 < len(steps):
                x = _ddim_step(x, x0, alphas[i], alphas[i + 1])
        vectors = self.denormalize_action(x0.detach().cpu().double().numpy())
        return x0, torch.from_numpy(vectors), [decode_action(v) for v in vectors]


def _ddim_step(x, x0, a_from, a_to):
    # In float64 and rounded once, as fast::ddimStep.
    sf, nf = math.sqrt(a_from), math.sqrt(max(1 - a_from, 1e-12))
    st, nt = math.sqrt(a_to), math.sqrt(1 - a_to)
    xd, x0d = x.double(), x0.double()
    eps = (xd - sf * x0d) / nf
    return (st * x0d + nt * eps).to(x.dtype)


def _main(argv=None):
    import argparse
    import os
    import sys

    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser(
        description="Load an fsd model file into the PyTorch twin and sample one chunk from "
                    "random VL_sf and noise (a smoke test; the module is meant to be imported).")
    p.add_argument("model", nargs="?",
                   default=os.path.join(here, "..", "..", "models", "fsd-default.safetensors"),
                   help="an fsd model file (default: models/fsd-default.safetensors)")
    a = p.parse_args(argv)
    try:
        fast = FastSystem.from_file(a.model)
    except (ValueError, OSError) as error:
        print("fsd_torch: error: %s" % error, file=sys.stderr)
        return 1
    g = torch.Generator().manual_seed(0)
    vl = torch.randn(8, fast.context_dim, generator=g)
    noise = torch.randn(fast.horizon, ACTION_DIM, generator=g)
    normalized, vectors, actions = fast.sample(vl, [20, 1, 2, 0, 1, 22, 1, 15, 6], [1, 1, 2],
                                               noise)
    print("normalized", normalized.numpy())
    print("vectors", vectors.numpy())
    print("actions", [ACTION_NAMES[a] for a in actions])
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(_main())
