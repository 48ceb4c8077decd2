#!/usr/bin/env bash
# Rewrites docs/results.md: `nav compare` (closed-form vs optimised, docs/solvers/compare.md) on simulated
# drives with ground truth (the embedded default data and drives simulated here with
# `nav simulate`) and on the real data of ../shared/datasets/real, and the verdict on each of
# accuracy targets computed from the measured numbers. Everything below the line
# "<!-- discussion -->" in docs/results.md is kept as it is (hand-written discussion).
#   bash tools/make_results.sh [path/to/nav] [path/to/shared]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
nav="$(cd "$(dirname "${1:-$root/build/tools/nav}")" && pwd)/$(basename "${1:-$root/build/tools/nav}")"
shared="${2:-$root/../shared}"
real="$shared/datasets/real"
out="$root/docs/results.md"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$root"

sections="$work/sections.md"
verdicts="$work/verdicts.md"
: >"$sections"

# The machine's folders in a quoted command or message replaced by $WORK / $SHARED / nothing.
anonymise() { sed -e "s|$work|\$WORK|g" -e "s|$shared|\$SHARED|g" -e "s|$root/||g"; }

# run NAME TITLE ARGS...: nav compare into $work/NAME, its table appended to the sections. The
# command is quoted with the machine's folders replaced by $WORK / $SHARED.
run() {
  local name="$1" title="$2"
  shift 2
  "$nav" compare "$@" --out "$work/$name" --markdown >"$work/$name.log" 2>&1 ||
    { cat "$work/$name.log"; exit 1; }
  {
    echo "### $title"
    echo
    echo '```'
    echo "nav compare $*" | anonymise
    echo '```'
    echo
    grep '^warning' "$work/$name.log" | anonymise | sed 's/^/    /' || true
    cat "$work/$name/comparison.md"
    echo
  } >>"$sections"
}

# Simulated drives: circles and drive from the same car (same constants), different seeds.
simulate() {  # simulate NAME SEED ROUTE_ARGS...
  local name="$1" seed="$2"
  shift 2
  "$nav" simulate --donuts --seed "$seed" --out "$work/$name" --name circles >/dev/null
  "$nav" simulate "$@" --seed "$((seed + 1))" --truth-every 4 --out "$work/$name" --name drive \
    >/dev/null
}
cat >"$work/ring_route.txt" <<'ROUTE'
yaw_deg 0
speed 14
straight 400
turn left 20 90
straight 600
stop 10
roundabout 15 270
straight 300
uturn right 12
straight 500
turn right 25 90
straight 400
stop 8
laps 2
ROUTE

sim_names=(default)
run default "Simulated: embedded default data (datasets/default, ~15 min city loop)" \
  --calibration datasets/default/circles.bag --drive datasets/default/drive.bag \
  --truth datasets/default/drive.truth.csv
simulate city 11 --route datasets/default/drive_route.txt
sim_names+=(city)
run city "Simulated: default route, seeds 11 (circles) / 12 (drive), simulator defaults" \
  --calibration "$work/city/circles.bag" --drive "$work/city/drive.bag" \
  --truth "$work/city/drive.truth.csv"
simulate ring 21 --route "$work/ring_route.txt" --road-pitch-amplitude-deg 1.0
sim_names+=(ring)
run ring "Simulated: faster ring route with roundabout and U-turn, seeds 21 / 22, hilly road" \
  --calibration "$work/ring/circles.bag" --drive "$work/ring/drive.bag" \
  --truth "$work/ring/drive.truth.csv"
# White GPS error (no Gauss-Markov bias, no outliers): the only drive where "position RMSE at
# most half the GPS error" can hold, a smoother cannot remove a slow bias common to all fixes.
simulate white 41 --route datasets/default/drive_route.txt --gps-bias-sigma 0 \
  --gps-outlier-probability 0
sim_names+=(white)
run white "Simulated: default route, seeds 41 / 42, GPS error white (no bias, no outliers)" \
  --calibration "$work/white/circles.bag" --drive "$work/white/drive.bag" \
  --truth "$work/white/drive.truth.csv" --gps-sigma 0.6
# The magnetometer calibrated from the drive alone (no --calibration: the closed form fits the
# drive's samples, the joint smoother refines its fit; docs/solvers/mag-from-drive.md), on the city drive above.
run city_drive_only "Simulated: the city drive (seed 12) without circles: magnetometer calibrated from the drive alone" \
  --drive "$work/city/drive.bag" --truth "$work/city/drive.truth.csv"
sim_names+=(city_drive_only)
# The drive-time realism of the GPS-free targets (docs/simulator.md, "Drive realism"): local
# magnetic anomalies (2-8 s), a car field other than the circles' (2 % extra hard iron), a
# realistic MEMS gyro (1.5 % z scale error, 0.5 % scale asymmetry, 10 deg/h bias instability,
# 0.05 deg/s/g); the magnetometer error model and the gyro scale of the joint smoother learn them.
simulate realism 61 --route datasets/default/drive_route.txt --anomaly-rate 16 \
  --anomaly-max-duration 8 --extra-hard-iron-ut 0.624,-0.832,0 --gyro-z-scale-offset 0.015 \
  --gyro-z-scale-asymmetry 0.005 --gyro-bias-instability-dph 10 --gyro-bias-instability-time 300 \
  --gyro-z-g-sensitivity-dpsg 0,0.05
sim_names+=(realism)
run realism "Simulated: default route, seeds 61 / 62, drive realism (magnetic anomalies, extra hard iron, a realistic MEMS gyro)" \
  --calibration "$work/realism/circles.bag" --drive "$work/realism/drive.bag" \
  --truth "$work/realism/drive.truth.csv"
if [[ -f "$real/ampomah-i/LAB4/Analysis/data_driving/gnss.csv" ]]; then
  simulate track 31 --route-from-gps "$real/ampomah-i/LAB4/Analysis/data_driving/gnss.csv"
  sim_names+=(track)
  run track "Simulated: along the real ampomah-i drive's GPS track, seeds 31 / 32" \
    --calibration "$work/track/circles.bag" --drive "$work/track/drive.bag" \
    --truth "$work/track/drive.truth.csv"
fi

# A 1-hour drive (the default route driven 4 times): the drive-mean GPS bias, which no smoother
# can tell from a shift of the trajectory (docs/solvers/gps-error-model.md, "GPS error states"), shrinks with the
# drive's length (about 0.5 m per axis over an hour against 0.94 m over 15 minutes at 2 m / 120 s),
# so "half the GPS error" becomes reachable with the GPS error states.
{ cat datasets/default/drive_route.txt; echo "laps 4"; } >"$work/long_route.txt"
simulate long 51 --route "$work/long_route.txt"
sim_names+=(long)
run long "Simulated: default route driven 4 times (~1 h), seeds 51 / 52, simulator defaults" \
  --calibration "$work/long/circles.bag" --drive "$work/long/drive.bag" \
  --truth "$work/long/drive.truth.csv"

# The same drives with the joint smoother's GPS error states (docs/solvers/gps-error-model.md, "GPS error
# states"; off by default): told the simulator's GPS model (white 0.4 m, Gauss-Markov 2 m / 120 s).
states=(--gps-sigma 0.4 --gps-bias-sigma 2 --gps-bias-tau 120)
run default_gps_states "Simulated: embedded default data, joint smoother with GPS error states" \
  --calibration datasets/default/circles.bag --drive datasets/default/drive.bag \
  --truth datasets/default/drive.truth.csv "${states[@]}"
sim_names+=(default_gps_states)
run ring_gps_states "Simulated: the ring drive (seeds 21 / 22), joint smoother with GPS error states" \
  --calibration "$work/ring/circles.bag" --drive "$work/ring/drive.bag" \
  --truth "$work/ring/drive.truth.csv" "${states[@]}"
sim_names+=(ring_gps_states)
if [[ -d "$work/track" ]]; then
  run track_gps_states "Simulated: the track drive (seeds 31 / 32), joint smoother with GPS error states" \
    --calibration "$work/track/circles.bag" --drive "$work/track/drive.bag" \
    --truth "$work/track/drive.truth.csv" "${states[@]}"
  sim_names+=(track_gps_states)
fi
run long_gps_states "Simulated: the 1-hour drive (seeds 51 / 52), joint smoother with GPS error states" \
  --calibration "$work/long/circles.bag" --drive "$work/long/drive.bag" \
  --truth "$work/long/drive.truth.csv" "${states[@]}"
sim_names+=(long_gps_states)

real_names=()
if [[ -d "$real" ]]; then
  A="$real/ampomah-i/LAB4/Analysis/data_going_in_circles"
  run ampomah "Real: ampomah-i circles (imu.csv + gnss.csv; no driving IMU exists: the circles are also the drive)" \
    --calibration "$A/imu.csv" --calibration "$A/gnss.csv" --drive "$A/imu.csv" --drive "$A/gnss.csv"
  R="$real/ramirez-adr/LAB4/src/data"
  run ramirez "Real: ramirez-adr circles + driving (ROS2 db3, IMU at 1 Hz)" \
    --calibration "$R/data_going_in_circles" --drive "$R/data_driving" \
    --msg-path "$real/ramirez-adr/msg"
  P="$real/patel-avish/LAB4/Data/donut.zip"
  run patel "Real: patel-avish donut.zip (circles only: also the drive)" \
    --calibration "$P" --drive "$P"
  run ramirez_drive_only "Real: ramirez-adr driving without circles (magnetometer calibrated from the drive alone; IMU at 1 Hz)" \
    --drive "$R/data_driving" --msg-path "$real/ramirez-adr/msg"
  real_names=(ampomah ramirez patel ramirez_drive_only)
fi

# value NAME GROUP METRIC COLUMN(4 closed-form, 5 optimised): comparison.csv's shortest
# round-trip number, shown to 6 significant digits (docs/formats/outputs.md).
value() {
  awk -F, -v g="$2" -v m="$3" -v c="$4" '$1 == g && $2 == m {
      if ($c == "nan" || $c == "") print $c; else printf "%.6g\n", $c }' \
    "$work/$1/comparison.csv"
}
# check TITLE TEST: one verdict line per simulated drive; TEST is an awk condition on c (closed
# form) and o (optimised) of one metric, or of a derived figure given as GROUP METRIC [SCALE].
verdict_table() {
  {
    echo "| target | drive | closed-form | optimised | met |"
    echo "|---|---|---:|---:|:---:|"
  } >>"$verdicts"
}
verdict() {  # verdict TARGET NAME GROUP METRIC CONDITION
  local target="$1" name="$2" c o met
  c="$(value "$name" "$3" "$4" 4)"
  o="$(value "$name" "$3" "$4" 5)"
  met="$(awk -v c="${c:-nan}" -v o="${o:-nan}" "BEGIN { if (o == \"nan\" || o == \"\") print \"not measured\"; else if ($5) print \"yes\"; else print \"**no**\" }")"
  echo "| $target | $name | ${c:-} | ${o:-} | $met |" >>"$verdicts"
}
shown() {  # shown TARGET NAME GROUP METRIC: a figure shown next to a target, not judged
  echo "| $1 | $2 | $(value "$2" "$3" "$4" 4) | $(value "$2" "$3" "$4" 5) | (shown) |" >>"$verdicts"
}

: >"$verdicts"
verdict_table
for n in "${sim_names[@]}"; do
  # Judged on the heading error the calibration causes (docs/metrics.md, "Magnetometer heading
  # against truth"); the all-in per-sample error and the one outside the disturbance bursts next
  # to it, not judged (they include disturbances, noise and tilt errors no calibration removes).
  verdict "mag heading error <= 0.5 deg RMS and < closed-form (calibration's error)" "$n" truth \
    heading_mag_calibration_rms "o <= 0.5 && o < c"
  shown "mag heading error, all-in (per sample, against the true yaw)" "$n" truth heading_mag_rms
  shown "mag heading error, outside the disturbance bursts" "$n" truth \
    heading_mag_undisturbed_rms
  verdict "hard iron within 1 % of the field" "$n" truth hard_iron_error_of_field "o <= 1.0"
  verdict "x_c within 2 cm of the truth" "$n" truth x_c_error "o <= 0.02 && o >= -0.02"
  verdict "x_c 95 % interval contains the truth" "$n" truth x_c_ci95_contains_truth "o == 1"
  verdict "x_c within 2 cm of the truth (joint smoother)" "$n" truth x_c_error_joint \
    "o <= 0.02 && o >= -0.02"
  verdict "x_c 95 % interval contains the truth (joint smoother)" "$n" truth \
    x_c_ci95_contains_truth_joint "o == 1"
  verdict "speed RMSE <= 0.1 m/s (speed + bias problem)" "$n" truth speed_rmse "o <= 0.1 && o < c"
  verdict "speed RMSE <= 0.1 m/s (joint smoother)" "$n" truth speed_rmse_joint "o <= 0.1"
  verdict "accel bias RMS error <= 0.02 m/s^2 (joint smoother)" "$n" truth \
    accel_bias_rms_error_joint "o <= 0.02"
  verdict "accel bias + road gravity RMS error <= 0.02 m/s^2 (speed + bias problem)" "$n" truth \
    accel_bias_rms_error "o <= 0.02"
  verdict "joint heading RMSE <= 0.5 deg" "$n" truth heading_full_rms "o <= 0.5"
  gps="$(value "$n" truth gps_fix_position_rms 5)"
  verdict "joint position RMSE <= half the GPS error (RMS $gps m)" "$n" truth position_rms \
    "o <= 0.5 * $gps"
  # The joint smoother's own expectation for that error (docs/metrics.md, "Position covariance
  # against truth"): a miss with a sigma near the target is the model's bound, not the estimator.
  shown "joint position: posterior sigma per axis, RMS (x 1.41 = its expected 2D RMSE)" "$n" truth \
    position_sigma_rms
  shown "joint position: share of errors inside the posterior's 95 % ellipse (0.95 if honest)" \
    "$n" truth position_ci95_coverage
  verdict "60 s outage mean error <= 5 m" "$n" gps_outage outage_60s_mean "o <= 5"
done
# The held-out GPS-free targets (docs/metrics.md, "Held-out evaluation"): GPS withheld after the
# middle of each drive, constants learned on its first half.
{
  echo
  echo "Held-out GPS-free navigation (rows \`holdout/*\`: learned on the first half of the drive,"
  echo "every GPS fix after it withheld and used only to judge; definitions: docs/metrics.md,"
  echo "\"Held-out evaluation\"):"
  echo
} >>"$verdicts"
verdict_table
for n in "${sim_names[@]}"; do
  # Heading against the truth (the GPS course is a reference of several degrees' noise); the yaw
  # smoother's over the whole drive (truth/heading_fused_rms) for the comparison.
  yaw="$(value "$n" truth heading_fused_rms 5)"
  verdict "held-out heading <= 1.0 deg RMS (truth) and below the yaw smoother's (${yaw:-nan} deg)" \
    "$n" truth holdout_heading_rms "o <= 1.0 && o < ${yaw:-0}"
  shown "held-out position RMS (truth)" "$n" truth holdout_position_rms
  verdict "held-out position error at 300 s <= 1 % of the distance since the split" "$n" \
    holdout error_at_300s_percent "o <= 1.0"
  # Every constant with a 95 % interval judged against the truth (x_c, and whatever else the
  # chain reports as truth/*_ci95_contains_truth*).
  for m in $(awk -F, '$1 == "truth" && $2 ~ /ci95_contains_truth/ { print $2 }' \
    "$work/$n/comparison.csv"); do
    verdict "95 % interval contains the truth: $m" "$n" truth "$m" "o == 1"
  done
done
{
  echo
  echo "Accelerometer bias: the joint smoother's bias against the chip's case-x bias; the speed +"
  echo "bias problem's bias plus its road-gravity state against the chip's bias plus gravity along"
  echo "the case x axis (that problem cannot split a constant grade from the bias). Magnetometer"
  echo "heading: judged on the error the calibration causes; rows marked (shown) are not judged."
  echo "Position: under each position target, the joint smoother's own expectation of that error"
  echo "from its posterior covariance (at the keyframes that have one). When 1.41 x sigma is near or"
  echo "above the target and about 0.95 or more of the errors lie inside the ellipse, a miss is the"
  echo "bound of the model (mostly the drive-mean GPS bias, which no smoother can tell from a shift"
  echo "of the trajectory), not the estimator; a share far below 0.95 means the covariance leaves"
  echo "that error out (without GPS error states the GPS error is assumed white)."
  echo "Definitions: docs/metrics.md, \"Against ground truth\"."
  echo
  echo "Real data: optimised against closed-form on every metric measured against GPS (heading,"
  echo "speed, dead reckoning, GPS outages, magnetometer quality; lower is better):"
  echo
  echo "| data | metrics | optimised better or equal | optimised worse (metric: closed-form / optimised) |"
  echo "|---|---:|---:|---|"
} >>"$verdicts"
for n in "${real_names[@]}"; do
  awk -F, -v n="$n" '
    NR > 1 && ($1 == "heading" || $1 == "speed" || $1 == "dead_reckoning" || $1 == "gps_outage" ||
               $1 == "magnetometer") && $2 !~ /count$/ && $4 != "nan" && $5 != "nan" {
      c = sprintf("%.6g", $4) + 0; o = sprintf("%.6g", $5) + 0  # as the tables show them
      a = ($2 == "mean_error") ? (c < 0 ? -c : c) : c
      b = ($2 == "mean_error") ? (o < 0 ? -o : o) : o
      total++
      if (b <= a) better++; else worse = worse sprintf("%s%s/%s: %.6g / %.6g", (worse == "" ? "" : "; "), $1, $2, $4, $5)
    }
    END { printf "| %s | %d | %d | %s |\n", n, total, better, worse }' \
    "$work/$n/comparison.csv" >>"$verdicts"
done

{
  echo
  echo "Real data, held out: every \`holdout/*\` row of the optimised chain against the closed"
  echo "form's (lower is better; the split row left out):"
  echo
  echo "| data | holdout rows | optimised better or equal | optimised worse (metric: closed-form / optimised) | met |"
  echo "|---|---:|---:|---|:---:|"
} >>"$verdicts"
for n in "${real_names[@]}"; do
  awk -F, -v n="$n" '
    NR > 1 && $1 == "holdout" && $2 != "split" && $4 != "nan" && $5 != "nan" {
      total++
      if ($5 <= $4) better++; else worse = worse sprintf("%s%s: %s / %s", (worse == "" ? "" : "; "), $2, $4, $5)
    }
    END { printf "| %s | %d | %d | %s | %s |\n", n, total, better, worse, (total == 0 ? "not measured" : (better == total ? "yes" : "**no**")) }' \
    "$work/$n/comparison.csv" >>"$verdicts"
done

discussion=""
if [[ -f "$out" ]] && grep -q '^<!-- discussion -->' "$out"; then
  discussion="$(sed -n '/^<!-- discussion -->/,$p' "$out")"
fi
{
  echo "# Results: closed-form against optimised"
  echo
  echo "Written by \`bash tools/make_results.sh\` on $(date -u '+%Y-%m-%d %H:%M UTC') ($(git rev-parse --short HEAD 2>/dev/null || echo '?'))."
  echo "Each table is \`nav compare\` (docs/solvers/compare.md, \"nav compare\"; metrics: docs/metrics.md):"
  echo "the closed-form pipeline (the report's method, defaults of \`nav closed-form\`) and the"
  echo "Ceres problems (defaults of \`nav optimise\`) on the same circles and drive. Rows \`truth/*\`"
  echo "are against the simulator's ground truth. \`\$WORK\` is a scratch folder, \`\$SHARED\` the"
  echo "shared data folder (../shared)."
  echo
  echo "## Accuracy targets (computed from the tables below)"
  echo
  cat "$verdicts"
  echo
  echo "## Tables"
  echo
  cat "$sections"
  if [[ -n "$discussion" ]]; then
    echo "$discussion"
  else
    echo "<!-- discussion -->"
  fi
} >"$out"
echo "wrote $out"
