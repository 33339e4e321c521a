#!/usr/bin/env bash
# The learning-rate sweep behind configs/baselines/*.json (docs/internals/baselines.md): for one
# baseline, three short runs (the first 4,000 train episodes, STEPS steps, peak lr 0.0007, 0.002,
# 0.005, warm-up 100), each flown on the first 300 val_seen episodes; the lr of the highest SR
# goes into the full run's config.
# Usage: scripts/baseline-sweep.sh FSDVLN DATASET_DIR OUT_DIR POLICY STEPS
#   (the measured sweeps: seq2seq 1500, cma 1500, reactive 3000 steps; ~5 minutes a run on a core)
set -euo pipefail
B="$1"; D="$2"; OUT="$3"; m="$4"; steps="$5"
mkdir -p "$OUT"
cd "$OUT"
for lr in 0.0007 0.002 0.005; do
  d=${m}_$lr
  cat > $d.json <<J
{"schema": "fsdvln.train_config/1", "preset": "default", "episodes": 4000, "baseline": {"policy": "$m"},
 "stage1": {"steps": $steps, "lr": $lr, "warmup": 100}, "log_every": 50, "checkpoint_every": 1000}
J
  [ -f $d/model.safetensors ] || LP_NUM_THREADS=1 "$B" train --data "$D" --out $d --config $d.json --threads 1 --quiet
  [ -f ev_$d/summary.json ] || LP_NUM_THREADS=1 "$B" eval --data "$D/val_seen.jsonl" --policy $m \
      --model $d/model.safetensors --limit 300 --threads 1 --out ev_$d --quiet
done
