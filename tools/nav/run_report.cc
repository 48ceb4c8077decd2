// report.html: one self-contained page beside figures/ (relative paths, no network, no external
// scripts or styles). The metrics cells carry data-value with the exact text of comparison.csv.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "nav/core/error.h"
#include "nav/output/table_writer.h"
#include "run_internal.h"

namespace nav::cli::run {

namespace fs = std::filesystem;

namespace {

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// The figures nav_plot.py writes (same names and order), with the report's captions.
struct FigureInfo {
  const char* file;
  const char* caption;
};
constexpr FigureInfo kFigures[] = {
    {"01_hard_iron.png", "Figure 1: hard-iron calibration (circles, raw and centred)"},
    {"02_soft_iron.png", "Figure 2: soft-iron calibration (hard-iron corrected and calibrated)"},
    {"03_mag_uncalibrated_vs_calibrated.png",
     "Figure 3: uncalibrated vs calibrated magnetometer (closed form and ellipse fit)"},
    {"04_mag_yaw.png", "Figure 4: magnetometer yaw, raw vs calibrated (drive)"},
    {"05_complementary_parts.png",
     "Figure 5: low-pass magnetometer vs high-pass gyro vs complementary-filter yaw"},
    {"06_cf_vs_onboard.png",
     "Figure 6: complementary filter vs the VN-100's onboard yaw (and the smoothers)"},
    {"07_velocity_raw.png", "Figure 7: raw vs offset-corrected forward velocity"},
    {"08_velocity_bias.png", "Figure 8: bias-adjusted forward velocity, closed form vs optimised"},
    {"09_gps_vs_imu_velocity.png", "Figure 9: GPS vs IMU forward velocity"},
    {"10_lateral.png", "Figure 10: omega * Xdot vs y_obs"},
    {"11_trajectory.png", "Figure 11: IMU vs GPS trajectory"},
    {"12_ellipse_fit.png", "Fitted ellipse with its residual distances"},
    {"13_bias_segments.png", "Accelerometer bias segments over time with 95 % intervals"},
    {"14_heading_error.png", "Heading error against the GPS course, every yaw source"},
    {"15_outage_error.png", "GPS-outage error against outage length"},
    {"16_residual_histograms.png",
     "Whitened residuals (residual / sigma) at the solution per factor family, against the "
     "standard normal density"},
    {"17_trajectory_covariance.png",
     "Joint-smoother trajectory with the 95 % ellipses of its position covariance"},
    {"18_holdout.png",
     "Held out: GPS withheld after the split, both estimates against it (track, error over "
     "time)"},
};

bool LowRate(const RunData& d) {
  return d.drive.metadata.HasWarning("imu-low-rate") || d.closed_form.HasWarning("imu-low-rate");
}

void Warnings(std::ostream& h, const std::string& title, const std::vector<Warning>& warnings) {
  h << "<h3>" << Escape(title) << "</h3>\n";
  if (warnings.empty()) {
    h << "<p>none</p>\n";
    return;
  }
  h << "<ul>\n";
  for (const Warning& w : warnings) {
    h << "<li><code>" << Escape(w.code) << "</code> " << Escape(w.message) << "</li>\n";
  }
  h << "</ul>\n";
}

std::string Rate(double hz) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3g", hz);
  return buffer;
}

void LowRateSection(std::ostream& h, const RunData& d) {
  const double rate = d.closed_form.imu_rate_hz;
  h << "<section id=\"low-rate\" class=\"alert\"><h2>What a " << Rate(rate)
    << " Hz IMU limits</h2>\n<p>The loader warned that the drive's IMU ran at " << Rate(rate)
    << " Hz (the VN-100 normally gives 40 Hz). With one sample every " << Number(1.0 / rate)
    << " s:</p><ul>\n"
       "<li><b>Gyro yaw</b>: the trapezoid integral sees a 90 degree turn (about 5 s) in a few "
       "samples, so every turn's shape and much of its angle is lost; the gyro and "
       "complementary-filter yaw and everything dead-reckoned from them drift fast.</li>\n"
       "<li><b>Forward speed</b>: accelerations shorter than a second are missed or aliased, "
       "and the stop detector's one-second windows hold one or two samples, so stops (and the "
       "bias correction at them) are found unreliably.</li>\n"
       "<li><b>Lever arm x_c</b>: omegadot is a difference of yaw rates a second or more apart; "
       "the closed-form x_c and the least-squares x_c are not meaningful.</li>\n"
       "<li><b>Smoothers</b>: keyframes every "
    << d.optimised.result.keyframe_stride
    << " IMU samples (the stride lowered to keep keyframes at most "
    << Number(d.options->optimise.max_keyframe_interval_s)
    << " s apart) are that many seconds apart, longer than the GPS interval; the joint "
       "smoother then mostly follows GPS, and its GPS-outage errors show what the IMU cannot "
       "bridge.</li>\n"
       "<li><b>Magnetometer</b>: heading from the magnetometer does not depend on the rate, so "
       "the calibrated magnetometer yaw remains the most useful IMU heading.</li>\n"
       "</ul><p>Treat this drive's dead-reckoning, speed and x_c figures as the limit of the "
       "data, not of the method; record at 40 Hz to use them.</p></section>\n";
}

void MetricsSection(std::ostream& h, const RunData& d) {
  h << "<h2>Metrics: closed form vs optimised vs onboard</h2>\n"
       "<p>Lower (in magnitude) is better in every row but the counts; the best value of a row is "
       "highlighted. Heading against "
       "the GPS course after removing one constant offset (docs/metrics.md); speed against GPS "
       "speed; GPS-outage errors with the fixes inside each outage withheld (closed form: dead "
       "reckoning from the last fix; optimised: the joint smoother re-solved without them). "
       "The same numbers are in <a href=\"comparison.csv\">comparison.csv</a>.</p>\n"
       "<table id=\"metrics\"><thead><tr><th>group</th><th>metric</th><th>unit</th>"
       "<th>closed form</th><th>optimised</th><th>onboard (VN-100)</th></tr></thead><tbody>\n";
  for (const ComparisonRow& r : d.comparison) {
    const std::string best = r.Best();
    auto cell = [&](const std::string& cls, double value, const std::string& name) {
      h << "<td class=\"" << cls << (best == cls ? " best" : "") << "\" data-value=\""
        << output::NumberText(value) << "\">" << (std::isfinite(value) ? Number(value) : "&ndash;");
      if (!name.empty() && std::isfinite(value)) {
        h << " <span class=\"est\">" << Escape(name) << "</span>";
      }
      h << "</td>";
    };
    h << "<tr data-group=\"" << Escape(r.group) << "\" data-metric=\"" << Escape(r.metric)
      << "\" data-optimised-estimate=\"" << Escape(r.optimised_name) << "\"><td>" << Escape(r.group)
      << "</td><td>" << Escape(r.metric) << "</td><td>" << Escape(r.unit) << "</td>";
    cell("closed_form", r.closed_form, r.closed_form_name);
    cell("optimised", r.optimised, r.optimised_name);
    cell("onboard", r.onboard, "");
    h << "</tr>\n";
  }
  h << "</tbody></table>\n<p>Every closed-form metric (each yaw source, drift horizons) is in "
       "<a href=\"closed_form/metrics.csv\">closed_form/metrics.csv</a>.</p>\n";
}

void ConstantsSection(std::ostream& h, const RunData& d) {
  std::map<std::string, std::pair<double, double>> intervals(d.intervals.begin(),
                                                             d.intervals.end());
  h << "<h2>Estimated constants</h2>\n<table id=\"constants\"><thead><tr><th>name</th>"
       "<th>estimate</th><th>value</th><th>unit</th><th>95 % interval</th></tr></thead><tbody>\n";
  for (const metrics::MetricsRow& r : d.constants) {
    const auto it = r.estimate == "optimised" ? intervals.find(r.metric) : intervals.end();
    h << "<tr><td>" << Escape(r.metric) << "</td><td>" << Escape(r.estimate) << "</td><td>"
      << Number(r.value) << "</td><td>" << Escape(r.unit) << "</td><td>"
      << (it != intervals.end()
              ? "[" + Number(it->second.first) + ", " + Number(it->second.second) + "]"
              : std::string(r.estimate == "optimised" ? "not available" : "&ndash;"))
      << "</td></tr>\n";
  }
  h << "</tbody></table>\n";
  const Optimised& o = d.optimised;
  const pipeline::OptimiseResult& r = o.result;
  if (o.mag_fitted) {
    h << "<p>Magnetometer fit: <code>" << Escape(solvers::MagFitTypeName(r.mag.fit_type))
      << "</code>; observability: " << Escape(r.mag.observability.message) << "; covariance: "
      << Escape(r.mag.covariance_message.empty()
                    ? std::string(r.mag.covariance ? "computed" : "none")
                    : r.mag.covariance_message)
      << ". The intervals of the hard iron and field are value &plusmn; 1.96 &sigma; of the "
         "covariance scaled by the a-posteriori variance factor.</p>\n";
    if (r.mag_from_drive) {
      h << "<p>No circles recording: that fit ran on the drive's own samples and the joint "
           "smoother refined the calibration (globals <code>mag_*</code>); from its heading "
           "factors: "
        << Escape(r.joint.mag_observability.message) << ".</p>\n";
    }
  }
  if (r.lever) {
    h << "<p>Lever arm: " << Escape(r.lever->observability.message)
      << "; covariance: " << Escape(r.lever->covariance_message)
      << ". The report's mean of ratios on the same "
      << "samples gives " << Number(r.lever_mean_of_ratio_m) << " m.</p>\n";
  } else {
    h << "<p>Lever arm not estimated: " << Escape(r.lever_message) << "</p>\n";
  }
  h << "<p>Accelerometer bias: " << Escape(r.speed.message) << "</p>\n";
}

// Per factor family, the RMS of residual / sigma at the solution (optimised/residual_rms.csv).
void ResidualsSection(std::ostream& h, const RunData& d) {
  h << "<h2>Residuals: does each factor's sigma fit the data?</h2>\n<p>Each residual at the "
       "solution divided by the sigma its problem weights it with (robust losses not applied). "
       "For a family whose sigma matches the data the whitened residuals are roughly standard "
       "normal and their RMS is about 1; well above 1 the problem trusts that sensor more than "
       "the data warrant (its sigma is too small), well below 1 less. Histograms: figure "
       "&ldquo;Whitened residuals&rdquo;; values in <a href=\"optimised/residuals.csv\">"
       "optimised/residuals.csv</a>.</p>\n<table id=\"residuals\"><thead><tr><th>factor family"
       "</th><th>residuals</th><th>RMS of residual / sigma</th><th>residual unit</th></tr>"
       "</thead><tbody>\n";
  for (const ResidualFamily& f : d.residual_families) {
    const bool off =
        std::isfinite(f.rms_whitened) && (f.rms_whitened > 2.0 || f.rms_whitened < 0.5);
    h << "<tr><td>" << Escape(f.name) << "</td><td>" << f.count << "</td><td"
      << (off ? " class=\"off\"" : "") << " data-value=\"" << Number(f.rms_whitened) << "\">"
      << Number(f.rms_whitened) << "</td><td>" << Escape(f.unit) << "</td></tr>\n";
  }
  h << "</tbody></table>\n";
}

void FiguresSection(std::ostream& h, const RunData& d) {
  h << "<h2>Figures</h2>\n";
  if (!d.figures_message.empty()) {
    h << "<p class=\"alert\" id=\"figures-missing\">Figures are missing: "
      << Escape(d.figures_message) << "</p>\n";
  }
  std::map<std::string, bool> written;
  for (const std::string& f : d.figures_written) written[fs::path(f).filename().string()] = true;
  for (const FigureInfo& f : kFigures) {
    if (!written.count(f.file)) {
      h << "<p class=\"missing\">" << Escape(f.caption) << ": not drawn</p>\n";
      continue;
    }
    h << "<figure><img src=\"figures/" << f.file << "\" alt=\"" << Escape(f.caption)
      << "\"><figcaption>" << Escape(f.caption) << "</figcaption></figure>\n";
  }
}

void ParametersSection(std::ostream& h, const RunData& d,
                       const std::vector<Progress::Timing>& timings) {
  h << "<h2>Inputs and parameters</h2>\n<p>Calibration: ";
  if (d.has_circles) {
    for (const std::string& f : d.options->calibration_logs)
      h << "<code>" << Escape(f) << "</code> ";
  } else if (!d.options->calibration_file.empty()) {
    h << "calibration file <code>" << Escape(d.options->calibration_file) << "</code>";
  } else {
    h << "none: the magnetometer was calibrated from the drive alone (a fit on its own samples, "
         "refined in the joint smoother)";
  }
  h << "<br>Drive: ";
  for (const std::string& f : d.options->drive_logs) h << "<code>" << Escape(f) << "</code> ";
  h << "<br>Drive: " << d.drive.imu.size() << " IMU samples at " << Rate(d.closed_form.imu_rate_hz)
    << " Hz, " << d.closed_form.gps.size() << " GPS fixes at " << Number(d.closed_form.gps_rate_hz)
    << " Hz.</p>\n<table id=\"parameters\"><thead><tr><th>option</th><th>value</th></tr></thead>"
       "<tbody>\n";
  for (const auto& [name, value] : d.options->parameters) {
    h << "<tr><td>" << Escape(name) << "</td><td>" << Escape(value) << "</td></tr>\n";
  }
  h << "</tbody></table>\n<h3>Stage durations</h3><table><tbody>\n";
  for (const Progress::Timing& t : timings) {
    h << "<tr><td>" << Escape(t.stage) << "</td><td>" << std::fixed << std::setprecision(2)
      << t.seconds << " s</td></tr>\n";
  }
  h << std::defaultfloat << "</tbody></table>\n<h2>Ceres summaries</h2>\n";
  for (const SolverRecord& r : d.optimised.solver_records) {
    h << "<h3>" << Escape(r.name) << "</h3><pre>" << Escape(r.brief) << "\niteration cost |step| "
      << "|gradient|\n";
    for (const std::string& line : r.iterations) h << Escape(line) << "\n";
    h << "</pre>\n";
  }
  h << "<p>GPS-outage evaluation: " << d.optimised.outage_solves
    << " joint-smoother solves (outages of one length grouped at least a minute of GPS "
       "apart).</p>\n";
}

}  // namespace

void WriteReport(const RunData& d, const std::string& dir,
                 const std::vector<Progress::Timing>& timings) {
  const std::string path = (fs::path(dir) / "report.html").string();
  std::ofstream h(path);
  if (!h) throw FileError(path, "cannot open for writing");
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
       "<title>nav run report</title>\n<style>\n"
       "body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}\n"
       "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:2px 8px;"
       "text-align:left}th{background:#eee}\ntd.best{background:#bfe8bf;font-weight:bold}\ntd.off{"
       "background:#f8d7a8}\n"
       ".est{color:#777;font-size:80%}.alert{background:#fff3cd;border:1px solid #e0c060;"
       "padding:0.5em 1em}\n.missing{color:#a00}figure{margin:1em 0}img{max-width:100%;"
       "border:1px solid #ddd}\npre{background:#f6f6f6;padding:0.5em;font-size:80%;"
       "max-height:20em;overflow:auto}\n</style></head>\n<body>\n"
       "<h1>nav run: closed form against optimised</h1>\n";
  if (LowRate(d)) LowRateSection(h, d);
  MetricsSection(h, d);
  ConstantsSection(h, d);
  ResidualsSection(h, d);
  h << "<h2>Warnings</h2>\n";
  if (d.has_circles) Warnings(h, "loading the calibration recording", d.circles.metadata.warnings);
  Warnings(h, "loading the drive", d.drive.metadata.warnings);
  Warnings(h, "closed-form pipeline", d.closed_form.warnings);
  Warnings(h, "optimised pipeline", d.optimised.result.warnings);
  FiguresSection(h, d);
  ParametersSection(h, d, timings);
  h << "<h2>Files</h2><ul>\n";
  for (const std::string& f : d.files) {
    h << "<li><a href=\"" << Escape(f) << "\">" << Escape(f) << "</a></li>\n";
  }
  // After load, every image says whether it loaded (data-natural-width), so a headless browser's
  // dumped DOM shows it.
  h << "</ul>\n<script>\nwindow.addEventListener('load', function () {\n"
       "  var loaded = 0, images = document.images;\n"
       "  for (var i = 0; i < images.length; ++i) {\n"
       "    images[i].setAttribute('data-natural-width', images[i].naturalWidth);\n"
       "    if (images[i].complete && images[i].naturalWidth > 0) ++loaded;\n"
       "  }\n"
       "  document.body.setAttribute('data-images', images.length);\n"
       "  document.body.setAttribute('data-images-loaded', loaded);\n"
       "});\n</script>\n</body></html>\n";
  if (!h) throw FileError(path, "write failed");
}

}  // namespace nav::cli::run
