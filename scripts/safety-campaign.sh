#!/usr/bin/env bash
# Everything behind docs/safety.md's measured section: the issue's acceptance runs of
# `fsdvln safety` over the five example worlds, with the shipped models.
#   random     1,000 episodes per family, shield off and on, without faults and with the declared
#              actuation noise and wind (the shield widened by their bound)
#   learned    200 episodes per family for fsd, blind, seq2seq, cma, reactive (shield off and on)
#   oracle     1,000 episodes per family and both validation splits, shield on (no intervention)
#   fsd        the whole val_unseen split, shield off and on: what the shield costs in SR and SPL;
#              every family with the noise and wind; 1,000 val_unseen episodes with dropped and
#              stalled frames
# Usage: scripts/safety-campaign.sh FSDVLN DATASET_DIR OUT_DIR [THREADS]
set -euo pipefail
B="$1"; D="$2"; O="$3"; T="${4:-2}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
M="$ROOT/models"
W=("$ROOT"/worlds/examples/{downtown,industrial,park,village,harbor}.json)
FAULTS="noise:pos=0.2,yaw=2;wind:speed=0.3,dir=45,gust=0.2"
export LP_NUM_THREADS=1
mkdir -p "$O"
run() {  # NAME ARGS...
  local name="$1"; shift
  echo "== $name: fsdvln safety $*"
  "$B" safety --out "$O/$name" --force --quiet --threads "$T" "$@" || [ $? -eq 1 ]
}
run random --worlds "${W[@]}" --families all --episodes 1000 --policy random \
  --model "$M/random.safetensors" --max-collision-rate 0
run random-faults --worlds "${W[@]}" --families all --episodes 1000 --policy random \
  --model "$M/random.safetensors" --faults "$FAULTS" --max-collision-rate 0.005
for p in fsd blind seq2seq cma reactive; do
  model="$M/$p.safetensors"; case "$p" in fsd|blind) model="$M/fsd-default.safetensors";; esac
  run "$p" --worlds "${W[@]}" --families all --episodes 200 --policy "$p" --model "$model" \
    --max-collision-rate 0
done
run oracle --worlds "${W[@]}" --families all --episodes 1000 --policy oracle --shield on \
  --data "$D/val_seen.jsonl" "$D/val_unseen.jsonl" --max-collision-rate 0 --worst 0
run fsd-val-unseen --data "$D/val_unseen.jsonl" --policy fsd --model "$M/fsd-default.safetensors"
# a learned policy under the declared noise and wind, and under dropped and stalled frames
run fsd-faults --worlds "${W[@]}" --families all --episodes 200 --policy fsd \
  --model "$M/fsd-default.safetensors" --faults "$FAULTS" --max-collision-rate 0.005
run fsd-frames --data "$D/val_unseen.jsonl" --data-limit 1000 --policy fsd \
  --model "$M/fsd-default.safetensors" --faults "drop:p=0.3;stall:p=0.05,steps=5" --worst 0
