#!/usr/bin/env python3
"""A policy in Python over an episode file: uniformly random actions (stop included), the same
random baseline idea as `fsdvln eval --policy random` but drawn by NumPy. Writes the evaluation
folder of fsdvln.EvalWriter (the `episodes.jsonl` of `fsdvln eval`), which
`fsdvln table 1 --eval random_py=OUT` puts beside the built-in rows.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/random_agent.py \\
        --data data/nav30k/val_unseen.jsonl --limit 50 --out runs/random_py
"""

import argparse
import sys
import time

import numpy as np

import fsdvln


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", required=True, help="the episode file (SPLIT.jsonl)")
    p.add_argument("--out", required=True, help="the evaluation folder to write")
    p.add_argument("--limit", type=int, default=0, help="the first N episodes (0: all)")
    p.add_argument("--seed", type=int, default=0, help="NumPy's seed; episode i uses seed + i")
    p.add_argument("--frames", action="store_true",
                   help="render a 224 x 224 frame per step (a random policy does not look)")
    p.add_argument("--force", action="store_true", help="replace an earlier folder of this kind")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    if a.limit < 0:
        p.error("--limit: expected 0 (all) or a positive number of episodes, got %d" % a.limit)
    try:
        env = fsdvln.Env(a.data, frames=a.frames)
        n = env.episodes if a.limit <= 0 else min(a.limit, env.episodes)
        t0 = time.monotonic()
        with fsdvln.EvalWriter(a.out, a.data, "python:random_agent", force=a.force,
                               extra={"seed": a.seed}) as writer:
            for i in range(n):
                rng = np.random.default_rng(a.seed + i)
                obs, info = env.reset(options={"index": i})
                done = info["step"]["done"]
                while not done:
                    obs, reward, terminated, truncated, info = env.step(env.action_space.sample(rng))
                    done = terminated or truncated
                writer.add(env)
                if not a.quiet:
                    left = (time.monotonic() - t0) / (i + 1) * (n - i - 1)
                    print("\r%d/%d episodes, ETA %.0f s " % (i + 1, n, left), end="", file=sys.stderr)
        if not a.quiet:
            print(file=sys.stderr)
        print("%s: %d episodes" % (a.out, n))
    except ValueError as error:
        print("random_agent: error: %s" % error, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
