// The merge of a sweep's part files into results.csv (one row per run) and summary.csv (each
// parameter's effect on each metric, ranked) (docs/sweep.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "nav/core/error.h"
#include "sweep.h"
#include "sweep_records.h"

namespace nav::sweep {

namespace {

namespace fs = std::filesystem;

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
      if (k > 0 && !(FormatMetric(effects[k].first) == FormatMetric(effects[k - 1].first)))
        rank = k + 1;
      summary << CsvField(m) << "," << spec.vary[effects[k].second].key << "," << method << ","
              << FormatMetric(effects[k].first) << "," << rank << "\n";
    }
  }
  WriteAtomically((fs::path(out_dir) / "summary.csv").string(), summary.str());
  return missing;
}

}  // namespace nav::sweep
