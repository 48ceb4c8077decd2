// Sweep evaluation: a run's parameters split into the closed-form pipeline's and the joint
// smoother's, each drive loaded and preprocessed once, and one run evaluated into its record of
// metrics (docs/sweep.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "closed_form_options.h"
#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/geo/geodesy.h"
#include "nav/io/assembly/load.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/metrics/sim_truth.h"
#include "nav/pipeline/comparison.h"
#include "nav/signal/signal.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/joint_smoother.h"
#include "sweep.h"
#include "sweep_records.h"

namespace nav::sweep {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// ---- Parameters ---------------------------------------------------------------------------------

const std::set<std::string>& GpsStudyKeys() {
  static const std::set<std::string> keys = {"gps-decimate", "gps-noise", "gps-outage",
                                             "holdout-split"};
  return keys;
}

double Number(const std::string& key, const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw Error(key + ": expected a number, got '" + text + "'");
}

// Joint smoother options by key (names shared with nav optimise where it has them).
bool SetJointOption(const std::string& key, const std::string& value,
                    solvers::JointSmootherOptions* o) {
  const std::map<std::string, double*> doubles = {
      {"motion-noise", &o->motion_noise_density_m_per_sqrt_s},
      {"gyro-noise", &o->gyro_noise_density_radps_per_sqrt_hz},
      {"gyro-bias-walk", &o->gyro_bias_walk_radps2_per_sqrt_hz},
      {"accel-noise", &o->accel_noise_density_mps2_per_sqrt_hz},
      {"lateral-accel-noise", &o->lateral_accel_noise_density_mps2_per_sqrt_hz},
      {"accel-bias-walk", &o->accel_bias_walk_mps3_per_sqrt_hz},
      {"mag-heading-noise", &o->mag_heading_noise_density_rad_per_sqrt_hz},
      {"gps-sigma", &o->gps_sigma_m},
      {"gps-latency", &o->gps_latency_s},
      {"zero-speed-sigma", &o->zero_speed_sigma_mps},
      {"gps-loss-scale", &o->gps_loss.scale},
      {"heading-loss-scale", &o->mag_loss.scale},
      {"function-tolerance", &o->solver.function_tolerance},
  };
  if (const auto it = doubles.find(key); it != doubles.end()) {
    *it->second = Number(key, value);
  } else if (key == "gps-loss") {
    o->gps_loss.type = value;
  } else if (key == "heading-loss") {
    o->mag_loss.type = value;
  } else if (key == "keyframe-stride") {
    o->keyframe_stride = static_cast<int>(Number(key, value));
  } else if (key == "max-iterations") {
    o->solver.max_iterations = static_cast<int>(Number(key, value));
  } else if (key == "declination-deg") {
    o->heading_offset_initial_rad = -Number(key, value) * M_PI / 180.0;
  } else {
    return false;
  }
  return true;
}

bool IsJointParameter(const std::string& key) {
  solvers::JointSmootherOptions o;
  try {
    return SetJointOption(key, key == "gps-loss" || key == "heading-loss" ? "huber" : "1", &o);
  } catch (const Error&) {
    return false;
  }
}

// The run's parameters: the base with the varied values in place of base ones.
KeyValues Merge(const KeyValues& base, const KeyValues& values) {
  KeyValues merged = base;
  for (const auto& [key, value] : values) {
    const auto it =
        std::find_if(merged.begin(), merged.end(), [&](const auto& kv) { return kv.first == key; });
    if (it == merged.end()) {
      merged.emplace_back(key, value);
    } else {
      it->second = value;
    }
  }
  return merged;
}

struct RunParameters {
  KeyValues closed_form;
  KeyValues joint;
  std::size_t gps_decimate = 1;
  double gps_noise_m = 0.0;
  double gps_outage_s = 0.0;
  double holdout_split = 0.0;  // 0: no held-out evaluation
};

RunParameters Split(const KeyValues& merged) {
  RunParameters p;
  for (const auto& [key, value] : merged) {
    if (key == "gps-decimate") {
      const double n = Number(key, value);
      if (n < 1 || n != std::floor(n)) throw Error("gps-decimate must be an integer >= 1");
      p.gps_decimate = static_cast<std::size_t>(n);
    } else if (key == "gps-noise") {
      p.gps_noise_m = Number(key, value);
      if (p.gps_noise_m < 0) throw Error("gps-noise must be >= 0");
    } else if (key == "holdout-split") {
      p.holdout_split = Number(key, value);
      pipeline::CheckHoldoutSplit(p.holdout_split);
    } else if (key == "gps-outage") {
      p.gps_outage_s = Number(key, value);
      if (p.gps_outage_s < 0) throw Error("gps-outage must be >= 0");
    } else if (cli::IsClosedFormParameter(key)) {
      p.closed_form.emplace_back(key, value);
    } else {
      p.joint.emplace_back(key, value);
    }
  }
  return p;
}

// ---- Truth files (nav simulate's truth.csv and truth_gps.csv) -----------------------------------

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> f;
  std::string part;
  std::istringstream in(line);
  while (std::getline(in, part, ',')) f.push_back(part);
  return f;
}

Eigen::Vector3d Vector3(const std::string& path, std::size_t line, const std::string& text) {
  const std::vector<std::string> f = Fields(text);
  if (f.size() != 3) throw FileErrorAtLine(path, line, "expected 3 comma-separated numbers");
  return {std::stod(f[0]), std::stod(f[1]), std::stod(f[2])};
}

// The constants the metrics compare against (hard iron, lever arm, mounting pitch) and the
// samples' time, position, yaw and speed.
sim::Truth ReadTruth(const std::string& path, const std::string& gps_path) {
  sim::Truth truth;
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open the truth file");
  std::string line;
  std::size_t number = 0;
  std::map<std::string, std::size_t> column;
  while (std::getline(in, line)) {
    ++number;
    try {
      if (StartsWith(line, "# ")) {
        const auto eq = line.find(" = ");
        if (eq == std::string::npos) continue;
        const std::string key = line.substr(2, eq - 2), value = line.substr(eq + 3);
        sim::TruthConstants& c = truth.constants;
        if (key == "hard_iron_tesla") c.hard_iron_tesla = Vector3(path, number, value);
        if (key == "lever_arm_m") c.lever_arm_m = Vector3(path, number, value);
        if (key == "mount_pitch_deg") c.mount_pitch_rad = std::stod(value) * M_PI / 180;
        if (key == "origin_lat_deg") c.origin_latitude_deg = std::stod(value);
        if (key == "origin_lon_deg") c.origin_longitude_deg = std::stod(value);
        if (key == "origin_alt_m") c.origin_altitude_m = std::stod(value);
        continue;
      }
      const std::vector<std::string> f = Fields(line);
      if (column.empty()) {
        for (std::size_t i = 0; i < f.size(); ++i) column[f[i]] = i;
        for (const char* name : {"time_ns", "east_m", "north_m", "yaw_enu_rad", "speed_mps"}) {
          if (!column.count(name))
            throw FileErrorAtLine(path, number, "no column " + std::string(name));
        }
        continue;
      }
      sim::TruthSample s;
      s.time_ns = std::stoll(f.at(column["time_ns"]));
      s.position_enu_m = {std::stod(f.at(column["east_m"])), std::stod(f.at(column["north_m"])),
                          column.count("up_m") ? std::stod(f.at(column["up_m"])) : 0.0};
      s.yaw_enu_rad = std::stod(f.at(column["yaw_enu_rad"]));
      s.speed_mps = std::stod(f.at(column["speed_mps"]));
      truth.samples.push_back(s);
    } catch (const std::logic_error&) {
      throw FileErrorAtLine(path, number, "expected numbers in every column");
    }
  }
  if (gps_path.empty()) return truth;
  std::ifstream gps(gps_path);
  if (!gps) throw FileError(gps_path, "cannot open the GPS truth file");
  number = 0;
  while (std::getline(gps, line)) {
    if (++number == 1) continue;  // header
    const std::vector<std::string> f = Fields(line);
    try {
      sim::GpsTruth g;
      g.time_ns = std::stoll(f.at(0));
      g.true_enu_m = {std::stod(f.at(1)), std::stod(f.at(2)), std::stod(f.at(3))};
      g.error_enu_m = {std::stod(f.at(4)), std::stod(f.at(5)), std::stod(f.at(6))};
      g.outlier = f.at(7) == "1";
      truth.gps.push_back(g);
    } catch (const std::logic_error&) {
      throw FileErrorAtLine(gps_path, number, "expected 8 numeric columns");
    }
  }
  return truth;
}

// ---- Metrics ------------------------------------------------------------------------------------

bool Wanted(const std::vector<std::string>& patterns, const std::string& name) {
  if (patterns.empty()) return true;
  for (const std::string& p : patterns) {
    if (!p.empty() && p.back() == '*' ? StartsWith(name, p.substr(0, p.size() - 1)) : name == p) {
      return true;
    }
  }
  return false;
}

void AddTruthMetrics(const metrics::TruthMetrics& m, KeyValues* out) {
  out->emplace_back("truth.heading_rms_deg", FormatMetric(m.heading_rms_deg));
  out->emplace_back("truth.speed_rmse_mps", FormatMetric(m.speed_rmse_mps));
  out->emplace_back("truth.position_rms_m", FormatMetric(m.position_rms_m));
  out->emplace_back("truth.position_final_m", FormatMetric(m.position_final_m));
}

// GPS studies on a copy of the drive: keep every n-th fix (the first included), add Gaussian
// noise of sigma metres to the UTM east and north of each kept fix (seeded by the run id).
void ModifyGps(const RunParameters& p, const std::string& run_id, Drive* drive) {
  std::vector<GpsFix> fixes;
  for (std::size_t i = 0; i < drive->gps.fixes.size(); i += p.gps_decimate) {
    fixes.push_back(drive->gps.fixes[i]);
  }
  if (p.gps_noise_m > 0) {
    std::mt19937_64 rng(std::stoull(run_id, nullptr, 16));
    std::normal_distribution<double> normal(0.0, p.gps_noise_m);
    for (std::size_t i = 0; i < fixes.size(); ++i) {
      const Eigen::Vector2d n(normal(rng), normal(rng));
      fixes[i].utm_easting_m += n.x();
      fixes[i].utm_northing_m += n.y();
    }
  }
  drive->gps.fixes = std::move(fixes);
}

// Outage windows of length L every L + 60 s, from 30 s after the first fix to 30 s before the
// last.
std::vector<solvers::TimeWindow> OutageWindows(const closed_form::GpsArrays& gps, double length_s) {
  std::vector<solvers::TimeWindow> windows;
  if (gps.size() < 2 || length_s <= 0) return windows;
  for (double s = gps.t_s.front() + 30.0; s + length_s <= gps.t_s.back() - 30.0;
       s += length_s + 60.0) {
    windows.push_back({s, s + length_s});
  }
  return windows;
}

}  // namespace

bool IsKnownParameter(const std::string& key, Pipeline pipeline) {
  return GpsStudyKeys().count(key) || cli::IsClosedFormParameter(key) ||
         (pipeline == Pipeline::kOptimised && IsJointParameter(key));
}

// ---- Evaluator ----------------------------------------------------------------------------------

struct LoadedDrive {
  std::string error;  // non-empty: every run of this drive fails with it
  Drive circles, drive;
  bool has_circles = false;
  bool has_truth = false;
  sim::Truth truth;
  // The true positions in UTM (the GPS series' projection: comparing them with tangent-plane ENU
  // would add the grid convergence, ~1.4 degrees in Boston, as a rotation error).
  std::vector<double> truth_utm_east_m, truth_utm_north_m;
  closed_form::ClosedFormResult base;  // optimised: the closed-form result at the base parameters
};

struct Evaluator::Shared {
  SweepSpec spec;
  std::vector<LoadedDrive> drives;
};

namespace {

// The truth on the run's clock and in its GPS frame: UTM minus the UTM of its first fix (as
// measured, so a run with added GPS noise has its own origin).
metrics::Truth TruthInGpsFrame(const LoadedDrive& d, const closed_form::ClosedFormResult& r) {
  metrics::Truth t;
  for (std::size_t i = 0; i < d.truth.samples.size(); ++i) {
    const sim::TruthSample& s = d.truth.samples[i];
    t.t_s.push_back(NanosToSeconds(s.time_ns - r.t0_ns));
    t.yaw_enu_rad.push_back(s.yaw_enu_rad);
    t.speed_mps.push_back(s.speed_mps);
    t.east_m.push_back(d.truth_utm_east_m[i] - r.gps.origin_easting_m);
    t.north_m.push_back(d.truth_utm_north_m[i] - r.gps.origin_northing_m);
  }
  return t;
}

// Initial magnetometer heading offset h (psi = psi_mag + h): the circular mean of GPS course
// minus magnetometer yaw over fix pairs faster than 3 m/s, h = atan2(sum sin e, sum cos e).
double InitialHeadingOffset(const closed_form::ClosedFormResult& r) {
  double s = 0, c = 0;
  for (std::size_t k = 1, i = 0; k < r.gps.size(); ++k) {
    const double dt = r.gps.t_s[k] - r.gps.t_s[k - 1];
    const double de = r.gps.east_m[k] - r.gps.east_m[k - 1];
    const double dn = r.gps.north_m[k] - r.gps.north_m[k - 1];
    if (!(dt > 0 && dt < 3 && std::hypot(de, dn) / dt > 3.0)) continue;
    const double mid = 0.5 * (r.gps.t_s[k] + r.gps.t_s[k - 1]);
    while (i + 1 < r.imu.size() && r.imu.t_s[i + 1] <= mid) ++i;
    if (i >= r.mag_yaw.calibrated_yaw_enu_rad.size()) break;
    const double e = std::atan2(dn, de) - r.mag_yaw.calibrated_yaw_enu_rad[i];
    if (!std::isfinite(e)) continue;
    s += std::sin(e);
    c += std::cos(e);
  }
  return s == 0 && c == 0 ? 0.0 : std::atan2(s, c);
}

// gps_before_s (finite): the drive's GPS at and after it removed (the held-out learning run).
void RunClosedForm(const LoadedDrive& d, const RunParameters& p, const std::string& id,
                   closed_form::ClosedFormResult* result, metrics::ClosedFormMetricsOptions* m,
                   double gps_before_s = NAN) {
  closed_form::ClosedFormOptions options;
  cli::ApplyClosedFormParameters(p.closed_form, &options, m);
  options.threads = 1;  // the sweep's worker threads already use the cores
  if (p.gps_outage_s > 0) m->outage.durations_s = {p.gps_outage_s};
  const Drive* drive = &d.drive;
  Drive modified;
  if (p.gps_decimate > 1 || p.gps_noise_m > 0) {
    modified = d.drive;
    ModifyGps(p, id, &modified);
    drive = &modified;
  }
  if (std::isfinite(gps_before_s)) {
    modified = pipeline::DriveWithGpsBefore(*drive, gps_before_s);
    drive = &modified;
  }
  closed_form::ClosedFormPipeline(options).Run(d.has_circles ? &d.circles : nullptr, *drive,
                                               result);
}

// The held-out keys of one estimator (docs/sweep.md; docs/metrics.md, "Held-out evaluation").
void AddHoldoutKeys(const pipeline::HoldoutFigures& f, KeyValues* out) {
  out->emplace_back("holdout.heading_rms_deg", FormatMetric(f.heading_rms_deg));
  out->emplace_back("holdout.speed_rmse_mps", FormatMetric(f.speed_rmse_mps));
  out->emplace_back("holdout.position_rms_m", FormatMetric(f.position_rms_m));
  for (std::size_t h = 0; h < f.drift.horizons_s.size(); ++h) {
    out->emplace_back("holdout.error_at_" + FormatMetric(f.drift.horizons_s[h]) + "s_m",
                      FormatMetric(f.drift.error_m[h]));
  }
  out->emplace_back("holdout.final_error_m", FormatMetric(f.drift.final_error_m));
}

void EvaluateClosedFormRun(const LoadedDrive& d, const RunParameters& p, const std::string& id,
                           closed_form::ClosedFormResult* r, KeyValues* out) {
  metrics::ClosedFormMetricsOptions m;
  RunClosedForm(d, p, id, r, &m);
  for (const metrics::MetricsRow& row : metrics::EvaluateClosedForm(*r, m).rows) {
    std::string metric = row.metric;
    // With gps-outage the one outage length is the parameter: "outage_60s_mean" -> "mean", so
    // runs of different lengths share a column.
    const auto cut = metric.find("s_");
    if (p.gps_outage_s > 0 && row.group == "gps_outage" && cut != std::string::npos) {
      metric = metric.substr(cut + 2);
    }
    out->emplace_back(row.group + "." + metric + "." + row.estimate, FormatMetric(row.value));
  }
  if (p.holdout_split > 0) {
    // The closed form again on the GPS before the split; judged against the GPS after it.
    const double split_s = pipeline::HoldoutSplitTime(r->imu.t_s, p.holdout_split);
    closed_form::ClosedFormResult learning;
    metrics::ClosedFormMetricsOptions unused;
    RunClosedForm(d, p, id, &learning, &unused, split_s);
    AddHoldoutKeys(
        pipeline::HoldoutFiguresOf(learning.imu.t_s, learning.DeadReckoningYawSeries(),
                                   learning.imu.t_s, learning.forward_velocity.speed_mps,
                                   pipeline::ClosedFormHoldoutTrack(*r, learning, split_s),
                                   r->gps_velocity, split_s, m),
        out);
  }
  if (!d.has_truth) return;
  const metrics::Truth truth = TruthInGpsFrame(d, *r);
  AddTruthMetrics(
      metrics::AgainstTruth(truth, r->imu.t_s, r->complementary.yaw_enu_rad,
                            r->forward_velocity.speed_mps, r->dead_reckoning.east_aligned_m,
                            r->dead_reckoning.north_aligned_m),
      out);
  for (const metrics::ConstantError& e : metrics::ClosedFormConstantErrors(*r, d.truth)) {
    out->emplace_back("error." + e.name + (e.unit == "-" ? "" : "_" + e.unit),
                      FormatMetric(e.error()));
  }
}

double EvaluateOptimisedRun(const LoadedDrive& d, const RunParameters& p, const std::string& id,
                            closed_form::ClosedFormResult* buffer, KeyValues* out) {
  // The closed-form result gives the smoother its inputs (calibrated magnetometer yaw, stops,
  // GPS in metres); it is shared unless this run changes it.
  const closed_form::ClosedFormResult* r = &d.base;
  if (!p.closed_form.empty() || p.gps_decimate > 1 || p.gps_noise_m > 0) {
    metrics::ClosedFormMetricsOptions m;
    RunClosedForm(d, p, id, buffer, &m);
    r = buffer;
  }
  solvers::JointSmootherOptions o;
  o.compute_covariance = false;
  o.heading_offset_initial_rad = InitialHeadingOffset(*r);
  for (const auto& [key, value] : p.joint) {
    if (!SetJointOption(key, value, &o)) throw Error("unknown parameter '" + key + "'");
  }
  o.mag_sample_interval_s = r->imu.median_dt_s > 0 ? r->imu.median_dt_s : 0.025;
  const std::vector<solvers::TimeWindow> outages = OutageWindows(r->gps, p.gps_outage_s);
  // Held out: this run's solve withholds every fix from the split on (holdout.* judge it there;
  // the outage.* and joint.gps_rms_m figures leave those fixes out).
  const double split_s =
      p.holdout_split > 0 ? pipeline::HoldoutSplitTime(r->imu.t_s, p.holdout_split) : NAN;
  std::vector<solvers::TimeWindow> withheld_windows = outages;
  if (std::isfinite(split_s)) withheld_windows.push_back({split_s, r->imu.t_s.back() + 1.0});
  if (!withheld_windows.empty()) {
    o.gps_mode = solvers::GpsMode::kOutages;
    o.outages = withheld_windows;
  }
  solvers::JointSmootherInput input;
  input.time_s = r->imu.t_s;
  input.gyro_z_radps = r->imu.gyro_z_radps;
  input.forward_accel_mps2 = r->imu.accel_x_mps2;
  input.mag_yaw_enu_rad = r->mag_yaw.calibrated_yaw_enu_rad;
  input.stationary = r->stationary.stationary;
  input.lateral_accel_mps2 = r->imu.accel_y_mps2;
  input.gyro_x_radps = r->imu.gyro_x_radps;
  input.gyro_y_radps = r->imu.gyro_y_radps;
  for (std::size_t i = 0; i < r->gps.size(); ++i) {
    input.gps.push_back({r->gps.t_s[i], {r->gps.east_m[i], r->gps.north_m[i]}, 1.0});
  }
  const solvers::JointSmootherResult j = solvers::SmoothDrive(input, o);
  out->emplace_back("joint.iterations", std::to_string(j.summary.iterations.size()));
  out->emplace_back("joint.converged",
                    j.summary.termination_type == ceres::CONVERGENCE ? "1" : "0");
  out->emplace_back("joint.final_cost", FormatMetric(j.summary.final_cost));
  out->emplace_back("joint.heading_offset_deg", FormatMetric(j.heading_offset_rad * 180.0 / M_PI));
  // RMS of |p(t_k) + b_k - g_k| over the fixes the smoother used (b_k its GPS error state, 0
  // without them); error at withheld fixes in outages (the position against the truth on
  // simulated drives, else what the GPS would read against the withheld fixes).
  const metrics::Truth truth = d.has_truth ? TruthInGpsFrame(d, *r) : metrics::Truth{};
  double used_sq = 0, outage_sum = 0, outage_max = 0;
  std::size_t used = 0, withheld = 0;
  for (const solvers::PlanarGpsFix& g : input.gps) {
    const bool inside = std::any_of(outages.begin(), outages.end(), [&](const auto& w) {
      return g.time_s >= w.start_s && g.time_s < w.end_s;
    });
    if (!inside && g.time_s >= split_s) continue;  // held out (never true for a NaN split)
    if (!inside) {
      used_sq += j.GpsFixResidual(g).squaredNorm();
      ++used;
      continue;
    }
    // Against the truth at the fix's instant, else against the withheld fix itself.
    Eigen::Vector2d error_m = j.GpsFixResidual(g);
    if (d.has_truth && !truth.t_s.empty()) {
      const auto it = std::lower_bound(truth.t_s.begin(), truth.t_s.end(), g.time_s);
      const std::size_t k = std::min<std::size_t>(it - truth.t_s.begin(), truth.t_s.size() - 1);
      error_m = j.PositionAt(g.time_s) - Eigen::Vector2d(truth.east_m[k], truth.north_m[k]);
    }
    const double error = error_m.norm();
    outage_sum += error;
    outage_max = std::max(outage_max, error);
    ++withheld;
  }
  out->emplace_back("joint.gps_rms_m", FormatMetric(used ? std::sqrt(used_sq / used) : NAN));
  if (std::isfinite(split_s)) {
    pipeline::HoldoutTrack track;
    for (const solvers::PlanarGpsFix& g : input.gps) {
      if (g.time_s < split_s) continue;
      const Eigen::Vector2d q = j.GpsReadingAt(g.time_s);
      track.t_s.push_back(g.time_s);
      track.east_m.push_back(q.x());
      track.north_m.push_back(q.y());
      track.gps_east_m.push_back(g.enu_m.x());
      track.gps_north_m.push_back(g.enu_m.y());
      track.error_m.push_back((q - g.enu_m).norm());
    }
    AddHoldoutKeys(pipeline::HoldoutFiguresOf(j.keyframe_time_s, signal::Unwrap(j.yaw_enu_rad),
                                              j.keyframe_time_s, j.speed_mps, track,
                                              r->gps_velocity, split_s, {}),
                   out);
  }
  if (!outages.empty()) {
    out->emplace_back("outage.mean_error_m", FormatMetric(withheld ? outage_sum / withheld : NAN));
    out->emplace_back("outage.max_error_m", FormatMetric(withheld ? outage_max : NAN));
  }
  if (d.has_truth) {
    std::vector<double> east, north;
    for (const Eigen::Vector2d& q : j.position_enu_m) {
      east.push_back(q.x());
      north.push_back(q.y());
    }
    AddTruthMetrics(
        metrics::AgainstTruth(truth, j.keyframe_time_s, j.yaw_enu_rad, j.speed_mps, east, north),
        out);
  }
  return j.summary.total_time_in_seconds;
}

}  // namespace

Evaluator::Evaluator(const SweepSpec& spec, const LoadingOptions& loading)
    : shared_(std::make_unique<Shared>()) {
  shared_->spec = spec;
  shared_->drives.resize(spec.drives.size());
  for (std::size_t i = 0; i < spec.drives.size(); ++i) {
    const DriveSpec& s = spec.drives[i];
    LoadedDrive& d = shared_->drives[i];
    try {
      if (!s.calibration.empty()) {
        d.circles = LoadDrive(s.calibration, loading.calibration);
        d.has_circles = true;
      }
      d.drive = LoadDrive(s.logs, loading.drive);
      if (!s.truth_csv.empty()) {
        d.truth = ReadTruth(s.truth_csv, s.truth_gps_csv);
        d.has_truth = true;
        const sim::TruthConstants& c = d.truth.constants;
        const LocalEnu enu(c.origin_latitude_deg, c.origin_longitude_deg, c.origin_altitude_m);
        for (const sim::TruthSample& t : d.truth.samples) {
          const Eigen::Vector3d lla = enu.Reverse(t.position_enu_m);
          const UtmCoordinate utm = LatLonToUtm(lla.x(), lla.y());
          d.truth_utm_east_m.push_back(utm.easting_m);
          d.truth_utm_north_m.push_back(utm.northing_m);
        }
      }
      if (spec.pipeline == Pipeline::kOptimised) {
        RunParameters p = Split(spec.base);
        p.joint.clear();
        metrics::ClosedFormMetricsOptions m;
        RunClosedForm(d, p, "0", &d.base, &m);
      }
    } catch (const std::exception& e) {
      d.error = std::string("drive ") + s.name + ": " + e.what();
    }
  }
}

Evaluator::~Evaluator() = default;

RunRecord Evaluator::Evaluate(const Run& run, closed_form::ClosedFormResult* buffer) const {
  RunRecord record;
  record.id = run.id;
  const auto start = Clock::now();
  try {
    const LoadedDrive& d = shared_->drives.at(run.drive);
    if (!d.error.empty()) throw Error(d.error);
    const RunParameters p = Split(Merge(shared_->spec.base, run.values));
    KeyValues metrics;
    if (shared_->spec.pipeline == Pipeline::kClosedForm) {
      EvaluateClosedFormRun(d, p, run.id, buffer, &metrics);
    } else {
      record.solver_s = EvaluateOptimisedRun(d, p, run.id, buffer, &metrics);
    }
    for (auto& kv : metrics) {
      if (Wanted(shared_->spec.metrics, kv.first)) record.metrics.push_back(std::move(kv));
    }
    record.status = "ok";
  } catch (const std::exception& e) {
    record.status = "failed";
    record.error = e.what();
    record.metrics.clear();
  }
  record.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return record;
}

}  // namespace nav::sweep
