#!/usr/bin/env bash
# The main job on a shipped world (README command 1 runs it after building).
set -euo pipefail
cd "$(dirname "$0")/.."
FSDVLN="${1:-build/tools/fsdvln}"
"$FSDVLN" world info worlds/examples/demo.json
