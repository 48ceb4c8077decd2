#include "nav/sim/route.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/core/units.h"

namespace nav::sim {
namespace {

// A leg must stop this long where the direction of travel changes [s].
constexpr double kDirectionChangeDwellS = 1.0;

// Smootherstep S(x) = 6x^5 - 15x^4 + 10x^3, its derivative and its integral from 0.
double Smootherstep(double x) { return x * x * x * (x * (6.0 * x - 15.0) + 10.0); }
double SmootherstepRate(double x) { return 30.0 * x * x * (x - 1.0) * (x - 1.0); }
double SmootherstepIntegral(double x) {
  const double x4 = x * x * x * x;
  return x4 * (x * (x - 3.0) + 2.5);
}

struct Piece {
  double length_m;
  double curvature_per_m;
  double limit_mps;
};

// Accumulates segments into legs (a leg ends at a stop or a change of direction).
class RouteBuilder {
 public:
  explicit RouteBuilder(double max_speed_mps) : limit_mps_(max_speed_mps) {}

  void SetYaw(double yaw_rad) { route_.start_yaw_enu_rad = yaw_rad; }
  void SetLimit(double limit_mps) { limit_mps_ = limit_mps; }
  void SetTransition(double length_m) { transition_m_ = length_m; }
  bool empty() const { return pieces_.empty() && route_.legs.empty(); }

  void Add(double length_m, double curvature_per_m, int direction, double limit_mps) {
    if (length_m <= 0.0) return;
    if (!pieces_.empty() && direction != direction_) FinishLeg(kDirectionChangeDwellS);
    if (pieces_.empty() && !route_.legs.empty() && direction != route_.legs.back().direction) {
      route_.legs.back().dwell_after_s =
          std::max(route_.legs.back().dwell_after_s, kDirectionChangeDwellS);
    }
    direction_ = direction;
    pieces_.push_back({length_m, curvature_per_m, limit_mps});
  }
  void Add(double length_m, double curvature_per_m) {
    Add(length_m, curvature_per_m, 1, limit_mps_);
  }

  void Stop(double dwell_s) {
    if (!pieces_.empty()) {
      FinishLeg(dwell_s);
    } else if (!route_.legs.empty()) {
      route_.legs.back().dwell_after_s += dwell_s;
    } else {
      route_.initial_dwell_s += dwell_s;
    }
  }

  Route Finish() {
    if (!pieces_.empty()) FinishLeg(0.0);
    ChainLegs(route_);
    return route_;
  }

  double limit_mps() const { return limit_mps_; }

 private:
  // Nodes: the curvature is constant on each piece except over a transition of width
  // w = min(transition, neighbouring lengths) centred on each boundary, so the integral of k
  // (the heading change) over the leg is exactly the sum of the pieces' turns.
  void FinishLeg(double dwell_s) {
    Leg leg;
    leg.direction = direction_;
    leg.dwell_after_s = dwell_s;
    std::vector<CurveNode> nodes = {{0.0, pieces_.front().curvature_per_m}};
    double boundary = 0.0;
    for (std::size_t i = 0; i < pieces_.size(); ++i) {
      if (leg.limits.empty() || leg.limits.back().limit_mps != pieces_[i].limit_mps) {
        leg.limits.push_back({boundary, pieces_[i].limit_mps});
      }
      boundary += pieces_[i].length_m;
      if (i + 1 < pieces_.size() && pieces_[i].curvature_per_m != pieces_[i + 1].curvature_per_m) {
        const double width =
            std::min({transition_m_, pieces_[i].length_m, pieces_[i + 1].length_m});
        nodes.push_back({boundary - 0.5 * width, pieces_[i].curvature_per_m});
        nodes.push_back({boundary + 0.5 * width, pieces_[i + 1].curvature_per_m});
      }
    }
    nodes.push_back({boundary, pieces_.back().curvature_per_m});
    for (const CurveNode& node : nodes) {
      if (leg.nodes.empty() || node.s_m > leg.nodes.back().s_m + 1e-9) leg.nodes.push_back(node);
    }
    leg.nodes.back().s_m = boundary;
    leg.length_m = boundary;
    route_.legs.push_back(std::move(leg));
    pieces_.clear();
  }

  Route route_;
  std::vector<Piece> pieces_;
  int direction_ = 1;
  double transition_m_ = 8.0;
  double limit_mps_;
};

double ParseNumber(const std::string& token, const std::string& name, std::size_t line,
                   const std::string& what, bool positive) {
  char* end = nullptr;
  const double value = std::strtod(token.c_str(), &end);
  if (token.empty() || end != token.c_str() + token.size() || !std::isfinite(value) ||
      (positive && value <= 0.0)) {
    throw FileErrorAtLine(name, line,
                          "expected " + what + (positive ? " (a positive number)" : " (a number)") +
                              ", got '" + token + "'");
  }
  return value;
}

// +1 for "left", -1 for "right".
int ParseSide(const std::string& token, const std::string& name, std::size_t line) {
  if (token == "left") return 1;
  if (token == "right") return -1;
  throw FileErrorAtLine(name, line, "expected left or right, got '" + token + "'");
}

struct Command {
  std::vector<std::string> words;
  std::size_t line;
};

void CheckArity(const Command& command, std::size_t min_args, std::size_t max_args,
                const std::string& usage, const std::string& name) {
  const std::size_t args = command.words.size() - 1;
  if (args < min_args || args > max_args) {
    throw FileErrorAtLine(
        name, command.line,
        "expected '" + usage + "' (" + std::to_string(args) + " arguments given)");
  }
}

void Execute(const Command& c, const std::string& name, RouteBuilder& builder) {
  const std::string& verb = c.words[0];
  auto number = [&](std::size_t i, const std::string& what, bool positive = true) {
    return ParseNumber(c.words[i], name, c.line, what, positive);
  };
  if (verb == "yaw_deg") {
    CheckArity(c, 1, 1, "yaw_deg DEGREES", name);
    if (!builder.empty()) {
      throw FileErrorAtLine(name, c.line, "yaw_deg must come before the first segment");
    }
    builder.SetYaw(WrapAngle(number(1, "the start yaw in degrees", false) * kDegToRad));
  } else if (verb == "speed") {
    CheckArity(c, 1, 1, "speed LIMIT_MPS", name);
    builder.SetLimit(number(1, "a speed limit in m/s"));
  } else if (verb == "transition") {
    CheckArity(c, 1, 1, "transition LENGTH_M", name);
    builder.SetTransition(number(1, "a transition length in metres"));
  } else if (verb == "straight") {
    CheckArity(c, 1, 1, "straight LENGTH_M", name);
    builder.Add(number(1, "a length in metres"), 0.0);
  } else if (verb == "turn") {
    CheckArity(c, 3, 3, "turn left|right RADIUS_M ANGLE_DEG", name);
    const int side = ParseSide(c.words[1], name, c.line);
    const double radius = number(2, "a radius in metres");
    const double angle = number(3, "an angle in degrees") * kDegToRad;
    builder.Add(radius * angle, side / radius);
  } else if (verb == "uturn") {
    CheckArity(c, 2, 2, "uturn left|right RADIUS_M", name);
    const int side = ParseSide(c.words[1], name, c.line);
    const double radius = number(2, "a radius in metres");
    builder.Add(radius * kPi, side / radius);
  } else if (verb == "circles") {
    CheckArity(c, 3, 3, "circles COUNT RADIUS_M left|right", name);
    const double count = number(1, "a number of circles");
    const double radius = number(2, "a radius in metres");
    const int side = ParseSide(c.words[3], name, c.line);
    builder.Add(2.0 * kPi * radius * count, side / radius);
  } else if (verb == "roundabout") {
    CheckArity(c, 2, 2, "roundabout RADIUS_M EXIT_ANGLE_DEG", name);
    const double radius = number(1, "a radius in metres");
    const double exit = number(2, "an exit angle in degrees", false) * kDegToRad;
    // Deflect right by alpha, circulate left by exit + 2 alpha, leave right by alpha.
    const double alpha = 30.0 * kDegToRad;
    if (exit < -alpha || exit > 270.0 * kDegToRad) {
      throw FileErrorAtLine(name, c.line, "roundabout exit angle must be in [-30, 270] degrees");
    }
    builder.Add(radius * alpha, -1.0 / radius);
    builder.Add(radius * (exit + 2.0 * alpha), 1.0 / radius);
    builder.Add(radius * alpha, -1.0 / radius);
  } else if (verb == "reverse") {
    if (c.words.size() != 2 && c.words.size() != 4) {
      CheckArity(c, 1, 1, "reverse LENGTH_M [left|right RADIUS_M]", name);
    }
    const double length = number(1, "a length in metres");
    double curvature = 0.0;
    if (c.words.size() == 4) {
      // Steering left while backing up turns the vehicle clockwise: the path's curvature is
      // -1/R (the vehicle's yaw rate is k times the path speed).
      curvature = -ParseSide(c.words[2], name, c.line) / number(3, "a radius in metres");
    }
    builder.Add(length, curvature, -1, builder.limit_mps());
  } else if (verb == "stop") {
    CheckArity(c, 1, 1, "stop SECONDS", name);
    builder.Stop(number(1, "a stop duration in seconds"));
  } else {
    throw FileErrorAtLine(name, c.line,
                          "unknown route command '" + verb +
                              "': expected yaw_deg, speed, transition, straight, turn, uturn, "
                              "circles, roundabout, reverse, stop or laps");
  }
}

}  // namespace

CurvePoint Leg::Evaluate(double s_m) const {
  const double s = std::clamp(s_m, 0.0, length_m);
  auto it = std::upper_bound(nodes.begin(), nodes.end(), s,
                             [](double value, const CurveNode& node) { return value < node.s_m; });
  std::size_t i = it == nodes.begin() ? 0 : static_cast<std::size_t>(it - nodes.begin()) - 1;
  if (i + 1 >= nodes.size()) i = nodes.size() - 2;
  const double width = nodes[i + 1].s_m - nodes[i].s_m;
  const double x = std::clamp((s - nodes[i].s_m) / width, 0.0, 1.0);
  const double k0 = nodes[i].curvature_per_m;
  const double dk = nodes[i + 1].curvature_per_m - k0;
  CurvePoint point;
  point.curvature_per_m = k0 + dk * Smootherstep(x);
  point.curvature_rate_per_m2 = dk * SmootherstepRate(x) / width;
  // psi(s) = psi_i + w (k_i x + dk (x^6 - 3x^5 + 2.5x^4)).
  point.tangent_rad = node_tangents_rad[i] + width * (k0 * x + dk * SmootherstepIntegral(x));
  return point;
}

double Leg::SpeedLimitAt(double s_m) const {
  double limit = limits.front().limit_mps;
  for (const SpeedLimit& entry : limits) {
    if (entry.s_m > s_m) break;
    limit = entry.limit_mps;
  }
  return limit;
}

double Route::total_length_m() const {
  double total = 0.0;
  for (const Leg& leg : legs) total += leg.length_m;
  return total;
}

void ChainLegs(Route& route) {
  double vehicle_yaw = route.start_yaw_enu_rad;
  for (Leg& leg : route.legs) {
    if (leg.nodes.size() < 2 || leg.length_m <= 0.0) throw Error("route leg without length");
    leg.start_tangent_rad = leg.direction > 0 ? vehicle_yaw : vehicle_yaw + kPi;
    leg.node_tangents_rad.assign(leg.nodes.size(), leg.start_tangent_rad);
    for (std::size_t i = 0; i + 1 < leg.nodes.size(); ++i) {
      const double width = leg.nodes[i + 1].s_m - leg.nodes[i].s_m;
      leg.node_tangents_rad[i + 1] =
          leg.node_tangents_rad[i] +
          0.5 * width * (leg.nodes[i].curvature_per_m + leg.nodes[i + 1].curvature_per_m);
    }
    const double end_tangent = leg.node_tangents_rad.back();
    vehicle_yaw = leg.direction > 0 ? end_tangent : end_tangent - kPi;
  }
}

Route ParseRouteText(const std::string& text, const std::string& name, double max_speed_mps) {
  std::vector<Command> commands;
  int laps = 1;
  bool laps_seen = false;
  std::istringstream stream(text);
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(stream, line)) {
    ++line_number;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    Command command{{}, line_number};
    for (std::string word; words >> word;) command.words.push_back(word);
    if (command.words.empty()) continue;
    if (command.words[0] == "laps") {
      CheckArity(command, 1, 1, "laps COUNT", name);
      if (laps_seen) throw FileErrorAtLine(name, line_number, "laps given twice");
      const double value = ParseNumber(command.words[1], name, line_number, "a lap count", true);
      if (value != std::floor(value) || value > 10000) {
        throw FileErrorAtLine(name, line_number, "laps must be a whole number up to 10000");
      }
      laps = static_cast<int>(value);
      laps_seen = true;
      continue;
    }
    commands.push_back(std::move(command));
  }
  RouteBuilder builder(max_speed_mps);
  for (int lap = 0; lap < laps; ++lap) {
    for (const Command& command : commands) {
      if (lap > 0 && command.words[0] == "yaw_deg") continue;
      Execute(command, name, builder);
    }
  }
  Route route = builder.Finish();
  if (route.legs.empty()) throw FileError(name, "the route has no segment to drive");
  return route;
}

Route ReadRouteFile(const std::string& path, double max_speed_mps) {
  std::ifstream stream(path);
  if (!stream) throw FileError(path, "cannot open route file");
  std::stringstream buffer;
  buffer << stream.rdbuf();
  return ParseRouteText(buffer.str(), path, max_speed_mps);
}

Route DonutsRoute(int circles, double radius_m, double speed_mps) {
  if (circles < 1 || !(radius_m > 0.0) || !(speed_mps > 0.0)) {
    throw Error("donuts need at least one circle, a positive radius and a positive speed");
  }
  RouteBuilder builder(speed_mps);
  builder.Add(15.0, 0.0);
  builder.Add(2.0 * kPi * radius_m * circles, 1.0 / radius_m);
  builder.Add(15.0, 0.0);
  return builder.Finish();
}

Route RouteFromTrack(const std::vector<Eigen::Vector2d>& track_en_m,
                     const std::vector<double>& track_t_s, const TrackOptions& options) {
  if (track_en_m.size() != track_t_s.size()) throw Error("GPS track: positions and times differ");
  // 1. A fix is stopped when the track moved slower than stop_speed over +-2 fixes (robust to
  // fix-to-fix noise). Stopped runs of min_stop_s or more become stops; their fixes (but the
  // first) are left out of the path, as are fixes less than 0.3 m from the previous kept one.
  std::vector<Eigen::Vector2d> valid;
  std::vector<double> valid_t;
  for (std::size_t i = 0; i < track_en_m.size(); ++i) {
    if (track_en_m[i].allFinite() && std::isfinite(track_t_s[i])) {
      valid.push_back(track_en_m[i]);
      valid_t.push_back(track_t_s[i]);
    }
  }
  const std::size_t count = valid.size();
  std::vector<bool> stopped(count, false);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t a = i >= 2 ? i - 2 : 0;
    const std::size_t b = std::min(i + 2, count == 0 ? 0 : count - 1);
    const double dt = valid_t[b] - valid_t[a];
    stopped[i] = dt > 0.0 && (valid[b] - valid[a]).norm() / dt < options.stop_speed_mps;
  }
  std::vector<Eigen::Vector2d> points;
  std::vector<double> raw_s;
  std::vector<std::pair<double, double>> stops;  // (raw arc length, duration)
  double s = 0.0;
  for (std::size_t i = 0; i < count;) {
    if (stopped[i]) {
      std::size_t j = i;
      while (j + 1 < count && stopped[j + 1]) ++j;
      const double duration = valid_t[j] - valid_t[i];
      if (duration >= options.min_stop_s) {
        if (points.empty() || (valid[i] - points.back()).norm() >= 0.3) {
          if (!points.empty()) s += (valid[i] - points.back()).norm();
          points.push_back(valid[i]);
          raw_s.push_back(s);
        }
        stops.push_back({s, duration});
        i = j + 1;
        continue;
      }
    }
    if (points.empty() || (valid[i] - points.back()).norm() >= 0.3) {
      if (!points.empty()) s += (valid[i] - points.back()).norm();
      points.push_back(valid[i]);
      raw_s.push_back(s);
    }
    ++i;
  }
  if (points.size() < 3 || s < 10.0 * options.resample_step_m) {
    throw Error("GPS track too short to build a route (" + std::to_string(points.size()) +
                " moving fixes, " + std::to_string(s) + " m)");
  }
  // 2. Resample by arc length.
  const double h = options.resample_step_m;
  const std::size_t n = static_cast<std::size_t>(s / h) + 1;
  std::vector<Eigen::Vector2d> resampled(n);
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double target = i * h;
    while (j + 2 < raw_s.size() && raw_s[j + 1] < target) ++j;
    const double f = std::clamp((target - raw_s[j]) / (raw_s[j + 1] - raw_s[j]), 0.0, 1.0);
    resampled[i] = points[j] + f * (points[j + 1] - points[j]);
  }
  // 3. Gaussian smoothing along the path (weights renormalised at the ends).
  const double sigma = std::max(options.smoothing_sigma_m / h, 1e-3);
  const int half = static_cast<int>(std::ceil(3.0 * sigma));
  std::vector<Eigen::Vector2d> smooth(n);
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    double weight = 0.0;
    for (int k = -half; k <= half; ++k) {
      const long m = static_cast<long>(i) + k;
      if (m < 0 || m >= static_cast<long>(n)) continue;
      const double w = std::exp(-0.5 * k * k / (sigma * sigma));
      sum += w * resampled[m];
      weight += w;
    }
    smooth[i] = sum / weight;
  }
  // 4. Headings by central differences (unwrapped), curvature k = dpsi/ds limited to 1/R_min.
  std::vector<double> heading(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d d = smooth[std::min(i + 1, n - 1)] - smooth[i == 0 ? 0 : i - 1];
    heading[i] = std::atan2(d.y(), d.x());
    if (i > 0) heading[i] = heading[i - 1] + WrapAngle(heading[i] - heading[i - 1]);
  }
  const double max_curvature = 1.0 / options.min_radius_m;
  std::vector<double> curvature(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = std::min(i + 1, n - 1);
    const double k = (heading[b] - heading[a]) / ((b - a) * h);
    curvature[i] = std::clamp(k, -max_curvature, max_curvature);
  }
  // 5. Legs split at the stops (stop arc lengths scaled to the resampled length).
  Route route;
  route.start_yaw_enu_rad = WrapAngle(heading[0]);
  std::vector<std::size_t> cuts;
  std::vector<double> dwells;
  for (const auto& [stop_s, duration] : stops) {
    const std::size_t index = static_cast<std::size_t>(std::lround(stop_s / s * (n - 1)));
    if (index == 0) {
      route.initial_dwell_s += duration;
    } else if (index + 3 < n && (cuts.empty() || index > cuts.back() + 3)) {
      cuts.push_back(index);
      dwells.push_back(duration);
    }
  }
  cuts.push_back(n - 1);
  dwells.push_back(0.0);
  std::size_t begin = 0;
  for (std::size_t c = 0; c < cuts.size(); ++c) {
    Leg leg;
    for (std::size_t i = begin; i <= cuts[c]; ++i) {
      leg.nodes.push_back({(i - begin) * h, curvature[i]});
    }
    leg.length_m = leg.nodes.back().s_m;
    leg.limits = {{0.0, options.max_speed_mps}};
    leg.dwell_after_s = dwells[c];
    route.legs.push_back(std::move(leg));
    begin = cuts[c];
  }
  ChainLegs(route);
  return route;
}

}  // namespace nav::sim
