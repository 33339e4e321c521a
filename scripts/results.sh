#!/usr/bin/env bash
# Everything behind docs/results.md: the data set, the baselines and the H = 2 and H = 4 models
# (each by its documented command, skipped when its run folder holds a model), then Tables 1
# and 4 on the whole val_seen and val_unseen splits. The trainings are independent: run them on
# separate cores, or one after another (about 2.5 hours on 2 cores in all).
# Usage: scripts/results.sh FSDVLN DATASET_DIR RUNS_DIR
set -euo pipefail
B="$1"; D="$2"; R="$3"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
mkdir -p "$R/models"
[ -f "$D/train.jsonl" ] || "$B" dataset build \
    --worlds "$ROOT"/worlds/examples/{downtown,industrial,park,village,harbor}.json \
    --episodes 30000 --seed 7 --out "$D"
train() {  # NAME ARGS...: runs/NAME/model.safetensors -> RUNS/models/FILE
  local name="$1" file="$2"; shift 2
  [ -f "$R/$name/model.safetensors" ] || "$B" train --data "$D" --out "$R/$name" --quiet "$@"
  cp "$R/$name/model.safetensors" "$R/models/$file"
}
train random random.safetensors --model random
train seq2seq seq2seq.safetensors --config "$ROOT/configs/baselines/seq2seq.json"
train cma cma.safetensors --config "$ROOT/configs/baselines/cma.json"
train reactive reactive.safetensors --config "$ROOT/configs/baselines/reactive.json"
train h2 fsd-h2.safetensors --config "$ROOT/configs/horizon/h2.json"
train h4 fsd-h4.safetensors --config "$ROOT/configs/horizon/h4.json"
cp "$ROOT/models/fsd-default.safetensors" "$R/models/"
LP_NUM_THREADS=1 "$B" table 1 --data "$D" --models "$R/models" --time-scale 0.002 --out "$R/table1" --force
LP_NUM_THREADS=1 "$B" table 4 --data "$D" --models "$R/models" --out "$R/table4" --force
