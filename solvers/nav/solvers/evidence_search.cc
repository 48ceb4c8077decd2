#include "nav/solvers/evidence_search.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "nav/core/error.h"

namespace nav::solvers {

double MaximiseLogEvidence(const EvidenceGrid& grid,
                           const std::function<double(double)>& log_evidence,
                           std::vector<EvidencePoint>* tried) {
  if (!(grid.step > 1.0) || !(grid.start > 0.0) || !(grid.min <= grid.start) ||
      !(grid.start <= grid.max)) {
    throw Error("evidence search: needs step > 1 and 0 < min <= start <= max");
  }
  const auto at = [&](double x) {
    const EvidencePoint point{x, log_evidence(x)};
    tried->push_back(point);
    return point;
  };
  const EvidencePoint first = at(grid.start);
  const EvidencePoint second = at(grid.start * grid.step);
  if (!std::isfinite(first.log_evidence) || !std::isfinite(second.log_evidence)) {
    return grid.start;
  }
  // best, its neighbour on the side it came from (behind) and, once found, on the other (ahead).
  const bool up = second.log_evidence > first.log_evidence;
  const double step = up ? grid.step : 1.0 / grid.step;
  EvidencePoint best = up ? second : first;
  EvidencePoint behind = up ? first : second;
  EvidencePoint ahead;
  while (!std::isfinite(ahead.log_evidence)) {
    const double x = best.parameter * step;
    if (x < grid.min || x > grid.max) return best.parameter;  // at a bound
    const EvidencePoint next = at(x);
    if (!std::isfinite(next.log_evidence)) return best.parameter;
    if (next.log_evidence > best.log_evidence + grid.min_gain) {
      behind = best;
      best = next;
    } else {
      ahead = next;
    }
  }
  // Parabola through (u - h, L_behind), (u, L_best), (u + h, L_ahead) in u = ln x, h = ln step.
  const double h = std::log(step);
  const double curvature = behind.log_evidence - 2.0 * best.log_evidence + ahead.log_evidence;
  if (!(curvature < 0.0)) return best.parameter;
  const double offset = 0.5 * h * (behind.log_evidence - ahead.log_evidence) / curvature;
  return best.parameter * std::exp(offset);
}

double LoosestWithin(const std::vector<EvidencePoint>& tried, double nats) {
  std::vector<EvidencePoint> points;
  for (const EvidencePoint& point : tried) {
    if (std::isfinite(point.log_evidence) && point.parameter > 0.0) points.push_back(point);
  }
  if (points.empty()) throw Error("evidence search: no finite log evidence to choose from");
  std::sort(points.begin(), points.end(), [](const EvidencePoint& a, const EvidencePoint& b) {
    return a.parameter < b.parameter;
  });
  double best = -std::numeric_limits<double>::infinity();
  for (const EvidencePoint& point : points) best = std::max(best, point.log_evidence);
  const double level = best - nats;
  std::size_t last_above = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].log_evidence >= level) last_above = i;
  }
  if (last_above + 1 == points.size()) return points[last_above].parameter;
  // L falls through `level` between last_above and the next point: interpolate in ln x.
  const EvidencePoint& a = points[last_above];
  const EvidencePoint& b = points[last_above + 1];
  const double fraction = (a.log_evidence - level) / (a.log_evidence - b.log_evidence);
  return a.parameter * std::pow(b.parameter / a.parameter, fraction);
}

}  // namespace nav::solvers
