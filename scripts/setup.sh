#!/usr/bin/env bash
# README command 1: install the dependencies, build fsdvln (Release, build/), and run the main
# job on a shipped world.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --if-missing
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DFSDVLN_TESTS=OFF
cmake --build build -j"$(nproc)"
bash scripts/main-job.sh build/tools/fsdvln
