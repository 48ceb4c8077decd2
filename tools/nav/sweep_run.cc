// Sweep execution: the evaluator (closed-form pipeline or joint smoother per run), the local
// thread pool with append-only fsync'ed records, the merge into results.csv and summary.csv, and
// the Slurm array submission (docs/sweep.md).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "closed_form_options.h"
#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/geo/geodesy.h"
#include "nav/io/load.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/metrics/sim_truth.h"
#include "nav/signal/signal.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/comparison.h"
#include "nav/solvers/joint_smoother.h"
#include "sweep.h"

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
      solvers::CheckHoldoutSplit(p.holdout_split);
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

std::string Format(double value) {
  if (!std::isfinite(value)) return "nan";
  char text[32];
  std::snprintf(text, sizeof(text), "%.9g", value);
  return text;
}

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
  out->emplace_back("truth.heading_rms_deg", Format(m.heading_rms_deg));
  out->emplace_back("truth.speed_rmse_mps", Format(m.speed_rmse_mps));
  out->emplace_back("truth.position_rms_m", Format(m.position_rms_m));
  out->emplace_back("truth.position_final_m", Format(m.position_final_m));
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
    modified = solvers::DriveWithGpsBefore(*drive, gps_before_s);
    drive = &modified;
  }
  closed_form::ClosedFormPipeline(options).Run(d.has_circles ? &d.circles : nullptr, *drive,
                                               result);
}

// The held-out keys of one estimator (docs/sweep.md; docs/metrics.md, "Held-out evaluation").
void AddHoldoutKeys(const solvers::HoldoutFigures& f, KeyValues* out) {
  out->emplace_back("holdout.heading_rms_deg", Format(f.heading_rms_deg));
  out->emplace_back("holdout.speed_rmse_mps", Format(f.speed_rmse_mps));
  out->emplace_back("holdout.position_rms_m", Format(f.position_rms_m));
  for (std::size_t h = 0; h < f.drift.horizons_s.size(); ++h) {
    out->emplace_back("holdout.error_at_" + Format(f.drift.horizons_s[h]) + "s_m",
                      Format(f.drift.error_m[h]));
  }
  out->emplace_back("holdout.final_error_m", Format(f.drift.final_error_m));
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
    out->emplace_back(row.group + "." + metric + "." + row.estimate, Format(row.value));
  }
  if (p.holdout_split > 0) {
    // The closed form again on the GPS before the split; judged against the GPS after it.
    const double split_s = solvers::HoldoutSplitTime(r->imu.t_s, p.holdout_split);
    closed_form::ClosedFormResult learning;
    metrics::ClosedFormMetricsOptions unused;
    RunClosedForm(d, p, id, &learning, &unused, split_s);
    AddHoldoutKeys(solvers::HoldoutFiguresOf(learning.imu.t_s, learning.DeadReckoningYawSeries(),
                                             learning.imu.t_s, learning.forward_velocity.speed_mps,
                                             solvers::ClosedFormHoldoutTrack(*r, learning, split_s),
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
    out->emplace_back("error." + e.name + (e.unit == "-" ? "" : "_" + e.unit), Format(e.error()));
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
      p.holdout_split > 0 ? solvers::HoldoutSplitTime(r->imu.t_s, p.holdout_split) : NAN;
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
  out->emplace_back("joint.final_cost", Format(j.summary.final_cost));
  out->emplace_back("joint.heading_offset_deg", Format(j.heading_offset_rad * 180.0 / M_PI));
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
  out->emplace_back("joint.gps_rms_m", Format(used ? std::sqrt(used_sq / used) : NAN));
  if (std::isfinite(split_s)) {
    solvers::HoldoutTrack track;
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
    AddHoldoutKeys(solvers::HoldoutFiguresOf(j.keyframe_time_s, signal::Unwrap(j.yaw_enu_rad),
                                             j.keyframe_time_s, j.speed_mps, track, r->gps_velocity,
                                             split_s, {}),
                   out);
  }
  if (!outages.empty()) {
    out->emplace_back("outage.mean_error_m", Format(withheld ? outage_sum / withheld : NAN));
    out->emplace_back("outage.max_error_m", Format(withheld ? outage_max : NAN));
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

// ---- Execution ----------------------------------------------------------------------------------

namespace {

// Set by SIGINT/SIGTERM while a sweep runs (a signal handler can only touch such a flag).
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void OnStopSignal(int) { g_stop_signal = 1; }

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Writes `text` to path atomically: a temporary file in the same folder, fsync, rename.
void WriteAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw FileError(tmp, "cannot create");
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) &&
                  ::fsync(fd) == 0;
  ::close(fd);
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) throw FileError(path, "cannot write");
}

// out_dir/loading.args: the loading options of the sweep in out_dir, one argument a line. A
// folder whose sweep exists (`existing`) was loaded with the recorded options (none when the file
// is absent); another set is an error, so that one sweep's runs all load the logs alike.
void RecordLoadingArgs(const std::string& out_dir, const std::vector<std::string>& args,
                       bool existing) {
  const std::string path = (fs::path(out_dir) / "loading.args").string();
  std::string text;
  for (const std::string& arg : args) text += arg + "\n";
  const std::string recorded = fs::exists(path) ? ReadFile(path) : "";
  if (existing && recorded != text) {
    throw FileError(path, "the folder's sweep loaded its logs with other options (" +
                              (recorded.empty() ? std::string("none") : recorded) +
                              "): give the same loading options or use a new --out");
  }
  if (!existing && !text.empty()) WriteAtomically(path, text);
}

// `text` in single quotes for sh ('\'' for a quote inside).
std::string ShellQuoted(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string PartPath(const std::string& out_dir, const Slice& s) {
  return (fs::path(out_dir) / "parts" /
          ("part-" + std::to_string(s.index) + "-of-" + std::to_string(s.count) + ".tsv"))
      .string();
}

// Every complete record of every part file (a line cut short by a kill has no newline: ignored).
std::map<std::string, RunRecord> ReadRecords(const std::string& out_dir) {
  std::map<std::string, RunRecord> records;
  const fs::path parts = fs::path(out_dir) / "parts";
  if (!fs::is_directory(parts)) return records;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(parts)) {
    if (entry.path().extension() == ".tsv") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    const std::string text = ReadFile(file.string());
    std::size_t start = 0;
    for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1) {
      RunRecord r;
      if (ParseRecord(text.substr(start, end - start), &r)) records.emplace(r.id, std::move(r));
    }
  }
  return records;
}

// Opens the slice's part file for appending, first cutting a partial last line.
int OpenPart(const std::string& path) {
  const std::string text = fs::exists(path) ? ReadFile(path) : "";
  const std::size_t keep = text.empty() ? 0 : text.rfind('\n') + 1;  // npos + 1 == 0
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd < 0) throw FileError(path, "cannot open for appending");
  if (keep != text.size() && ::ftruncate(fd, static_cast<off_t>(keep)) != 0) {
    ::close(fd);
    throw FileError(path, "cannot cut the partial last record");
  }
  return fd;
}

void PrintProgress(std::size_t done, std::size_t failed, std::size_t total, double elapsed_s,
                   bool final) {
  const double rate = elapsed_s > 0 ? done / elapsed_s : 0.0;
  const double remaining = rate > 0 ? (total - done) / rate : NAN;
  char line[160];
  std::snprintf(line, sizeof(line), "\r%zu/%zu runs done, %zu failed, %.1f runs/s, %s remaining   ",
                done, total, failed, rate,
                std::isfinite(remaining)
                    ? (std::to_string(static_cast<long>(std::ceil(remaining))) + " s").c_str()
                    : "? s");
  std::cerr << line << (final ? "\n" : "") << std::flush;
}

}  // namespace

ExecuteSummary Execute(const SweepSpec& spec, const std::string& out_dir,
                       const ExecuteOptions& options) {
  fs::create_directories(fs::path(out_dir) / "parts");
  const std::string spec_copy = (fs::path(out_dir) / "sweep.spec").string();
  std::map<std::string, RunRecord> finished = ReadRecords(out_dir);
  const bool existing = fs::exists(spec_copy);
  if (existing) {
    if (ReadFile(spec_copy) != spec.text) {
      throw FileError(spec_copy, "the folder holds another sweep (its spec differs from " +
                                     spec.path + "): use a new --out");
    }
  }
  RecordLoadingArgs(out_dir, options.loading.args, existing);
  if (!existing) WriteAtomically(spec_copy, spec.text);
  if (!options.resume && !finished.empty()) {
    throw Error(out_dir + " already holds " + std::to_string(finished.size()) +
                " finished runs: continue with --resume or use a new --out");
  }
  ExecuteSummary summary;
  std::vector<Run> todo;
  for (Run& run : GenerateRuns(spec)) {
    if (run.index % options.slice.count != options.slice.index) continue;
    ++summary.total;
    if (finished.count(run.id)) {
      ++summary.skipped;
    } else {
      todo.push_back(std::move(run));
    }
  }
  if (todo.empty()) return summary;

  // Ctrl-C / SIGTERM from here on (loading included) stop the sweep between runs.
  g_stop_signal = 0;
  struct sigaction action = {}, old_int = {}, old_term = {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, &old_int);
  ::sigaction(SIGTERM, &action, &old_term);
  const Evaluator evaluator(spec, options.loading);
  const std::string part = PartPath(out_dir, options.slice);
  const int fd = OpenPart(part);

  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::string write_error;
  const auto start = Clock::now();
  const auto worker = [&] {
    closed_form::ClosedFormResult buffer;  // reused by this worker's runs
    while (!g_stop_signal) {
      const std::size_t i = next++;
      if (i >= todo.size()) return;
      const RunRecord record = evaluator.Evaluate(todo[i], &buffer);
      const std::string line = FormatRecord(record);
      const std::lock_guard<std::mutex> lock(mutex);
      // One write of the whole line, then fsync: a record is either complete or cut (ignored).
      if (::write(fd, line.data(), line.size()) != static_cast<ssize_t>(line.size()) ||
          ::fsync(fd) != 0) {
        write_error = "cannot append to " + part;
        g_stop_signal = 1;
        return;
      }
      ++summary.done;
      if (record.status != "ok") ++summary.failed;
    }
  };
  const int jobs = options.jobs > 0
                       ? options.jobs
                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(jobs, static_cast<int>(todo.size())); ++t) {
    threads.emplace_back(worker);
  }
  std::atomic<bool> finished_all{false};
  std::thread progress([&] {
    while (!finished_all && options.progress) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      const std::lock_guard<std::mutex> lock(mutex);
      PrintProgress(summary.done, summary.failed, todo.size(),
                    std::chrono::duration<double>(Clock::now() - start).count(), false);
    }
  });
  for (std::thread& t : threads) t.join();
  finished_all = true;
  progress.join();
  if (options.progress) {
    PrintProgress(summary.done, summary.failed, todo.size(),
                  std::chrono::duration<double>(Clock::now() - start).count(), true);
  }
  ::close(fd);
  summary.interrupted = g_stop_signal && summary.done < todo.size();
  ::sigaction(SIGINT, &old_int, nullptr);
  ::sigaction(SIGTERM, &old_term, nullptr);
  if (!write_error.empty()) throw Error(write_error);
  return summary;
}

// ---- Merge and summary --------------------------------------------------------------------------

namespace {

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

double ToDouble(const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    return used == text.size() ? v : NAN;
  } catch (const std::exception&) {
    return NAN;
  }
}

struct Row {
  const Run* run;
  std::map<std::string, double> metrics;
};

// Effect of parameter p on metric m:
//   grid: main effect, max_v mean(m | p = v) - min_v mean(m | p = v) over all runs;
//   oat:  the same over the runs with every other parameter at its base value;
//   lhs:  first-order index S = Var(E[m | p]) / Var(m), E[m | p] estimated in sqrt(n) bins of
//         runs sorted by p (by value for non-numeric parameters), bias-corrected below.
double Effect(const SweepSpec& spec, const std::vector<Row>& rows, std::size_t p,
              const std::string& metric) {
  std::vector<std::pair<std::string, double>> samples;  // parameter value, metric
  for (const Row& row : rows) {
    const auto it = row.metrics.find(metric);
    if (it == row.metrics.end() || !std::isfinite(it->second)) continue;
    bool others_at_base = true;
    for (std::size_t q = 0; q < spec.vary.size(); ++q) {
      if (q != p && row.run->values[q].second != spec.vary[q].base) others_at_base = false;
    }
    if (spec.design == Design::kOneAtATime && !others_at_base) continue;
    samples.emplace_back(row.run->values[p].second, it->second);
  }
  if (samples.size() < 2) return NAN;
  std::vector<std::vector<double>> groups;
  const bool numeric = std::all_of(samples.begin(), samples.end(),
                                   [](const auto& s) { return std::isfinite(ToDouble(s.first)); });
  if (spec.design == Design::kLatinHypercube && numeric) {
    std::sort(samples.begin(), samples.end(),
              [](const auto& a, const auto& b) { return ToDouble(a.first) < ToDouble(b.first); });
    const std::size_t bins = std::max<std::size_t>(2, std::sqrt(samples.size()));
    groups.resize(bins);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      groups[i * bins / samples.size()].push_back(samples[i].second);
    }
  } else {
    std::map<std::string, std::vector<double>> by_value;
    for (const auto& s : samples) by_value[s.first].push_back(s.second);
    for (auto& [value, group] : by_value) groups.push_back(std::move(group));
  }
  std::vector<double> means;
  double total = 0;
  for (const auto& g : groups) {
    double sum = 0;
    for (double v : g) sum += v;
    means.push_back(g.empty() ? NAN : sum / g.size());
  }
  for (const auto& s : samples) total += s.second;
  if (spec.design != Design::kLatinHypercube) {
    const auto [lo, hi] = std::minmax_element(means.begin(), means.end());
    return *hi - *lo;
  }
  // Bias-corrected (epsilon squared): (SS_between - (k - 1) MS_within) / SS_total with
  // MS_within = SS_within / (n - k); the raw ratio SS_between / SS_total of an irrelevant
  // parameter is about (k - 1) / (n - 1), not 0. Clamped at 0.
  const double n = static_cast<double>(samples.size()), k = static_cast<double>(groups.size());
  const double mean = total / n;
  double ss_total = 0, ss_between = 0;
  for (const auto& s : samples) ss_total += (s.second - mean) * (s.second - mean);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    ss_between += groups[g].size() * (means[g] - mean) * (means[g] - mean);
  }
  if (!(ss_total > 0) || n <= k) return 0.0;
  const double ms_within = (ss_total - ss_between) / (n - k);
  return std::max(0.0, (ss_between - (k - 1) * ms_within) / ss_total);
}

}  // namespace

std::size_t Collect(const std::string& out_dir) {
  const std::string spec_copy = (fs::path(out_dir) / "sweep.spec").string();
  if (!fs::exists(spec_copy)) throw FileError(spec_copy, "no sweep here (no sweep.spec)");
  const SweepSpec spec = ParseSpecText(ReadFile(spec_copy), spec_copy);
  const std::vector<Run> runs = GenerateRuns(spec);
  const std::map<std::string, RunRecord> records = ReadRecords(out_dir);
  std::vector<std::string> metric_names;
  std::set<std::string> known;
  for (const Run& run : runs) {
    const auto it = records.find(run.id);
    if (it == records.end()) continue;
    for (const auto& kv : it->second.metrics) {
      if (known.insert(kv.first).second) metric_names.push_back(kv.first);
    }
  }
  std::ostringstream csv;
  csv << "run,id,drive,status,error,wall_s,solver_s";
  for (const ParameterSpec& p : spec.vary) csv << ",p." << p.key;
  for (const std::string& m : metric_names) csv << ",m." << m;
  csv << "\n";
  std::size_t missing = 0;
  std::vector<Row> rows;
  for (const Run& run : runs) {
    const auto it = records.find(run.id);
    const RunRecord* r = it == records.end() ? nullptr : &it->second;
    missing += r == nullptr;
    char times[64] = "nan,nan";
    if (r) std::snprintf(times, sizeof(times), "%.3f,%.3f", r->wall_s, r->solver_s);
    csv << run.index << "," << run.id << "," << CsvField(spec.drives[run.drive].name) << ","
        << (r ? r->status : "missing") << "," << CsvField(r ? r->error : "") << "," << times;
    for (const auto& kv : run.values) csv << "," << CsvField(kv.second);
    std::map<std::string, std::string> values;
    if (r) values.insert(r->metrics.begin(), r->metrics.end());
    for (const std::string& m : metric_names) {
      csv << "," << (values.count(m) ? values[m] : "");
    }
    csv << "\n";
    if (r && r->status == "ok") {
      Row row{&run, {}};
      for (const auto& [name, text] : values) row.metrics[name] = ToDouble(text);
      rows.push_back(std::move(row));
    }
  }
  WriteAtomically((fs::path(out_dir) / "results.csv").string(), csv.str());

  const char* method = spec.design == Design::kGrid         ? "main-effect-range"
                       : spec.design == Design::kOneAtATime ? "range-others-at-base"
                                                            : "first-order-index";
  std::ostringstream summary;
  summary << "metric,parameter,method,effect,rank\n";
  for (const std::string& m : metric_names) {
    std::vector<std::pair<double, std::size_t>> effects;
    for (std::size_t p = 0; p < spec.vary.size(); ++p) {
      effects.emplace_back(Effect(spec, rows, p, m), p);
    }
    std::stable_sort(effects.begin(), effects.end(), [](const auto& a, const auto& b) {
      return std::isfinite(a.first) && (!std::isfinite(b.first) || a.first > b.first);
    });
    // Rank 1 = largest effect; equal effects share a rank (1 + the number strictly larger).
    for (std::size_t k = 0, rank = 1; k < effects.size(); ++k) {
      if (k > 0 && !(Format(effects[k].first) == Format(effects[k - 1].first))) rank = k + 1;
      summary << CsvField(m) << "," << spec.vary[effects[k].second].key << "," << method << ","
              << Format(effects[k].first) << "," << rank << "\n";
    }
  }
  WriteAtomically((fs::path(out_dir) / "summary.csv").string(), summary.str());
  return missing;
}

// ---- Slurm --------------------------------------------------------------------------------------

std::string SubmitSlurm(const SweepSpec& spec, const std::string& out_dir,
                        const SlurmOptions& options) {
  const std::size_t runs = GenerateRuns(spec).size();
  const std::size_t tasks =
      std::max<std::size_t>(1, options.tasks > 0 ? options.tasks : std::min<std::size_t>(runs, 64));
  const fs::path out = fs::absolute(out_dir);
  fs::create_directories(out / "slurm");
  fs::create_directories(out / "parts");
  const std::string spec_copy = (out / "sweep.spec").string();
  const bool existing = fs::exists(spec_copy);
  if (existing && ReadFile(spec_copy) != spec.text) {
    throw FileError(spec_copy, "the folder holds another sweep: use a new --out");
  }
  RecordLoadingArgs(out.string(), options.loading_args, existing);
  WriteAtomically(spec_copy, spec.text);
  std::string loading;
  for (const std::string& arg : options.loading_args) loading += " " + ShellQuoted(arg);
  const std::string spec_path = fs::absolute(spec.path).string();
  std::ostringstream script;
  script << "#!/bin/sh\n"
         << "#SBATCH --job-name=nav-sweep\n"
         << "#SBATCH --array=0-" << tasks - 1 << "\n"
         << "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n"
         << "#SBATCH --output=" << (out / "slurm" / "task-%a.log").string() << "\n"
         << "# Each task runs its slice of the sweep into parts/part-<i>-of-" << tasks
         << ".tsv; --resume makes a requeued task skip the runs it already finished.\n"
         << "exec '" << options.nav_binary << "' sweep --spec '" << spec_path << "' --out '"
         << out.string() << "' --slice \"${SLURM_ARRAY_TASK_ID}/" << tasks
         << "\" --jobs 1 --resume --no-progress" << loading << "\n";
  const std::string script_path = (out / "slurm" / "sweep.sbatch").string();
  WriteAtomically(script_path, script.str());
  const std::string command = "sbatch --parsable " + std::string(options.wait ? "--wait " : "") +
                              options.sbatch_args + " '" + script_path + "' 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) throw Error("cannot run sbatch");
  std::string output;
  char buffer[256];
  while (std::fgets(buffer, sizeof(buffer), pipe)) output += buffer;
  const int status = ::pclose(pipe);
  if (status != 0) throw Error("sbatch failed (" + command + "): " + output);
  return output;
}

}  // namespace nav::sweep
