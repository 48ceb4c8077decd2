#include "nav/pipeline/outage_estimator.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "nav/core/strings.h"
#include "nav/pipeline/compared_series.h"

namespace nav::pipeline {

namespace {

// Outage k of a duration starts at first + k spacing; with G = ceil((duration + 60 s) / spacing)
// groups, group g holds k = g, g + G, g + 2G, ...
class GroupedOutageSolves {
 public:
  GroupedOutageSolves(const OptimiseResult& optimised, const metrics::OutageOptions& options,
                      double first_fix_s, OutageSolveLog* log, double free_margin_s)
      : optimised_(optimised),
        input_(optimised.JointInput()),
        spacing_s_(options.spacing_s),
        first_s_(first_fix_s + options.margin_s),
        last_s_(optimised.gps.empty() ? first_s_ : optimised.gps.back().time_s),
        free_margin_s_(free_margin_s),
        log_(log) {}

  std::vector<metrics::Position2d> operator()(const metrics::Outage& outage,
                                              const std::vector<double>& t_s) {
    return GpsReadingsAt(Solve(outage), t_s);
  }

 private:
  const solvers::JointSmootherResult& Solve(const metrics::Outage& outage) {
    const double duration = outage.end_s - outage.start_s;
    const int groups = std::max(1, static_cast<int>(std::ceil((duration + 60.0) / spacing_s_)));
    const long k = std::lround((outage.start_s - first_s_) / spacing_s_);
    const int group = static_cast<int>(((k % groups) + groups) % groups);
    const std::pair<long, int> key{std::lround(duration * 1000.0), group};
    const auto cached = cache_.find(key);
    if (cached != cache_.end()) return cached->second;
    solvers::JointSmootherOptions options = optimised_.joint_options;
    options.solve.gps_mode = solvers::GpsMode::kOutages;
    options.solve.settings.report_progress = false;
    options.covariance.compute = false;
    options.solve.outages.clear();
    for (long j = group; first_s_ + j * spacing_s_ + duration <= last_s_; j += groups) {
      options.solve.outages.push_back(
          {first_s_ + j * spacing_s_, first_s_ + j * spacing_s_ + duration});
    }
    options.solve.outages.push_back({outage.start_s, outage.end_s});
    // The reduced problem: each window and free_margin_s either side free, the rest of the
    // trajectory and the globals held at the all-GPS solve (the GPS error states stay free).
    if (std::isfinite(free_margin_s_)) {
      for (const solvers::TimeWindow& w : options.solve.outages) {
        options.solve.free_windows.push_back(
            {w.start_s - free_margin_s_, w.end_s + free_margin_s_});
      }
    }
    // Warm-started from the all-GPS solve: only the gaps move.
    const solvers::JointSmootherResult& joint =
        cache_.emplace(key, SmoothDrive(input_, options, optimised_.joint)).first->second;
    if (log_ != nullptr) {
      ++log_->solves;
      if (log_->line) {
        log_->line("outage group " + Significant(duration) + " s #" + std::to_string(group) + ": " +
                   std::to_string(options.solve.outages.size()) + " windows, " +
                   std::to_string(joint.summary.iterations.size()) + " iterations, cost " +
                   Significant(joint.summary.final_cost));
      }
    }
    return joint;
  }

  const OptimiseResult& optimised_;
  const solvers::JointSmootherInput input_;
  double spacing_s_, first_s_, last_s_, free_margin_s_;
  OutageSolveLog* log_;
  std::map<std::pair<long, int>, solvers::JointSmootherResult> cache_;
};

}  // namespace

metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised,
                                              const metrics::OutageOptions& options,
                                              double first_fix_s, OutageSolveLog* log,
                                              double free_margin_s) {
  auto solves =
      std::make_shared<GroupedOutageSolves>(optimised, options, first_fix_s, log, free_margin_s);
  return [solves](const metrics::Outage& outage, const std::vector<double>& t_s) {
    return (*solves)(outage, t_s);
  };
}

}  // namespace nav::pipeline
