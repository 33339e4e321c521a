#!/usr/bin/env python3
"""A learned policy in PyTorch over an episode file: the C++ slow system of an fsd model file
(fsdvln.SlowEncoder: VL_sf of each frame) and its fast system as the PyTorch twin
(fsd_torch.FastSystem, loaded from the same file by parameter names). Writes the evaluation
folder of fsdvln.EvalWriter (the `episodes.jsonl` of `fsdvln eval`), which
`fsdvln table 1 --eval fsd_torch=OUT` puts beside the built-in rows.

With --noise fsdvln (the default) each call starts from the noise the C++ agent draws for it
(fsdvln.fast_noise with the evaluation's seeds), so the flights are those of
`fsdvln eval --policy fsd` (lockstep) up to float rounding; --noise torch draws it from
torch.Generator(seed + episode) instead.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/torch_policy.py \\
        --data data/nav30k/val_unseen.jsonl --model models/fsd-default.safetensors \\
        --limit 50 --out runs/fsd_torch
"""

import argparse
import os
import sys
import time

import torch

import fsdvln

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fsd_torch import FastSystem  # noqa: E402


def fly(env, encoder, fast, model, index, seed, noise_source, generator):
    """One episode, as the fsd policy flies it: at each waypoint where no chunk is left, VL_sf
    of the waypoint's frame, then one chunk of H actions executed one per waypoint."""
    obs, info = env.reset(options={"index": index})
    encoder.reset(info["instruction"])
    episode_seed = fsdvln.mix_seed(seed, index)
    chunk = []
    done = info["step"]["done"]
    while not done:
        if not chunk:
            step = info["step"]["step"]
            vlsf = torch.from_numpy(encoder.encode(obs["rgb"]))
            if noise_source == "fsdvln":
                noise = torch.from_numpy(fsdvln.fast_noise(model, fsdvln.mix_seed(episode_seed, step)))
            else:
                noise = torch.randn(fast.horizon, 4, generator=generator)
            with torch.no_grad():
                _, _, actions = fast.sample(vlsf, obs["state"], info["actions"], noise)
            chunk = list(actions)
        obs, reward, terminated, truncated, info = env.step(chunk.pop(0))
        done = terminated or truncated


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", required=True, help="the episode file (SPLIT.jsonl)")
    p.add_argument("--model", required=True, help="an fsd model file (.safetensors)")
    p.add_argument("--out", required=True, help="the evaluation folder to write")
    p.add_argument("--limit", type=int, default=0, help="the first N episodes (0: all)")
    p.add_argument("--seed", type=int, default=0, help="the evaluation's seed (fsdvln eval --seed)")
    p.add_argument("--noise", choices=("fsdvln", "torch"), default="fsdvln")
    p.add_argument("--metrics", default="textbook", help="the metric convention")
    p.add_argument("--force", action="store_true", help="replace an earlier folder of this kind")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    if a.limit < 0:
        p.error("--limit: expected 0 (all) or a positive number of episodes, got %d" % a.limit)
    torch.set_num_threads(1)
    try:
        encoder = fsdvln.SlowEncoder(a.model)
        fast = FastSystem.from_file(a.model)
        env = fsdvln.Env(a.data, camera=encoder.camera, metrics=a.metrics)
        n = env.episodes if a.limit <= 0 else min(a.limit, env.episodes)
        t0 = time.monotonic()
        extra = {"model": os.path.abspath(a.model), "seed": a.seed, "noise": a.noise}
        with fsdvln.EvalWriter(a.out, a.data, "python:torch_policy", force=a.force,
                               extra=extra) as writer:
            for i in range(n):
                generator = torch.Generator().manual_seed(a.seed + i)
                fly(env, encoder, fast, a.model, i, a.seed, a.noise, generator)
                writer.add(env)
                if not a.quiet:
                    left = (time.monotonic() - t0) / (i + 1) * (n - i - 1)
                    print("\r%d/%d episodes, ETA %.0f s " % (i + 1, n, left), end="", file=sys.stderr)
        if not a.quiet:
            print(file=sys.stderr)
        print("%s: %d episodes in %.1f s" % (a.out, n, time.monotonic() - t0))
    except ValueError as error:
        print("torch_policy: error: %s" % error, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
