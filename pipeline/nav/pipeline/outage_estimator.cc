#include "nav/pipeline/outage_estimator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <memory>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "nav/core/strings.h"
#include "nav/pipeline/compared_series.h"

namespace nav::pipeline {

namespace {

// Outage k of a duration starts at first + k spacing; with G = ceil((duration + gap) / spacing)
// groups, group g holds k = g, g + G, g + 2G, ... Every group of every duration is solved on the
// first call (settings.threads at a time; each solve is deterministic and independent of the
// others, so the answers do not depend on the thread count), then looked up.
class GroupedOutageSolves {
 public:
  GroupedOutageSolves(const OptimiseResult& optimised, const metrics::OutageOptions& options,
                      double first_fix_s, OutageSolveLog* log, const OutageSolveSettings& settings)
      : optimised_(optimised),
        input_(optimised.JointInput()),
        durations_s_(options.durations_s),
        spacing_s_(options.spacing_s),
        first_s_(first_fix_s + options.margin_s),
        last_s_(optimised.gps.empty() ? first_s_ : optimised.gps.back().time_s),
        settings_(settings),
        log_(log) {}

  std::vector<metrics::Position2d> operator()(const metrics::Outage& outage,
                                              const std::vector<double>& t_s) {
    if (!solved_all_) SolveAll();
    const solvers::JointSmootherResult& joint = Solve(outage);
    std::vector<metrics::Position2d> out;
    for (double time : t_s) {
      const Eigen::Vector2d p = joint.GpsReadingAt(time);
      out.push_back({p.x(), p.y()});
    }
    return out;
  }

 private:
  using Key = std::pair<long, int>;  // duration [ms], group
  struct Group {
    Key key;
    double duration_s = 0.0;
    solvers::JointSmootherOptions options;
  };
  struct Solved {
    std::vector<solvers::TimeWindow> withheld;
    solvers::JointSmootherResult joint;
  };

  int GroupCount(double duration_s) const {
    return std::max(1, static_cast<int>(std::ceil((duration_s + settings_.gap_s) / spacing_s_)));
  }

  Key KeyOf(const metrics::Outage& outage) const {
    const double duration = outage.end_s - outage.start_s;
    const int groups = GroupCount(duration);
    const long k = std::lround((outage.start_s - first_s_) / spacing_s_);
    return {std::lround(duration * 1000.0), static_cast<int>(((k % groups) + groups) % groups)};
  }

  // The solver's window that withholds every fix stamped in [start, start + duration]: the
  // smoother compares a fix's stamp minus the GPS latency it is given with its windows, and the
  // metric's placements (a sum of spacings) may differ from first + k spacing in the last bits;
  // kEdgeS covers both, so no fix the metric judges is ever used.
  solvers::TimeWindow Withheld(double start_s, double duration_s) const {
    constexpr double kEdgeS = 1e-6;
    const double latency_s = optimised_.joint_options.gps.latency_s;
    return {start_s - latency_s - kEdgeS, start_s + duration_s - latency_s + kEdgeS};
  }

  // The joint smoother's options of one group: its windows withheld (and `asked`, when given),
  // warm-started from the all-GPS solve by the caller.
  Group MakeGroup(double duration, int group, const metrics::Outage* asked) const {
    const int groups = GroupCount(duration);
    Group g{{std::lround(duration * 1000.0), group}, duration, optimised_.joint_options};
    solvers::JointSmootherOptions& options = g.options;
    options.solve.gps_mode = solvers::GpsMode::kOutages;
    options.solve.settings.report_progress = false;
    if (settings_.function_tolerance > 0.0) {
      options.solve.settings.function_tolerance = settings_.function_tolerance;
    }
    options.covariance.compute = false;
    options.solve.outages.clear();
    for (long j = group; first_s_ + j * spacing_s_ + duration <= last_s_; j += groups) {
      options.solve.outages.push_back(Withheld(first_s_ + j * spacing_s_, duration));
    }
    if (asked != nullptr) options.solve.outages.push_back(Withheld(asked->start_s, duration));
    // The reduced problem: each window and free_margin_s either side free, the rest of the
    // trajectory and the globals held at the all-GPS solve (the GPS error states stay free).
    if (std::isfinite(settings_.free_margin_s)) {
      for (const solvers::TimeWindow& w : options.solve.outages) {
        options.solve.free_windows.push_back(
            {w.start_s - settings_.free_margin_s, w.end_s + settings_.free_margin_s});
      }
    }
    return g;
  }

  // Every group of every duration with at least one window, settings.threads solves at a time.
  void SolveAll() {
    solved_all_ = true;
    std::vector<Group> groups;
    for (double duration : durations_s_) {
      if (!(duration > 0.0) || cache_.count({std::lround(duration * 1000.0), 0}) != 0) continue;
      for (int g = 0; g < GroupCount(duration); ++g) {
        Group group = MakeGroup(duration, g, nullptr);
        if (!group.options.solve.outages.empty()) groups.push_back(std::move(group));
      }
    }
    std::vector<std::optional<solvers::JointSmootherResult>> results(groups.size());
    std::vector<std::exception_ptr> errors(groups.size());
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (std::size_t i = next++; i < groups.size(); i = next++) {
        try {
          // Warm-started from the all-GPS solve: only the gaps move.
          results[i] = SmoothDrive(input_, groups[i].options, optimised_.joint);
        } catch (...) {
          errors[i] = std::current_exception();
        }
      }
    };
    const std::size_t threads = std::min<std::size_t>(
        groups.size(), static_cast<std::size_t>(std::max(1, settings_.threads)));
    std::vector<std::thread> pool;
    for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    for (const std::exception_ptr& e : errors) {
      if (e) std::rethrow_exception(e);
    }
    for (std::size_t i = 0; i < groups.size(); ++i) {
      Record(groups[i], Store(groups[i], std::move(*results[i])));
    }
  }

  // A group's solve, from the cache or (an outage off the placements of SolveAll) solved now.
  const solvers::JointSmootherResult& Solve(const metrics::Outage& outage) {
    const Key key = KeyOf(outage);
    const auto cached = cache_.find(key);
    if (cached != cache_.end()) {
      const solvers::TimeWindow asked = Withheld(outage.start_s, outage.end_s - outage.start_s);
      for (const solvers::TimeWindow& w : cached->second.withheld) {
        if (w.start_s <= asked.start_s + 1e-7 && w.end_s >= asked.end_s - 1e-7) {
          return cached->second.joint;
        }
      }
    }
    Group group = MakeGroup(outage.end_s - outage.start_s, key.second, &outage);
    group.key.second = -1 - static_cast<int>(cache_.size());  // its own entry
    const solvers::JointSmootherResult& joint =
        Store(group, SmoothDrive(input_, group.options, optimised_.joint));
    Record(group, joint);
    return joint;
  }

  const solvers::JointSmootherResult& Store(const Group& group,
                                            solvers::JointSmootherResult joint) {
    Solved& solved = cache_[group.key];
    solved.withheld = group.options.solve.outages;
    solved.joint = std::move(joint);
    return solved.joint;
  }

  void Record(const Group& group, const solvers::JointSmootherResult& joint) {
    if (log_ == nullptr) return;
    ++log_->solves;
    if (!log_->line) return;
    log_->line("outage group " + Significant(group.duration_s) + " s #" +
               std::to_string(group.key.second) + ": " +
               std::to_string(group.options.solve.outages.size()) + " windows, " +
               std::to_string(joint.summary.iterations.size()) + " iterations, cost " +
               Significant(joint.summary.final_cost));
  }

  const OptimiseResult& optimised_;
  const solvers::JointSmootherInput input_;
  std::vector<double> durations_s_;
  double spacing_s_, first_s_, last_s_;
  OutageSolveSettings settings_;
  OutageSolveLog* log_;
  bool solved_all_ = false;
  std::map<Key, Solved> cache_;
};

}  // namespace

metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised,
                                              const metrics::OutageOptions& options,
                                              double first_fix_s, OutageSolveLog* log,
                                              const OutageSolveSettings& settings) {
  auto solves =
      std::make_shared<GroupedOutageSolves>(optimised, options, first_fix_s, log, settings);
  return [solves](const metrics::Outage& outage, const std::vector<double>& t_s) {
    return (*solves)(outage, t_s);
  };
}

metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised,
                                              const metrics::OutageOptions& options,
                                              double first_fix_s, OutageSolveLog* log,
                                              double free_margin_s) {
  OutageSolveSettings settings;
  settings.free_margin_s = free_margin_s;
  return JointOutageEstimator(optimised, options, first_fix_s, log, settings);
}

}  // namespace nav::pipeline
