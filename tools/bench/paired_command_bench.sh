#!/usr/bin/env bash
# Whole-process timing of one nav command by two nav executables, in alternating pairs (A, B, A,
# B, ...) so that the machine's load drifts over both alike; prints each run and the medians of
# wall and user+sys time per executable, and B's median against A's.
#
#   tools/bench/paired_command_bench.sh NAV_A NAV_B PAIRS OUT_DIR -- COMMAND ARGS...
#
# e.g. tools/bench/paired_command_bench.sh /tmp/nav-main build/tools/nav 7 /tmp/out -- \
#        closed-form --calibration datasets/default/circles.bag --drive datasets/default/drive.bag
# Each run writes into OUT_DIR/a or OUT_DIR/b (--out is appended).
set -euo pipefail
if [[ $# -lt 6 || $5 != -- ]]; then
  sed -n '2,10p' "$0" >&2
  exit 2
fi
nav_a=$1 nav_b=$2 pairs=$3 out=$4
shift 5
mkdir -p "$out"
times_a=() times_b=()
one() {  # one NAV DIR -> "wall cpu"
  local nav=$1 dir=$2
  shift 2
  /usr/bin/time -o "$out/time.txt" -f "%e %U %S" "$nav" "${args[@]}" --out "$dir" >/dev/null 2>&1
  awk '{ printf "%.3f %.3f\n", $1, $2 + $3 }' "$out/time.txt"
}
args=("$@")
for ((i = 1; i <= pairs; ++i)); do
  a=$(one "$nav_a" "$out/a")
  b=$(one "$nav_b" "$out/b")
  echo "pair $i: A wall/cpu $a s   B wall/cpu $b s   (load $(cut -d' ' -f1 /proc/loadavg))"
  times_a+=("$a")
  times_b+=("$b")
done
median() { sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
wa=$(printf '%s\n' "${times_a[@]}" | cut -d' ' -f1 | median)
ca=$(printf '%s\n' "${times_a[@]}" | cut -d' ' -f2 | median)
wb=$(printf '%s\n' "${times_b[@]}" | cut -d' ' -f1 | median)
cb=$(printf '%s\n' "${times_b[@]}" | cut -d' ' -f2 | median)
echo "median A: wall $wa s, cpu $ca s"
echo "median B: wall $wb s, cpu $cb s"
awk -v wa="$wa" -v wb="$wb" -v ca="$ca" -v cb="$cb" \
  'BEGIN { printf "B/A: wall %.2fx, cpu %.2fx\n", wb / wa, cb / ca }'
