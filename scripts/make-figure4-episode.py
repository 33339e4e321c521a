#!/usr/bin/env python3
"""Writes scenarios/figure4.jsonl, the episode of the Figure 4 story, from a `fsdvln sim run`
of its reference actions in scenarios/figure4_world.json (so the reference path is the
simulator's own). Usage: scripts/make-figure4-episode.py [path/to/fsdvln]"""
import json, subprocess, sys, os

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
fsdvln = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "build", "tools", "fsdvln")
actions = (["ascend"] * 5 + ["forward_9"] * 13 + ["forward_3"] + ["turn_left"] * 3 +
           ["forward_9"] * 6 + ["turn_right"] + ["forward_9"] * 3 + ["forward_6", "stop"])
clauses = [
    ("Climb to about 15 metres", 0, 4),
    ("and fly straight ahead along the street, past the red cylindrical tower on your right.", 5, 18),
    ("Turn left at the two grey buildings with many black windows", 19, 21),
    ("and follow the street west.", 22, 27),
    ("Adjust slightly to the right", 28, 28),
    ("and stop in front of the grey pagoda-shaped building with louvered windows.", 29, 33),
]
start = [0.0, -90.0, 1.0, 90.0]
out = subprocess.run([fsdvln, "sim", "run", "--world", os.path.join(root, "scenarios", "figure4_world.json"),
                      "--start", ",".join(map(str, start)), "--actions", ",".join(actions)],
                     capture_output=True, text=True, check=True).stdout.strip().split("\n")
records = [json.loads(l) for l in out[:-1]]
assert records[-1]["reason"] == "stop", records[-1]
path = [r["pose"]["position"] + [r["pose"]["yaw_deg"]] for r in records if r["action"] != "stop"]
episode = {
    "schema": "fsdvln.episode/1",
    "episode_id": "figure4",
    "world": "figure4_world.json",
    "split": "demo",
    "instruction": " ".join(c[0] for c in clauses),
    "start": {"position": start[:3], "yaw_deg": start[3]},
    "goal": {"position": [-88.0, 48.0, 16.0], "radius_m": 20},
    "reference_path": path,
    "reference_actions": actions,
    "landmarks": ["red_tower", "grey_west", "grey_east", "pagoda"],
    "clauses": [{"text": t, "actions": [a, b]} for t, a, b in clauses],
    "max_steps": 100,
}
with open(os.path.join(root, "scenarios", "figure4.jsonl"), "w") as f:
    f.write(json.dumps(episode) + "\n")
print("wrote scenarios/figure4.jsonl:", len(actions), "actions")
