#!/usr/bin/env bash
# The main job on a shipped world (README command 1 runs it after building): summarise the
# Figure 4 world, then fly its episode and write the run dump — frames, depth, trajectory,
# top-down map and the montage of the paper's Figure 4 — to build/runs/figure4.
set -euo pipefail
cd "$(dirname "$0")/.."
FSDVLN="${1:-build/tools/fsdvln}"
"$FSDVLN" world info scenarios/figure4_world.json
mkdir -p build/runs
"$FSDVLN" play scenarios/figure4.json --out build/runs/figure4 --force
echo "main job: open build/runs/figure4/montage.png and build/runs/figure4/topdown.png"
