#include "convert.h"

#include <cmath>
#include <cstdint>
#include <utility>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "nav/metrics/closed_form_metrics.h"

namespace nav::python {

namespace {

// An angle in [-pi, pi], as the output files write yaw (docs/formats/outputs.md).
double WrapToPi(double angle_rad) { return std::remainder(angle_rad, 2.0 * M_PI); }

template <typename T>
py::array Owned(std::vector<T>&& values) {
  auto* owner = new std::vector<T>(std::move(values));
  py::capsule free_owner(owner, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>({static_cast<py::ssize_t>(owner->size())}, {sizeof(T)}, owner->data(),
                        free_owner);
}

py::array Copied(const std::vector<double>& values) { return Owned(std::vector<double>(values)); }

// Seconds from `origin_ns` of each time.
template <typename Item>
std::vector<double> SecondsFrom(const std::vector<Item>& items, TimeNs origin_ns) {
  std::vector<double> t(items.size());
  for (std::size_t i = 0; i < items.size(); ++i)
    t[i] = NanosToSeconds(items[i].time_ns - origin_ns);
  return t;
}

template <typename Item>
py::array TimesNs(const std::vector<Item>& items) {
  std::vector<std::int64_t> t(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) t[i] = items[i].time_ns;
  return Owned(std::move(t));
}

// One column of `items`, by a getter.
template <typename Item, typename Get>
py::array Column(const std::vector<Item>& items, Get get) {
  std::vector<double> values(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) values[i] = get(items[i]);
  return Owned(std::move(values));
}

TimeNs DriveOrigin(const Drive& drive) {
  if (!drive.imu.empty()) return drive.imu.samples.front().time_ns;
  return drive.gps.empty() ? 0 : drive.gps.fixes.front().time_ns;
}

// name -> [row values...] of string / number columns, for small tables.
py::dict MetricsRows(const std::vector<metrics::MetricsRow>& rows) {
  py::list group, metric, estimate, value, unit;
  for (const auto& r : rows) {
    group.append(r.group), metric.append(r.metric), estimate.append(r.estimate);
    value.append(r.value), unit.append(r.unit);
  }
  py::dict d;
  d["group"] = group, d["metric"] = metric, d["estimate"] = estimate, d["value"] = value;
  d["unit"] = unit;
  return d;
}

// The closed-form series, as nav closed-form writes them (metrics/closed_form_output.cc).
py::dict ClosedFormSeries(closed_form::ClosedFormResult& r) {
  py::dict series;
  if (r.calibrated) {
    auto& c = r.calibration;
    py::dict t;
    t["t_s"] = Copied(r.circles.t_s);
    t["mag_x_raw_T"] = Copied(r.circles.mag_x_tesla);
    t["mag_y_raw_T"] = Copied(r.circles.mag_y_tesla);
    t["mag_x_hard_iron_T"] = OwnedArray(std::move(c.hard_iron.x_tesla));
    t["mag_y_hard_iron_T"] = OwnedArray(std::move(c.hard_iron.y_tesla));
    t["mag_x_calibrated_T"] = OwnedArray(std::move(c.soft_iron.x_tesla));
    t["mag_y_calibrated_T"] = OwnedArray(std::move(c.soft_iron.y_tesla));
    series["calibration"] = t;
  }
  if (r.imu.size() < 2) return series;
  const py::array t_s = Copied(r.imu.t_s);  // one buffer shared by the tables below
  py::dict yaw;
  yaw["t_s"] = t_s;
  yaw["yaw_mag_raw_rad"] = OwnedArray(std::move(r.mag_yaw.raw_yaw_enu_rad));
  yaw["yaw_mag_calibrated_rad"] = OwnedArray(std::move(r.mag_yaw.calibrated_yaw_enu_rad));
  yaw["yaw_gyro_rad"] = OwnedArray(std::move(r.gyro_yaw_rad));
  yaw["yaw_complementary_rad"] = OwnedArray(std::move(r.complementary.yaw_enu_rad));
  yaw["cf_gyro_part_rad"] = OwnedArray(std::move(r.complementary.gyro_part_rad));
  yaw["cf_mag_part_rad"] = OwnedArray(std::move(r.complementary.mag_part_rad));
  yaw["yaw_onboard_rad"] = OwnedArray(std::move(r.onboard_yaw_rad));
  series["yaw"] = yaw;
  auto& v = r.forward_velocity;
  std::vector<double> stationary(r.stationary.stationary.begin(), r.stationary.stationary.end());
  const py::array speed = Copied(v.speed_mps);
  py::dict fv;
  fv["t_s"] = t_s;
  fv["accel_x_mps2"] = Copied(r.imu.accel_x_mps2);
  fv["accel_aligned_mps2"] = OwnedArray(std::move(v.accel_aligned_mps2));
  fv["accel_corrected_mps2"] = OwnedArray(std::move(v.accel_corrected_mps2));
  fv["speed_raw_mps"] = OwnedArray(std::move(v.speed_raw_mps));
  fv["speed_offset_removed_mps"] = OwnedArray(std::move(v.speed_offset_mps));
  fv["speed_mps"] = speed;
  fv["stationary"] = OwnedArray(std::move(stationary));
  fv["accel_x_std_mps2"] = OwnedArray(std::move(r.stationary.accel_std_mps2));
  fv["gyro_std_radps"] = OwnedArray(std::move(r.stationary.gyro_std_radps));
  fv["gps_speed_mps"] = OwnedArray(std::move(r.stationary.gps_speed_mps));
  series["forward_velocity"] = fv;
  py::dict gps;
  gps["t_s"] = OwnedArray(std::move(r.gps.t_s));
  gps["east_m"] = OwnedArray(std::move(r.gps.east_m));
  gps["north_m"] = OwnedArray(std::move(r.gps.north_m));
  series["gps"] = gps;
  py::dict gv;
  gv["t_s"] = OwnedArray(std::move(r.gps_velocity.t_s));
  gv["speed_mps"] = OwnedArray(std::move(r.gps_velocity.speed_mps));
  gv["course_enu_rad"] = OwnedArray(std::move(r.gps_velocity.course_enu_rad));
  gv["dt_s"] = OwnedArray(std::move(r.gps_velocity.dt_s));
  series["gps_velocity"] = gv;
  py::dict lateral;
  lateral["t_s"] = t_s;
  lateral["omega_radps"] = Copied(r.imu.gyro_z_radps);
  lateral["speed_mps"] = speed;
  lateral["omega_xdot_mps2"] = OwnedArray(std::move(r.lateral.omega_xdot_mps2));
  lateral["y_obs_mps2"] = Copied(r.imu.accel_y_mps2);
  lateral["omega_dot_radps2"] = OwnedArray(std::move(r.lateral.omega_dot_radps2));
  lateral["x_c_sample_m"] = OwnedArray(std::move(r.lever_arm.x_c_samples_m));
  series["lateral"] = lateral;
  auto& dr = r.dead_reckoning;
  py::dict d;
  d["t_s"] = t_s;
  d["ve_mps"] = OwnedArray(std::move(dr.ve_mps));
  d["vn_mps"] = OwnedArray(std::move(dr.vn_mps));
  d["east_m"] = OwnedArray(std::move(dr.east_m));
  d["north_m"] = OwnedArray(std::move(dr.north_m));
  d["east_aligned_m"] = OwnedArray(std::move(dr.east_aligned_m));
  d["north_aligned_m"] = OwnedArray(std::move(dr.north_aligned_m));
  series["dead_reckoning"] = d;
  return series;
}

// One estimate with its 95 % interval (NaN where none).
void AddEstimate(py::dict& table, const std::string& source, const std::string& name,
                 const std::string& unit, double value, double sigma, double low, double high) {
  table["source"].cast<py::list>().append(source);
  table["name"].cast<py::list>().append(name);
  table["unit"].cast<py::list>().append(unit);
  table["value"].cast<py::list>().append(value);
  table["sigma"].cast<py::list>().append(sigma);
  table["ci95_low"].cast<py::list>().append(low);
  table["ci95_high"].cast<py::list>().append(high);
}

py::dict EstimateTable() {
  py::dict table;
  for (const char* name : {"source", "name", "unit", "value", "sigma", "ci95_low", "ci95_high"}) {
    table[name] = py::list();
  }
  return table;
}

py::dict MagObject(const solvers::MagCalibrationResult<2>& mag) {
  py::dict m;
  m["fit_type"] = solvers::MagFitTypeName(mag.fit_type);
  m["hard_iron_tesla"] =
      std::vector<double>{mag.calibration.hard_iron_tesla.x(), mag.calibration.hard_iron_tesla.y()};
  const auto& w = mag.calibration.soft_iron;
  m["soft_iron"] = std::vector<std::vector<double>>{{w(0, 0), w(0, 1)}, {w(1, 0), w(1, 1)}};
  m["field_tesla"] = mag.calibration.field_tesla;
  m["noise_sigma_tesla"] = mag.noise_sigma_tesla;
  m["observability"] = mag.observability.message;
  return m;
}

}  // namespace

py::array OwnedArray(std::vector<double>&& values) { return Owned(std::move(values)); }

py::dict ImuColumns(const Drive& drive) {
  const auto& s = drive.imu.samples;
  py::dict c;
  c["t_s"] = Owned(SecondsFrom(s, DriveOrigin(drive)));
  c["time_ns"] = TimesNs(s);
  const char* axes[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    c[py::str(std::string("accel_") + axes[k] + "_mps2")] =
        Column(s, [k](const ImuSample& x) { return x.accel_mps2[k]; });
  }
  for (int k = 0; k < 3; ++k) {
    c[py::str(std::string("gyro_") + axes[k] + "_radps")] =
        Column(s, [k](const ImuSample& x) { return x.gyro_radps[k]; });
  }
  for (int k = 0; k < 3; ++k) {
    c[py::str(std::string("mag_") + axes[k] + "_tesla")] =
        Column(s, [k](const ImuSample& x) { return x.mag_tesla[k]; });
  }
  c["onboard_yaw_enu_rad"] = Column(s, [](const ImuSample& x) { return x.onboard.yaw_enu_rad; });
  c["onboard_pitch_rad"] = Column(s, [](const ImuSample& x) { return x.onboard.pitch_rad; });
  c["onboard_roll_rad"] = Column(s, [](const ImuSample& x) { return x.onboard.roll_rad; });
  return c;
}

py::dict GpsColumns(const Drive& drive) {
  const auto& f = drive.gps.fixes;
  py::dict c;
  c["t_s"] = Owned(SecondsFrom(f, DriveOrigin(drive)));
  c["time_ns"] = TimesNs(f);
  c["latitude_deg"] = Column(f, [](const GpsFix& x) { return x.latitude_deg; });
  c["longitude_deg"] = Column(f, [](const GpsFix& x) { return x.longitude_deg; });
  c["altitude_m"] = Column(f, [](const GpsFix& x) { return x.altitude_m; });
  c["hdop"] = Column(f, [](const GpsFix& x) { return x.hdop; });
  c["fix_quality"] = Column(f, [](const GpsFix& x) { return double(x.fix_quality); });
  c["satellites"] = Column(f, [](const GpsFix& x) { return double(x.satellites); });
  c["utm_easting_m"] = Column(f, [](const GpsFix& x) { return x.utm_easting_m; });
  c["utm_northing_m"] = Column(f, [](const GpsFix& x) { return x.utm_northing_m; });
  c["utm_zone"] = Column(f, [](const GpsFix& x) { return double(x.utm_zone); });
  return c;
}

py::list WarningList(const std::vector<Warning>& warnings) {
  py::list list;
  for (const Warning& w : warnings) list.append(py::make_tuple(w.code, w.message));
  return list;
}

py::dict TruthObject(const sim::Truth& truth) {
  const auto& s = truth.samples;
  const TimeNs origin = s.empty() ? 0 : s.front().time_ns;
  py::dict samples;
  samples["t_s"] = Owned(SecondsFrom(s, origin));
  samples["time_ns"] = TimesNs(s);
  const char* enu[] = {"east", "north", "up"};
  for (int k = 0; k < 3; ++k) {
    samples[py::str(std::string(enu[k]) + "_m")] =
        Column(s, [k](const sim::TruthSample& x) { return x.position_enu_m[k]; });
  }
  for (int k = 0; k < 3; ++k) {
    samples[py::str(std::string("v") + enu[k][0] + "_mps")] =
        Column(s, [k](const sim::TruthSample& x) { return x.velocity_enu_mps[k]; });
  }
  samples["yaw_enu_rad"] = Column(s, [](const sim::TruthSample& x) { return x.yaw_enu_rad; });
  samples["pitch_rad"] = Column(s, [](const sim::TruthSample& x) { return x.pitch_rad; });
  samples["roll_rad"] = Column(s, [](const sim::TruthSample& x) { return x.roll_rad; });
  samples["speed_mps"] = Column(s, [](const sim::TruthSample& x) { return x.speed_mps; });
  samples["accel_bias_x_mps2"] =
      Column(s, [](const sim::TruthSample& x) { return x.accel_bias_mps2.x(); });
  samples["gyro_bias_z_radps"] =
      Column(s, [](const sim::TruthSample& x) { return x.gyro_bias_radps.z(); });
  const sim::TruthConstants& c = truth.constants;
  py::dict constants;
  constants["seed"] = c.seed;
  constants["x_c_m"] = c.lever_arm_m.x();
  constants["lever_arm_m"] =
      std::vector<double>{c.lever_arm_m.x(), c.lever_arm_m.y(), c.lever_arm_m.z()};
  constants["hard_iron_tesla"] =
      std::vector<double>{c.hard_iron_tesla.x(), c.hard_iron_tesla.y(), c.hard_iron_tesla.z()};
  constants["declination_rad"] = c.declination_rad;
  constants["origin_latitude_deg"] = c.origin_latitude_deg;
  constants["origin_longitude_deg"] = c.origin_longitude_deg;
  constants["imu_rate_hz"] = c.imu_rate_hz;
  py::dict object;
  object["samples"] = samples;
  object["constants"] = constants;
  return object;
}

py::dict ClosedFormObject(cli::ClosedFormOutputs&& outputs) {
  closed_form::ClosedFormResult& r = outputs.result;
  py::dict object;
  object["constants"] = MetricsRows(metrics::ClosedFormConstants(r));
  object["metrics"] = MetricsRows(outputs.metrics.rows);
  object["metrics_text"] = outputs.metrics.ToText();
  object["warnings"] = WarningList(r.warnings);
  object["x_c_m"] = r.lever_arm.x_c_m;
  object["series"] = ClosedFormSeries(r);
  return object;
}

py::dict OptimiseObject(pipeline::OptimiseResult&& r) {
  py::dict series;
  auto& yaw = r.yaw;
  py::dict y;
  y["t_s"] = Copied(yaw.keyframe_time_s);
  for (double& a : yaw.yaw_enu_rad) a = WrapToPi(a);  // as yaw_smoother.csv: wrapped
  y["yaw_enu_rad"] = OwnedArray(std::move(yaw.yaw_enu_rad));
  y["gyro_bias_radps"] = OwnedArray(std::move(yaw.gyro_bias_radps));
  series["yaw_smoother"] = y;
  auto& speed = r.speed;
  std::vector<double> bias, road(speed.keyframe_time_s.size(), kNaN);
  for (double t : speed.keyframe_time_s) bias.push_back(speed.BiasAt(t));
  for (std::size_t i = 0; i < road.size() && i < speed.road_gravity_mps2.size(); ++i) {
    road[i] = speed.road_gravity_mps2[i];
  }
  py::dict s;
  s["t_s"] = Copied(speed.keyframe_time_s);
  s["speed_mps"] = OwnedArray(std::move(speed.speed_mps));
  s["accel_bias_mps2"] = OwnedArray(std::move(bias));
  s["road_gravity_mps2"] = OwnedArray(std::move(road));
  series["speed"] = s;
  auto& joint = r.joint;
  std::vector<double> east, north;
  for (const auto& p : joint.position_enu_m) east.push_back(p.x()), north.push_back(p.y());
  std::vector<double> ct, ce, cn, ee, en, nn;
  for (std::size_t j = 0; j < joint.position_covariance_m2.size(); ++j) {
    const std::size_t k = joint.covariance_keyframes[j];
    const auto& c = joint.position_covariance_m2[j];
    ct.push_back(joint.keyframe_time_s[k]);
    ce.push_back(east[k]), cn.push_back(north[k]);
    ee.push_back(c(0, 0)), en.push_back(c(0, 1)), nn.push_back(c(1, 1));
  }
  py::dict t;
  t["t_s"] = Copied(joint.keyframe_time_s);
  t["east_m"] = OwnedArray(std::move(east));
  t["north_m"] = OwnedArray(std::move(north));
  std::vector<double> yaw_wrapped = joint.yaw_enu_rad;  // as trajectory.csv: wrapped
  for (double& a : yaw_wrapped) a = WrapToPi(a);
  t["yaw_enu_rad"] = OwnedArray(std::move(yaw_wrapped));
  t["speed_mps"] = OwnedArray(std::move(joint.speed_mps));
  t["gyro_bias_radps"] = OwnedArray(std::move(joint.gyro_bias_radps));
  t["accel_bias_mps2"] = OwnedArray(std::move(joint.accel_bias_mps2));
  series["trajectory"] = t;
  py::dict cov;
  cov["t_s"] = OwnedArray(std::move(ct));
  cov["east_m"] = OwnedArray(std::move(ce));
  cov["north_m"] = OwnedArray(std::move(cn));
  cov["cov_ee_m2"] = OwnedArray(std::move(ee));
  cov["cov_en_m2"] = OwnedArray(std::move(en));
  cov["cov_nn_m2"] = OwnedArray(std::move(nn));
  series["position_covariance"] = cov;
  if (!joint.gps_bias_enu_m.empty()) {
    std::vector<double> be, bn;
    for (const auto& b : joint.gps_bias_enu_m) be.push_back(b.x()), bn.push_back(b.y());
    py::dict g;
    g["t_s"] = Copied(joint.gps_bias_stamp_s);
    g["bias_east_m"] = OwnedArray(std::move(be));
    g["bias_north_m"] = OwnedArray(std::move(bn));
    series["gps_error"] = g;
  }

  // Estimates with 95 % intervals: the lever-arm problem's x_c, then the joint smoother's globals.
  py::dict estimates = EstimateTable();
  if (r.lever) {
    const auto& lever = *r.lever;
    const double sigma = lever.covariance ? std::sqrt((*lever.covariance)(0, 0)) : kNaN;
    AddEstimate(estimates, "lever_arm", "x_c", "m", lever.x_c_m, sigma, lever.x_c_ci95_low_m,
                lever.x_c_ci95_high_m);
  }
  for (const auto& g : joint.globals) {
    AddEstimate(estimates, "joint", g.name, g.unit, g.value, g.estimated ? g.sigma : kNaN,
                g.estimated ? g.ci95_low : kNaN, g.estimated ? g.ci95_high : kNaN);
  }
  py::dict summaries;
  summaries["magnetometer"] = r.mag.summary.BriefReport();
  summaries["yaw"] = yaw.summary.BriefReport();
  summaries["speed"] = speed.summary.BriefReport();
  if (r.lever) summaries["lever arm"] = r.lever->summary.BriefReport();
  summaries["joint"] = joint.summary.BriefReport();

  py::dict object;
  object["series"] = series;
  object["estimates"] = estimates;
  object["summaries"] = summaries;
  object["magnetometer"] = MagObject(r.mag);
  object["mag_from_drive"] = r.mag_from_drive;
  object["lever_message"] = r.lever_message;
  object["gps_error_model"] = r.gps_error_model.Describe();
  object["gyro_bias_walk"] = r.gyro_bias_walk.Describe();
  object["heading_offset_rad"] = joint.Global(solvers::JointGlobal::kHeadingOffset);
  object["warnings"] = WarningList(r.warnings);
  return object;
}

py::dict ComparisonColumns(const pipeline::ComparisonTable& table) {
  py::list group, metric, unit, closed, optimised;
  for (const auto& row : table.rows) {
    group.append(row.group), metric.append(row.metric), unit.append(row.unit);
    closed.append(row.closed_form), optimised.append(row.optimised);
  }
  py::dict d;
  d["group"] = group, d["metric"] = metric, d["unit"] = unit, d["closed_form"] = closed;
  d["optimised"] = optimised;
  return d;
}

py::dict RunObject(cli::run::RunData&& data) {
  py::list group, metric, unit, closed, optimised, onboard, best;
  for (const auto& row : data.comparison) {
    group.append(row.group), metric.append(row.metric), unit.append(row.unit);
    closed.append(row.closed_form), optimised.append(row.optimised), onboard.append(row.onboard);
    best.append(row.Best());
  }
  py::dict comparison;
  comparison["group"] = group, comparison["metric"] = metric, comparison["unit"] = unit;
  comparison["closed_form"] = closed, comparison["optimised"] = optimised;
  comparison["onboard"] = onboard, comparison["best"] = best;
  py::dict summaries;
  for (const auto& record : data.optimised.solver_records)
    summaries[py::str(record.name)] = record.brief;
  cli::ClosedFormOutputs closed_outputs{std::move(data.closed_form),
                                        std::move(data.closed_form_metrics)};
  py::dict object;
  object["closed_form"] = ClosedFormObject(std::move(closed_outputs));
  object["optimised"] = OptimiseObject(std::move(data.optimised.result));
  object["comparison"] = comparison;
  object["constants"] = MetricsRows(data.constants);
  object["run_summaries"] = summaries;
  object["files"] = data.files;
  object["figures_message"] = data.figures_message;
  return object;
}

}  // namespace nav::python
