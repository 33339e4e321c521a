#!/usr/bin/env python3
"""fsdvln.Env.step against the C++ episode runner, per step, with a frame of every waypoint
rendered: the issue-19 target is Env.step at no more than 10 % over the runner's cost.

Both fly the same reference actions of the same episodes in one process, interleaved repeat by
repeat (the runner through fsdvln._core.bench_runner: agent::runEpisode with a script and the
frames a run dump asks for; the Env through reset/step, the observation's frame copied into
its own array and the step record turned into a dict). Per episode and repeat, the time of the
whole episode (reset included) over its waypoints; medians over repeats, then over episodes.

    PYTHONPATH=build/python /usr/bin/python3 python/bench/env_step.py [--json]
"""

import argparse
import json
import os
import statistics
import sys
import time

import fsdvln

HERE = os.path.dirname(os.path.abspath(__file__))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", default=os.path.join(HERE, "..", "..", "bench", "episodes",
                                                  "val_unseen_24.jsonl"),
                   help="the episode file (default: bench/episodes/val_unseen_24.jsonl)")
    p.add_argument("--episodes", type=int, default=6, help="the first N episodes")
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--size", type=int, default=224, help="the square frame's size")
    p.add_argument("--json", action="store_true", help="fsdvln.bench/1 on stdout")
    a = p.parse_args(argv)
    env = fsdvln.Env(a.data, camera={"width": a.size, "height": a.size})
    n = min(a.episodes, env.episodes)
    cxx, py = [], []
    t0 = time.monotonic()
    for i in range(n):
        env.reset(options={"index": i})
        actions = [fsdvln.ACTION_NAMES.index(x) for x in env._episode["reference_actions"]]
        per_c, per_p = [], []
        for r in range(a.repeats):
            seconds, steps = fsdvln.bench_runner(a.data, i, actions, a.size, a.size, 1)
            per_c.append(seconds[0] / (steps + 1))
            s = time.perf_counter()
            env.reset(options={"index": i})
            waypoints = 1
            for x in actions:
                obs, reward, terminated, truncated, info = env.step(x)
                waypoints += 1
                if terminated or truncated:
                    break
            per_p.append((time.perf_counter() - s) / waypoints)
        cxx.append(statistics.median(per_c))
        py.append(statistics.median(per_p))
        if not a.json:
            left = (time.monotonic() - t0) / (i + 1) * (n - i - 1)
            print("\r%d/%d episodes, ETA %.0f s " % (i + 1, n, left), end="", file=sys.stderr)
    if not a.json:
        print(file=sys.stderr)
    c_ms = statistics.median(cxx) * 1e3
    p_ms = statistics.median(py) * 1e3
    ratio = statistics.median([q / c for q, c in zip(py, cxx)])
    # The episode file as the repository names it (else its absolute path): the same params
    # whatever folder the bench ran from.
    root = os.path.abspath(os.path.join(HERE, "..", ".."))
    data = os.path.abspath(a.data)
    shown = os.path.relpath(data, root) if data.startswith(root + os.sep) else data
    params = {"size": a.size, "episodes": n, "data": shown}
    results = [
        {"name": "python.runner_step_ms", "value": round(c_ms, 4), "unit": "ms",
         "repeats": a.repeats, "params": params},
        {"name": "python.env_step_ms", "value": round(p_ms, 4), "unit": "ms",
         "repeats": a.repeats, "params": params},
        {"name": "python.env_step_ratio", "value": round(ratio, 4), "unit": "x",
         "repeats": a.repeats, "params": dict(params, target=1.10)},
    ]
    if a.json:
        print(json.dumps({"schema": "fsdvln.bench/1", "build": {"python": sys.version.split()[0],
                                                               "module": fsdvln.version},
                          "results": results}, indent=1))
    else:
        for r in results:
            print("%-24s %10.4f %s" % (r["name"], r["value"], r["unit"]))
        print("Env.step is %.1f %% over the C++ runner per step (target: at most 10 %%)"
              % (100 * (ratio - 1)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
