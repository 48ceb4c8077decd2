// Sweep specs, run generation and result records (docs/sweep.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <boost/program_options.hpp>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "sweep.h"

namespace nav::sweep {
namespace {

namespace po = boost::program_options;

// Spaces, tabs and the CR of a CRLF spec file around a value.
constexpr std::string_view kValueSpaces = " \t\r";

std::vector<std::string> Split(const std::string& s, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, separator)) parts.emplace_back(Trim(part, kValueSpaces));
  return parts;
}

std::string FormatNumber(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", value);
  return text;
}

double ToNumber(const std::string& path, const std::string& key, const std::string& text) {
  try {
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size() && std::isfinite(value)) return value;
  } catch (const std::exception&) {
  }
  throw FileError(path, key + ": expected a number, got '" + text + "'");
}

ParameterSpec ParseParameter(const std::string& path, const std::string& key,
                             const std::string& text) {
  ParameterSpec p;
  p.key = key;
  const auto colon = text.find(':');
  const std::string kind = colon == std::string::npos ? "" : text.substr(0, colon);
  if (kind == "lin" || kind == "log") {
    const std::vector<std::string> f = Split(text.substr(colon + 1), ':');
    if (f.size() != 3) throw FileError(path, key + ": expected " + kind + ":LOW:HIGH:COUNT");
    p.kind = kind;
    p.low = ToNumber(path, key, f[0]);
    p.high = ToNumber(path, key, f[1]);
    const double count = ToNumber(path, key, f[2]);
    if (count < 1 || count != std::floor(count)) {
      throw FileError(path, key + ": COUNT must be a positive integer");
    }
    if (kind == "log" && !(p.low > 0 && p.high > 0)) {
      throw FileError(path, key + ": log range needs LOW, HIGH > 0");
    }
    const int n = static_cast<int>(count);
    for (int i = 0; i < n; ++i) {
      const double u = n == 1 ? 0.0 : static_cast<double>(i) / (n - 1);
      // lin: v = lo + u (hi - lo); log: v = lo (hi/lo)^u.
      p.values.push_back(FormatNumber(kind == "lin" ? p.low + u * (p.high - p.low)
                                                    : p.low * std::pow(p.high / p.low, u)));
    }
  } else {
    p.kind = "list";
    p.values = Split(kind == "list" ? text.substr(colon + 1) : text, ',');
    p.values.erase(std::remove(p.values.begin(), p.values.end(), ""), p.values.end());
    if (p.values.empty()) throw FileError(path, key + ": no values");
  }
  return p;
}

// FNV-1a 64-bit: h = (h xor byte) * 1099511628211, from 14695981039346656037.
std::uint64_t Fnv1a(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string RunId(const SweepSpec& spec, std::size_t drive, const KeyValues& values) {
  std::string key = spec.pipeline == Pipeline::kClosedForm ? "closed-form" : "optimised";
  key += "|" + spec.drives[drive].name;
  for (const auto& [k, v] : spec.base) key += "|base:" + k + "=" + v;
  for (const auto& [k, v] : values) key += "|" + k + "=" + v;
  char id[17];
  std::snprintf(id, sizeof(id), "%016llx", static_cast<unsigned long long>(Fnv1a(key)));
  return id;
}

// Uniform in [0, 1) from the top 53 bits of a 64-bit draw.
double Uniform01(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

// splitmix64: a small portable generator (the same numbers on every platform).
std::uint64_t SplitMix(std::uint64_t* state) {
  std::uint64_t z = (*state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Latin hypercube: for each parameter a random permutation pi of the N strata, and sample k
// takes u = (pi(k) + U[0,1)) / N, mapped to lo + u (hi - lo), lo (hi/lo)^u, or list[floor(u n)].
std::vector<KeyValues> LatinHypercube(const SweepSpec& spec) {
  const std::size_t n = spec.samples;
  std::vector<KeyValues> points(n);
  std::uint64_t state = spec.seed;
  for (const ParameterSpec& p : spec.vary) {
    std::vector<std::size_t> strata(n);
    for (std::size_t i = 0; i < n; ++i) strata[i] = i;
    for (std::size_t i = n; i > 1; --i) std::swap(strata[i - 1], strata[SplitMix(&state) % i]);
    for (std::size_t k = 0; k < n; ++k) {
      const double u = (static_cast<double>(strata[k]) + Uniform01(SplitMix(&state))) / n;
      std::string value;
      if (p.kind == "lin") {
        value = FormatNumber(p.low + u * (p.high - p.low));
      } else if (p.kind == "log") {
        value = FormatNumber(p.low * std::pow(p.high / p.low, u));
      } else {
        value =
            p.values[std::min(p.values.size() - 1, static_cast<std::size_t>(u * p.values.size()))];
      }
      points[k].emplace_back(p.key, value);
    }
  }
  return points;
}

std::vector<KeyValues> Grid(const SweepSpec& spec) {
  std::vector<KeyValues> points = {{}};
  for (const ParameterSpec& p : spec.vary) {
    std::vector<KeyValues> next;
    for (const KeyValues& point : points) {
      for (const std::string& v : p.values) {
        next.push_back(point);
        next.back().emplace_back(p.key, v);
      }
    }
    points = std::move(next);
  }
  return points;
}

// The base point, then each parameter's other values with the rest at base.
std::vector<KeyValues> OneAtATime(const SweepSpec& spec) {
  KeyValues base;
  for (const ParameterSpec& p : spec.vary) base.emplace_back(p.key, p.base);
  std::vector<KeyValues> points = {base};
  for (std::size_t i = 0; i < spec.vary.size(); ++i) {
    for (const std::string& v : spec.vary[i].values) {
      if (v == spec.vary[i].base) continue;
      points.push_back(base);
      points.back()[i].second = v;
    }
  }
  return points;
}

std::string Escape(const std::string& text) {
  std::string out = text;
  for (char& c : out) {
    if (c == '\t' || c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

}  // namespace

SweepSpec ParseSpecText(const std::string& text, const std::string& path) {
  SweepSpec spec;
  spec.path = path;
  spec.text = text;
  std::istringstream in(text);
  po::parsed_options parsed(nullptr);
  try {
    parsed = po::parse_config_file(in, po::options_description(), true);
  } catch (const po::error& e) {
    throw FileError(path, std::string("not a config file: ") + e.what());
  }
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  const auto resolve = [&](const std::string& file) {
    const std::filesystem::path p(file);
    return (p.is_absolute() ? p : folder / p).lexically_normal().string();
  };
  std::map<std::string, std::size_t> drive_index;
  std::map<std::string, std::string> base_values;
  std::vector<std::pair<std::string, std::string>> vary_text;
  std::string design = "grid";
  for (const po::option& o : parsed.options) {
    const std::string& key = o.string_key;
    const std::string value =
        o.value.empty() ? "" : std::string(Trim(o.value.front(), kValueSpaces));
    const auto dot = key.find('.');
    const std::string section = dot == std::string::npos ? "" : key.substr(0, dot);
    const std::string name = dot == std::string::npos ? key : key.substr(dot + 1);
    if (section.empty() && name == "pipeline") {
      if (value == "closed-form") {
        spec.pipeline = Pipeline::kClosedForm;
      } else if (value == "optimised") {
        spec.pipeline = Pipeline::kOptimised;
      } else {
        throw FileError(path, "pipeline: expected closed-form or optimised, got '" + value + "'");
      }
    } else if (section.empty() && name == "design") {
      design = value;
    } else if (section.empty() && name == "samples") {
      spec.samples = static_cast<std::size_t>(ToNumber(path, key, value));
    } else if (section.empty() && name == "seed") {
      spec.seed = static_cast<std::uint64_t>(ToNumber(path, key, value));
    } else if (section.empty() && name == "metrics") {
      for (const std::string& m : Split(value, ',')) {
        if (!m.empty()) spec.metrics.push_back(m);
      }
    } else if (section == "drive") {
      const auto dot2 = name.find('.');
      if (dot2 == std::string::npos) throw FileError(path, key + ": expected [drive.NAME] KEY");
      const std::string drive = name.substr(0, dot2), field = name.substr(dot2 + 1);
      if (!drive_index.count(drive)) {
        drive_index[drive] = spec.drives.size();
        spec.drives.push_back({drive, {}, {}, "", ""});
      }
      DriveSpec& d = spec.drives[drive_index[drive]];
      if (field == "calibration") {
        d.calibration.push_back(resolve(value));
      } else if (field == "log") {
        d.logs.push_back(resolve(value));
      } else if (field == "truth") {
        d.truth_csv = resolve(value);
      } else if (field == "truth-gps") {
        d.truth_gps_csv = resolve(value);
      } else {
        throw FileError(path, key + ": unknown drive key (calibration, log, truth, truth-gps)");
      }
    } else if (section == "base" || section == "vary") {
      if (!IsKnownParameter(name, spec.pipeline)) {
        throw FileError(path, key + ": unknown parameter '" + name + "' (docs/sweep.md)");
      }
      if (section == "base") {
        if (base_values.count(name)) throw FileError(path, key + ": given twice");
        base_values[name] = value;
        spec.base.emplace_back(name, value);
      } else {
        vary_text.emplace_back(name, value);
      }
    } else {
      throw FileError(path, "unknown key '" + key + "'");
    }
  }
  if (design == "grid") {
    spec.design = Design::kGrid;
  } else if (design == "oat") {
    spec.design = Design::kOneAtATime;
  } else if (design == "lhs") {
    spec.design = Design::kLatinHypercube;
  } else {
    throw FileError(path, "design: expected grid, oat or lhs, got '" + design + "'");
  }
  std::set<std::string> seen;
  for (const auto& [key, value] : vary_text) {
    if (!seen.insert(key).second) throw FileError(path, "vary." + key + ": given twice");
    ParameterSpec p = ParseParameter(path, key, value);
    p.base = base_values.count(key) ? base_values[key] : p.values[(p.values.size() - 1) / 2];
    spec.vary.push_back(std::move(p));
  }
  if (spec.drives.empty()) throw FileError(path, "no [drive.NAME] section");
  for (const DriveSpec& d : spec.drives) {
    if (d.logs.empty()) throw FileError(path, "drive." + d.name + ": no log");
  }
  if (spec.design == Design::kLatinHypercube && spec.samples == 0) {
    throw FileError(path, "design = lhs needs samples = N");
  }
  return spec;
}

SweepSpec ReadSpec(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open the sweep spec");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseSpecText(text.str(), path);
}

std::vector<Run> GenerateRuns(const SweepSpec& spec) {
  std::vector<KeyValues> points;
  switch (spec.design) {
    case Design::kGrid:
      points = Grid(spec);
      break;
    case Design::kOneAtATime:
      points = OneAtATime(spec);
      break;
    case Design::kLatinHypercube:
      points = LatinHypercube(spec);
      break;
  }
  std::vector<Run> runs;
  std::set<std::string> ids;
  for (std::size_t d = 0; d < spec.drives.size(); ++d) {
    for (const KeyValues& point : points) {
      Run run{runs.size(), RunId(spec, d, point), d, point};
      if (ids.insert(run.id).second) runs.push_back(std::move(run));  // duplicates run once
    }
  }
  return runs;
}

std::string FormatRecord(const RunRecord& r) {
  char times[64];
  std::snprintf(times, sizeof(times), "%.6f\t%.6f", r.wall_s, r.solver_s);
  std::string line = r.id + "\t" + r.status + "\t" + times + "\t" + Escape(r.error);
  for (const auto& [name, value] : r.metrics) line += "\t" + name + "=" + value;
  return line + "\n";
}

bool ParseRecord(const std::string& line, RunRecord* r) {
  const std::vector<std::string> f = [&] {
    std::vector<std::string> parts;
    std::size_t start = 0;
    while (true) {
      const auto tab = line.find('\t', start);
      parts.push_back(line.substr(start, tab == std::string::npos ? tab : tab - start));
      if (tab == std::string::npos) return parts;
      start = tab + 1;
    }
  }();
  if (f.size() < 5 || f[0].size() != 16) return false;
  *r = RunRecord{};
  r->id = f[0];
  r->status = f[1];
  try {
    r->wall_s = std::stod(f[2]);
    r->solver_s = std::stod(f[3]);
  } catch (const std::exception&) {
    return false;
  }
  r->error = f[4];
  for (std::size_t i = 5; i < f.size(); ++i) {
    const auto eq = f[i].find('=');
    if (eq == std::string::npos) return false;
    r->metrics.emplace_back(f[i].substr(0, eq), f[i].substr(eq + 1));
  }
  return true;
}

Slice ParseSlice(const std::string& text) {
  const auto slash = text.find('/');
  try {
    if (slash != std::string::npos) {
      const Slice s{std::stoul(text.substr(0, slash)), std::stoul(text.substr(slash + 1))};
      if (s.count > 0 && s.index < s.count) return s;
    }
  } catch (const std::exception&) {
  }
  throw Error("--slice '" + text + "': expected I/N with 0 <= I < N");
}

}  // namespace nav::sweep
