#!/usr/bin/env bash
# README command 2 (and all that .ci/run does): install what is missing, build with warnings
# as errors in build-test/, and run every test, GL ones included, headless.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --if-missing
cmake -S . -B build-test -DCMAKE_BUILD_TYPE=Release -DFSDVLN_WERROR=ON
cmake --build build-test -j"$(nproc)"
# llvmpipe would take every core for itself; leave room for the tests' own threads.
export LP_NUM_THREADS="${LP_NUM_THREADS:-2}"
ctest --test-dir build-test --output-on-failure -j"$(nproc)" "$@"
