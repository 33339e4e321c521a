#!/usr/bin/env bash
# The ablations of docs/performance.md, on one reduced budget (configs/ablations/*.json: the
# compact model, the first 8,000 train episodes, stage 1 10,000 x 128 samples, stage 2 2,000
# steps): train each arm, fly the first 500 val_unseen episodes, teacher-forced accuracy, K = 1
# vs 4 with 16 seeds per waypoint, and the loss curves of MSE vs TW-MSE.
# Usage: scripts/ablations.sh FSDVLN DATASET_DIR OUT_DIR   (~45 minutes on 2 cores)
set -euo pipefail
B="$1"; D="$2"; OUT="$3"
C="$(cd "$(dirname "$0")/.." && pwd)/configs/ablations"
mkdir -p "$OUT"
cd "$OUT"
for v in tw_h1 mse_h1 tw_h2 tw_h4; do
  [ -f $v/model.safetensors ] || "$B" train --data "$D" --out $v --config "$C/$v.json" --quiet
  [ -f ev_$v/summary.json ] || LP_NUM_THREADS=1 "$B" eval --data "$D/val_unseen.jsonl" --policy fsd \
      --model $v/model.safetensors --limit 500 --out ev_$v --quiet
  "$B" model accuracy $v/model.safetensors --data "$D/val_unseen.jsonl" --limit 500
  "$B" model accuracy $v/model.safetensors --data "$D/val_unseen.jsonl" --limit 500 --blank-instruction
done
[ -f ev_tw_h1_k1/summary.json ] || LP_NUM_THREADS=1 "$B" eval --data "$D/val_unseen.jsonl" --policy fsd \
    --model tw_h1/model.safetensors --limit 500 --sample-steps 1 --out ev_tw_h1_k1 --quiet
for k in 1 4; do
  "$B" model accuracy tw_h1/model.safetensors --data "$D/val_unseen.jsonl" --limit 500 --seeds 16 --sample-steps $k
done
"$B" figure loss mse_h1 tw_h1 --out loss_mse_vs_tw.png
