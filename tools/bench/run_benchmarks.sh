#!/usr/bin/env bash
# Runs nav_bench by groups and keeps the raw results (docs/benchmarks.md, "Running every
# benchmark").
#
#   tools/bench/run_benchmarks.sh BUILD_DIR [GROUP...]
#
# Groups (default: every group except scale-24h):
#   formats          reading ROS1 bags, MCAP, rosbag2, CSV, NMEA sentences; assembling a Drive
#   closed-form      the closed-form pipeline and its metrics on a 1-hour 40 Hz drive
#   output           writing the closed form's output files of a 1-hour 40 Hz drive
#   solvers          each Ceres problem and the joint smoother (synthetic inputs)
#   simulator        simulating a 4-hour 200 Hz drive
#   sweep            nav sweep over the embedded drive (200 closed-form, 100 optimised runs)
#   scale            every stage on simulated 10 min, 1 h, 4 h at 40 Hz and 1 h at 200 Hz drives,
#                    with peak memory and the physical-limit references
#   scale-24h        the same on the 24-hour 40 Hz drive (several GB of cached files, ~15 min)
#   solver-settings  joint smoother linear-solver settings on the 1 h and 4 h drives
#   whole-command    nav inspect / closed-form / optimise / run as whole processes on simulated
#                    15 min and 1 h bagpy-CSV zips and ROS1 bags, paired with the Python
#                    closed form (../shared/peers), pandas read_csv and python3-rosbag
#                    (tools/bench/whole_command.py; needs BUILD_DIR/tools/nav)
#   all              every group
#
# Environment: RESULTS_DIR (default BUILD_DIR/bench-results/<UTC date-time>) receives
# <group>.json (Google Benchmark JSON), <group>.txt (console table) and summary.md (growth
# factors and ratios, tools/bench/summarise_benchmarks.py); NAV_BENCH_CACHE is the folder of the
# generated drive files (default <temp>/nav_bench_cache, kept between runs); REPETITIONS (default
# 1) repeats each benchmark and reports mean/median/stddev; BENCH_ARGS adds nav_bench options;
# WHOLE_ARGS adds whole_command.py options (e.g. "--drives 15min --repeats 5"), PYTHON is its
# interpreter (default /usr/bin/python3 when it exists: Debian's, with numpy and pandas).
set -euo pipefail

if [[ $# -lt 1 ]]; then
  sed -n '2,32p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
build_dir=$1
shift
bench="$build_dir/tools/bench/nav_bench"
if [[ ! -x "$bench" && "$*" != whole-command ]]; then
  echo "error: $bench not found: build it with cmake --build $build_dir --target nav_bench" >&2
  exit 1
fi
script_dir=$(cd "$(dirname "$0")" && pwd)
results=${RESULTS_DIR:-$build_dir/bench-results/$(date -u +%Y%m%dT%H%M%SZ)}
mkdir -p "$results"

filter_of() {
  case "$1" in
    formats) echo '^BM_(Read|Parse|AssembleDrive|LoadDrive)' ;;
    closed-form) echo '^BM_ClosedForm' ;;
    output) echo '^BM_Write(Series|ClosedFormFiles)' ;;
    solvers) echo '^BM_(Mag|Speed|Lever|Yaw|JointSmoother)' ;;
    simulator) echo '^BM_Simulate' ;;
    sweep) echo '^BM_Sweep' ;;
    scale) echo '^BM_Scale/[a-z0-9_]+/(10min_40Hz|1h_40Hz|4h_40Hz|1h_200Hz)(/|$)' ;;
    scale-24h) echo '^BM_Scale/[a-z0-9_]+/24h_40Hz(/|$)' ;;
    solver-settings) echo '^BM_JointSolver/' ;;
    *) return 1 ;;
  esac
}

groups=("$@")
if [[ ${#groups[@]} -eq 0 ]]; then
  groups=(formats closed-form output solvers simulator sweep scale solver-settings whole-command)
elif [[ ${groups[0]} == all ]]; then
  groups=(formats closed-form output solvers simulator sweep scale scale-24h solver-settings
    whole-command)
fi

{
  echo "nav_bench run $(date -u +%Y-%m-%dT%H:%M:%SZ) on $(hostname)"
  echo "commit: $(git -C "$script_dir" rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) cores"
  echo "memory: $(awk '/MemTotal/ {printf "%.1f GB", $2 / 1048576}' /proc/meminfo)"
  echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
} | tee "$results/machine.txt"

python=${PYTHON:-$( [[ -x /usr/bin/python3 ]] && echo /usr/bin/python3 || echo python3)}
jsons=()
for group in "${groups[@]}"; do
  if [[ $group == whole-command ]]; then
    echo "== whole-command (load average $(cut -d' ' -f1-3 /proc/loadavg))"
    # shellcheck disable=SC2086
    "$python" "$script_dir/whole_command.py" --nav "$build_dir/tools/nav" --out "$results" \
      --cache "${NAV_BENCH_CACHE:-${TMPDIR:-/tmp}/nav_bench_cache}/whole_command" \
      --python "$python" ${WHOLE_ARGS:-} | tee "$results/whole-command.txt"
    continue
  fi
  if ! filter=$(filter_of "$group"); then
    echo "error: unknown group '$group'" >&2
    exit 2
  fi
  echo "== $group: --benchmark_filter='$filter' (load average $(cut -d' ' -f1-3 /proc/loadavg))"
  # shellcheck disable=SC2086
  "$bench" --benchmark_filter="$filter" \
    --benchmark_repetitions="${REPETITIONS:-1}" \
    --benchmark_out="$results/$group.json" --benchmark_out_format=json \
    ${BENCH_ARGS:-} | tee "$results/$group.txt"
  jsons+=("$results/$group.json")
done

if [[ ${#jsons[@]} -gt 0 ]]; then
  python3 "$script_dir/summarise_benchmarks.py" "${jsons[@]}" | tee "$results/summary.md"
fi
echo "results in $results"
