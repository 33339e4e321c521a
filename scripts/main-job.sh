#!/usr/bin/env bash
# The main job on a shipped world (README command 1 runs it after building): summarise the
# Figure 4 world, then fly its episode twice — the oracle replaying the reference, and the
# shipped trained model (models/fsd-default.safetensors) following the hand-written instruction
# with the asynchronous dual-system runtime (slow and fast systems on their own threads, flights
# at 1/100 of a real UAV's time) — and write both run dumps (frames, depth, trajectory, top-down
# map, the montage of the paper's Figure 4; the async one also events.jsonl) to
# build/runs/figure4 and build/runs/figure4_fsd.
set -euo pipefail
cd "$(dirname "$0")/.."
FSDVLN="${1:-build/tools/fsdvln}"
"$FSDVLN" world info scenarios/figure4_world.json
mkdir -p build/runs
"$FSDVLN" play scenarios/figure4.json --out build/runs/figure4 --force
LP_NUM_THREADS="${LP_NUM_THREADS:-1}" "$FSDVLN" play scenarios/figure4_fsd.json --mode async \
  --time-scale 0.01 --out build/runs/figure4_fsd --force
echo "main job: the oracle's flight beside the learned one:"
echo "  build/runs/figure4/montage.png      build/runs/figure4_fsd/montage.png"
echo "  build/runs/figure4/topdown.png      build/runs/figure4_fsd/topdown.png"
