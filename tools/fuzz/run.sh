#!/usr/bin/env bash
# Runs the libFuzzer targets for a set time each, two at a time (docs/fuzzing.md).
#   tools/fuzz/run.sh BUILD_DIR SECONDS [TARGET...]     (default: every target)
# BUILD_DIR is a -DNAV_FUZZ=ON build with nav_fuzz_all built. The corpus of each target grows in
# BUILD_DIR/fuzz-corpus/<target>/ (seeded by nav_fuzz_seeds, tools/fuzz/seeds/<target>/ and the
# regression inputs); crashes, timeouts and out-of-memory inputs go to
# BUILD_DIR/fuzz-artifacts/<target>/, logs to BUILD_DIR/fuzz-logs/<target>.log.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 BUILD_DIR SECONDS [TARGET...]"; exit 2; }
build=$1
seconds=$2
shift 2
source_dir=$(cd "$(dirname "$0")/../.." && pwd)
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(ros1_bag ros1_deserialize message_definition zip csv nmea nmea_log mcap cdr
           rosbag2_db3 rosbag2_metadata assemble_csv column_map config)
fi
seeds="$build/fuzz-seeds"
"$build/tools/fuzz/nav_fuzz_seeds" "$seeds"
mkdir -p "$build/fuzz-logs"
run_one() {
  local target=$1
  local corpus="$build/fuzz-corpus/$target"
  local artifacts="$build/fuzz-artifacts/$target/"
  mkdir -p "$corpus" "$artifacts"
  for dir in "$seeds/$target" "$source_dir/tools/fuzz/seeds/$target" \
             "$source_dir/tests/fuzz_regressions/inputs/$target"; do
    [ -d "$dir" ] && cp -n "$dir"/* "$corpus"/ 2>/dev/null || true
  done
  # -timeout: an input taking over 10 s is a hang; -rss_limit_mb/-malloc_limit_mb: a reader
  # allocating over 2 GiB for a small input is an out-of-memory finding.
  "$build/tools/fuzz/nav_fuzz_$target" "$corpus" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -malloc_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
    -artifact_prefix="$artifacts" >"$build/fuzz-logs/$target.log" 2>&1 || true
  echo "$target: $(grep -E '^(Done|stat::number_of_executed_units)' "$build/fuzz-logs/$target.log" |
                   tr '\n' ' ') findings: $(ls "$artifacts" | wc -l)"
}
# Two at a time (a 2-core machine).
for ((i = 0; i < ${#targets[@]}; i += 2)); do
  run_one "${targets[i]}" &
  if [ $((i + 1)) -lt ${#targets[@]} ]; then run_one "${targets[i + 1]}" & fi
  wait
done
