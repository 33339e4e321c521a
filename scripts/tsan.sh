#!/usr/bin/env bash
# The runtime's threading tests ([threads]: the dual-system runtime's async mode, with blank
# frames so that no llvmpipe thread is involved) under ThreadSanitizer, in a build folder of its
# own (build-tsan/ beside the caller's, or $FSDVLN_TSAN_DIR). CTest runs it under the label
# `tsan`; by hand: bash scripts/tsan.sh
set -euo pipefail
cd "$(dirname "$0")/.."
DIR="${FSDVLN_TSAN_DIR:-build-tsan}"
mkdir -p "$DIR"
# -O1 -g1: what ThreadSanitizer asks for (line tables for its reports), and a quicker build.
cmake -S . -B "$DIR" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" \
  -DFSDVLN_SANITIZE=thread -DFSDVLN_NATIVE=OFF -DFSDVLN_TSAN_TEST=OFF > "$DIR/configure.log" 2>&1 ||
  { cat "$DIR/configure.log"; exit 1; }
cmake --build "$DIR" -j"$(nproc)" --target test_agent
# halt_on_error: the first report fails the test; no suppressions are needed (no GL here).
TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 ${TSAN_OPTIONS:-}" \
  "$DIR/tests/test_agent" "[threads]"
