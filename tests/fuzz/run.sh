#!/usr/bin/env bash
# Runs every fuzz target of a ROCTOMAP_FUZZ build for a fixed time, starting
# from its seed corpus; fails when any target finds something (libFuzzer exits non-zero
# and leaves the input as crash-*/leak-*/timeout-* in the work folder).
# FUZZ_JOBS targets run at a time (default: one per core).
#   tests/fuzz/run.sh BUILD_DIR [SECONDS_PER_TARGET]
set -euo pipefail
build=${1:?usage: tests/fuzz/run.sh BUILD_DIR [SECONDS]}
seconds=${2:-30}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export TMPDIR=$work
jobs=${FUZZ_JOBS:-$(nproc)}  # targets run side by side, one core each

# One target: its log in $work/NAME.log, its status in $work/NAME.rc.
fuzz_one() {
  local exe=$1 name corpus
  name=$(basename "$exe")
  corpus=$work/$name
  mkdir -p "$corpus"
  cp -r "$here/corpus/$name/." "$corpus/" 2>/dev/null || true
  local rc=0
  "$exe" -max_total_time="$seconds" -rss_limit_mb=2048 -max_len=65536 -timeout=10 \
    -artifact_prefix="$work/$name-" "$corpus" >"$work/$name.log" 2>&1 || rc=$?
  echo "$rc" >"$work/$name.rc"
}

targets=("$build"/tests/fuzz/fuzz_*)
for exe in "${targets[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  fuzz_one "$exe" &
done
wait

status=0
for exe in "${targets[@]}"; do
  name=$(basename "$exe")
  log=$work/$name.log
  if [ "$(cat "$work/$name.rc" 2>/dev/null)" = 0 ]; then
    runs=$(grep -Eo 'Done [0-9]+ runs' "$log" | grep -Eo '[0-9]+' || echo "?")
    echo "$name: $runs executions in ${seconds} s, no finding"
  else
    echo "$name: FINDING"
    tail -40 "$log"
    mkdir -p "$build/fuzz-findings"
    cp "$work/$name-"* "$build/fuzz-findings/" 2>/dev/null || true
    status=1
  fi
done
exit $status
