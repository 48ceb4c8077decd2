#include "nav/pipeline/compared_series.h"

#include "nav/geo/geodesy.h"
#include "nav/metrics/sim_truth.h"

namespace nav::pipeline {

std::vector<double> SampledAt(const std::vector<double>& t_s,
                              const std::function<double(double)>& f) {
  std::vector<double> out;
  out.reserve(t_s.size());
  for (double time : t_s) out.push_back(f(time));
  return out;
}

GpsSeries OptimisedGps(const OptimiseResult& o) {
  GpsSeries series;
  for (const auto& fix : o.gps) {
    series.t_s.push_back(fix.time_s);
    series.east_m.push_back(fix.enu_m.x());
    series.north_m.push_back(fix.enu_m.y());
  }
  return series;
}

std::vector<metrics::Position2d> GpsReadingsAt(const solvers::JointSmootherResult& joint,
                                               const std::vector<double>& t_s) {
  std::vector<metrics::Position2d> out;
  out.reserve(t_s.size());
  for (double time : t_s) {
    const Eigen::Vector2d p = joint.GpsReadingAt(time);
    out.push_back({p.x(), p.y()});
  }
  return out;
}

TruthFrames TruthInBothFrames(const closed_form::ClosedFormResult& c, const OptimiseResult& o,
                              const sim::Truth& truth) {
  const sim::TruthConstants& k = truth.constants;
  const LocalEnu sim_enu(k.origin_latitude_deg, k.origin_longitude_deg, k.origin_altitude_m);
  TruthFrames out;
  out.closed = metrics::TruthFromSimulation(truth, c.t0_ns, Eigen::Vector2d::Zero());
  out.optimised = out.closed;
  out.frames = c.gps.size() >= 1 && o.gps_origin_lla.allFinite();
  if (!out.frames) return out;
  const LocalEnu opt_enu(o.gps_origin_lla.x(), o.gps_origin_lla.y(), o.gps_origin_lla.z());
  for (std::size_t i = 0; i < truth.samples.size(); ++i) {
    const Eigen::Vector3d lla = sim_enu.Reverse(truth.samples[i].position_enu_m);
    const UtmCoordinate utm = LatLonToUtm(lla.x(), lla.y());
    out.closed.east_m[i] = utm.easting_m - c.gps.origin_easting_m;
    out.closed.north_m[i] = utm.northing_m - c.gps.origin_northing_m;
    const Eigen::Vector3d enu = opt_enu.Forward(lla.x(), lla.y(), lla.z());
    out.optimised.east_m[i] = enu.x();
    out.optimised.north_m[i] = enu.y();
  }
  return out;
}

}  // namespace nav::pipeline
