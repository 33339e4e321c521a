#!/usr/bin/env bash
# Regenerates worlds/examples/<style>.json, one city per style, each from the seed recorded here
# (and in the file's `seed` field). tests/worlds/test_generator.cpp checks that regenerating
# reproduces the shipped files byte for byte. demo.json is hand-written and left alone.
# Usage: scripts/regenerate-examples.sh [PATH-TO-FSDVLN]   (default: build/tools/fsdvln)
set -euo pipefail
cd "$(dirname "$0")/.."
FSDVLN="${1:-build/tools/fsdvln}"
if [[ ! -x "$FSDVLN" ]]; then
  echo "regenerate-examples: no fsdvln at $FSDVLN (build it, or pass its path)" >&2
  exit 1
fi
SIZE=600
while read -r style seed; do
  "$FSDVLN" world generate --style "$style" --seed "$seed" --size "$SIZE" \
    --out "worlds/examples/$style.json"
done <<'SEEDS'
downtown 11
industrial 12
park 13
village 14
harbor 15
SEEDS
