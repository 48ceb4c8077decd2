#!/usr/bin/env python3
"""Figures of a `nav run` output folder (docs/usage.md).

    python3 tools/plot/nav_plot.py RUN_DIR [--jobs N] [--only LIST | --skip LIST]
        [--defer LIST --wait-for FILE [--writer PID]]

Reads the CSV files nav run wrote (closed_form/*.csv, optimised/*.csv, heading_error.csv,
outage.csv, holdout.csv, optimised/position_covariance_utm.csv; docs/formats/outputs.md) and writes PNGs into
RUN_DIR/figures/: the lab report's eleven figures with the optimised estimates overlaid where
both exist, and seven figures of what the optimisation adds.
Prints "wrote figures/NAME.png" per figure; a figure whose inputs are missing is skipped with a
message on stderr. Exit status 0 when every figure was drawn, 1 when some were skipped, 3 when
matplotlib or numpy is missing. The figures are drawn by N worker processes (default: the
machine's cores), the slowest first, each line thinned to at most MAX_LINE_POINTS points before
it is rendered (a figure of 8 inches at 90 dpi cannot show more); the messages come in the
figures' order. --only / --skip LIST draws only / all but the figures numbered in LIST;
--defer LIST --wait-for FILE draws the figures of LIST last, once FILE exists and says "draw"
(never when the process --writer PID ends before; nav run: the figures of the evaluation's files, outage.csv and holdout.csv, drawn by the same
process after the others, which it drew while the evaluation ran).
"""
import contextlib
import csv
import io
import math
import multiprocessing
import os
import sys
import time

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse
    import numpy as np
except ImportError as error:  # pragma: no cover - depends on the machine
    sys.stderr.write(
        "nav_plot.py: %s. Install matplotlib and numpy (Debian: apt-get install "
        "python3-matplotlib python3-numpy, or tools/install_deps.sh)\n" % error)
    sys.exit(3)

UT = 1e6  # tesla -> microtesla
DEG = 180.0 / math.pi
CF_COLOR, OPT_COLOR, GPS_COLOR, ONBOARD_COLOR = "tab:blue", "tab:red", "black", "tab:green"
MAX_LINE_POINTS = 4000  # per line of a figure: about 5 points per pixel column at 8 in, 90 dpi


def thin_indices(x, y, max_points):
    """Indices of at most ~max_points samples of a line that draw like all of them: for a line
    over increasing x, the first, the lowest and the highest y and the last of each of
    max_points / 4 equal runs, in order (the envelope a dense line fills); for markers or
    unordered x, every k-th sample."""
    n = len(x)
    if n <= max_points:
        return None
    buckets = max(1, max_points // 4)
    ordered = np.all(np.diff(x) >= 0) if np.all(np.isfinite(x)) else False
    if not ordered:
        return np.arange(0, n, int(math.ceil(n / float(max_points))))
    edges = np.linspace(0, n, buckets + 1).astype(int)
    keep = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        if hi <= lo:
            continue
        part = y[lo:hi]
        finite = np.isfinite(part)
        picks = [lo, hi - 1]
        if finite.any():
            index = np.flatnonzero(finite)
            picks += [lo + index[np.argmin(part[finite])], lo + index[np.argmax(part[finite])]]
        keep.extend(sorted(set(picks)))
    return np.array(keep)


def thin_lines(fig, max_points=MAX_LINE_POINTS):
    """Thins every line of the figure (thin_indices); the axes keep the limits of all data."""
    for ax in fig.axes:
        for line in ax.get_lines():
            x = np.asarray(line.get_xdata(), dtype=float)
            y = np.asarray(line.get_ydata(), dtype=float)
            if x.shape != y.shape or x.ndim != 1:
                continue
            if len(x) <= max_points:
                continue
            if line.get_linestyle() in ("None", "", " "):  # markers: every k-th
                keep = np.arange(0, len(x), int(math.ceil(len(x) / float(max_points))))
            else:
                keep = thin_indices(x, y, max_points)
            line.set_data(x[keep], y[keep])


try:  # optional: pandas' C parser reads the long series about 10x faster than the csv module
    import pandas
except ImportError:  # pragma: no cover - depends on the machine
    pandas = None


def read_columns(path):
    """CSV with a header -> dict of numpy arrays (text columns kept as lists)."""
    if pandas is not None:
        frame = pandas.read_csv(path, float_precision="round_trip")
        if len(frame) == 0 or all(frame[name].dtype.kind in "fiuO" for name in frame.columns):
            # Numbers as floats; a text column (pandas' object) as an array of its strings, as
            # the csv module below reads it (a column of numbers and text: the csv module).
            out = {}
            for name in frame.columns:
                column = frame[name]
                if len(frame) and column.dtype.kind == "O":
                    if not all(isinstance(v, str) for v in column):
                        break
                    out[name] = column.to_numpy(dtype=object)
                else:
                    out[name] = column.to_numpy(dtype=float)
            else:
                return out
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError("%s is empty" % path)
    header, body = rows[0], rows[1:]
    out = {}
    for i, name in enumerate(header):
        values = [r[i] if i < len(r) else "nan" for r in body]
        try:
            out[name] = np.array([float(v) if v != "" else math.nan for v in values])
        except ValueError:
            out[name] = values
    return out


def read_named_values(path):
    """name,value,unit,sigma,ci95_low,ci95_high CSV -> dict name -> float (numeric values)."""
    values = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            try:
                values[row["name"]] = float(row["value"])
            except ValueError:
                pass
    return values


class Plotter:
    def __init__(self, run_dir):
        self.run_dir = run_dir
        self.figure_dir = os.path.join(run_dir, "figures")
        os.makedirs(self.figure_dir, exist_ok=True)
        self.skipped = 0
        self.cache = {}

    def path(self, name):
        return os.path.join(self.run_dir, name)

    def has(self, name):
        return os.path.exists(self.path(name))

    def csv(self, name):
        if name not in self.cache:
            self.cache[name] = read_columns(self.path(name))
        return self.cache[name]

    def save(self, fig, name, title):
        fig.suptitle(title)
        thin_lines(fig)
        for ax in fig.axes:
            handles, _ = ax.get_legend_handles_labels()
            if handles:
                ax.legend(fontsize="small")
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(self.figure_dir, name), dpi=90)
        plt.close(fig)
        print("wrote figures/%s" % name)

    def run(self, name, function):
        try:
            function(name)
        except Exception as error:  # one figure's problem never stops the others
            self.skipped += 1
            plt.close("all")
            sys.stderr.write("skipped %s: %s\n" % (name, error))

    # ---- the report's figures ------------------------------------------------------------------

    def mag_plane(self, name, title, layers, fit_label=None, extra=None):
        """Circles samples in the horizontal magnetometer plane [uT]: `layers` are (column
        prefix of closed_form/calibration.csv, colour, label); `fit_label` adds the ellipse fit's
        calibrated samples; `extra(ax, c)` draws more."""
        c = self.csv("closed_form/calibration.csv")
        fig, ax = plt.subplots(figsize=(6.5, 6))
        for prefix, color, label in layers:
            ax.plot(c["mag_x_%s_T" % prefix] * UT,
                    c["mag_y_%s_T" % prefix] * UT, ".", ms=1.5, color=color, label=label)
        if fit_label and self.has("optimised/mag_fit.csv"):
            o = self.csv("optimised/mag_fit.csv")
            ax.plot(o["mag_x_calibrated_T"] * UT, o["mag_y_calibrated_T"] * UT, ".", ms=1.5,
                    color=OPT_COLOR, label=fit_label)
        if extra:
            extra(ax, c)
        ax.set_xlabel("magnetic field x (vehicle) [uT]")
        ax.set_ylabel("magnetic field y (vehicle) [uT]")
        ax.set_aspect("equal", "datalim")
        self.save(fig, name, title)

    def hard_iron(self, name):
        def centres(ax, c):
            if not self.has("optimised/mag_calibration.csv"):
                return
            p = read_named_values(self.path("optimised/mag_calibration.csv"))
            cx = 0.5 * (np.nanmax(c["mag_x_raw_T"]) + np.nanmin(c["mag_x_raw_T"]))
            cy = 0.5 * (np.nanmax(c["mag_y_raw_T"]) + np.nanmin(c["mag_y_raw_T"]))
            ax.plot([cx * UT], [cy * UT], "x", color=CF_COLOR, ms=12, mew=2,
                    label="centre, closed form")
            ax.plot([p["hard_iron_x"] * UT], [p["hard_iron_y"] * UT], "+", color=OPT_COLOR,
                    ms=14, mew=2, label="centre, ellipse fit")

        self.mag_plane(name, "Hard-iron calibration (circles)",
                       [("raw", "tab:gray", "raw"),
                        ("hard_iron", CF_COLOR, "hard-iron corrected (closed form)")],
                       extra=centres)

    def soft_iron(self, name):
        self.mag_plane(name, "Soft-iron calibration (circles)",
                       [("hard_iron", "tab:gray", "hard-iron corrected"),
                        ("calibrated", CF_COLOR, "soft-iron calibrated (closed form)")],
                       fit_label="calibrated (ellipse fit)")

    def mag_calibrated(self, name):
        self.mag_plane(name, "Uncalibrated vs calibrated magnetometer",
                       [("raw", "tab:gray", "uncalibrated"),
                        ("calibrated", CF_COLOR, "calibrated (closed form)")],
                       fit_label="calibrated (ellipse fit)")

    def time_series(self, name, title, ylabel, lines):
        """One axes of series against t_s. `lines`: (CSV file, column, scale, label, style,
        optional); an optional line is left out when its file is absent (the optimised files
        without circles), and a column without a finite value is left out (no onboard yaw).
        style["unwrap"] unwraps an angle wrapped to [-pi, pi] (the local-ENU files) first."""
        fig, ax = plt.subplots(figsize=(10, 4.5))
        for path, column, scale, label, style, optional in lines:
            if optional and not self.has(path):
                continue
            table = self.csv(path)
            values = table[column]
            if not np.isfinite(values).any():
                continue
            style = dict(style)
            if style.pop("unwrap", False):
                values = np.array(values)
                finite = np.isfinite(values)
                values[finite] = np.unwrap(values[finite])
            ax.plot(table["t_s"], values * scale, label=label, **style)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        self.save(fig, name, title)

    def mag_yaw(self, name):
        self.time_series(name, "Magnetometer yaw: calibrated vs raw (drive)",
                         "magnetometer yaw, ENU (unwrapped) [deg]", [
                             ("closed_form/yaw.csv", "yaw_mag_raw_rad", DEG, "raw",
                              dict(lw=0.8, color="tab:gray"), False),
                             ("closed_form/yaw.csv", "yaw_mag_calibrated_rad", DEG,
                              "calibrated (closed form)", dict(lw=0.8, color=CF_COLOR), False),
                             ("optimised/mag_yaw.csv", "yaw_mag_optimised_rad", DEG,
                              "calibrated (ellipse fit)", dict(lw=0.8, color=OPT_COLOR), True)])

    def complementary_parts(self, name):
        self.time_series(name, "Low-pass magnetometer vs high-pass gyro vs complementary filter",
                         "yaw, ENU (unwrapped) [deg]", [
                             ("closed_form/yaw.csv", "cf_mag_part_rad", DEG,
                              "low-pass magnetometer yaw", dict(lw=0.8), False),
                             ("closed_form/yaw.csv", "cf_gyro_part_rad", DEG, "high-pass gyro yaw",
                              dict(lw=0.8), False),
                             ("closed_form/yaw.csv", "yaw_complementary_rad", DEG,
                              "complementary filter", dict(lw=1.2, color="black"), False)])

    def cf_vs_onboard(self, name):
        self.time_series(name, "Complementary filter vs onboard IMU yaw",
                         "yaw, ENU (unwrapped) [deg]", [
                             ("closed_form/yaw.csv", "yaw_complementary_rad", DEG,
                              "complementary filter (closed form)", dict(lw=0.8, color=CF_COLOR),
                              False),
                             ("closed_form/yaw.csv", "yaw_onboard_rad", DEG, "VN-100 onboard yaw",
                              dict(lw=0.8, color=ONBOARD_COLOR), False),
                             ("optimised/yaw_smoother.csv", "yaw_enu_rad", DEG,
                              "yaw smoother (optimised)",
                              dict(lw=0.8, color=OPT_COLOR, unwrap=True), True),
                             ("optimised/trajectory_utm.csv", "yaw_enu_rad", DEG,
                              "joint smoother (optimised)",
                              dict(lw=0.8, ls="--", color="tab:purple"), True)])

    def velocity_raw(self, name):
        self.time_series(name, "Raw vs offset-corrected forward velocity",
                         "forward velocity [m/s]", [
                             ("closed_form/forward_velocity.csv", "speed_raw_mps", 1.0,
                              "raw integral of accel x", dict(lw=0.8), False),
                             ("closed_form/forward_velocity.csv", "speed_offset_removed_mps", 1.0,
                              "after offset removal", dict(lw=0.8), False)])

    def velocity_bias(self, name):
        self.time_series(name, "Bias-adjusted forward velocity", "forward velocity [m/s]", [
            ("closed_form/forward_velocity.csv", "speed_mps", 1.0, "bias-adjusted (closed form)",
             dict(lw=0.8, color=CF_COLOR), False),
            ("optimised/speed.csv", "speed_mps", 1.0, "speed + bias segments (optimised)",
             dict(lw=0.8, color=OPT_COLOR), True)])

    def gps_vs_imu_velocity(self, name):
        self.time_series(name, "GPS vs IMU velocity", "forward velocity [m/s]", [
            ("closed_form/gps_velocity.csv", "speed_mps", 1.0, "GPS",
             dict(ls="none", marker=".", ms=2, color=GPS_COLOR), False),
            ("closed_form/forward_velocity.csv", "speed_mps", 1.0, "IMU (closed form)",
             dict(lw=0.8, color=CF_COLOR), False),
            ("optimised/trajectory.csv", "speed_mps", 1.0, "joint smoother (optimised)",
             dict(lw=0.8, color=OPT_COLOR), True)])

    def lateral(self, name):
        self.time_series(name, "omega * Xdot vs y_obs", "lateral acceleration [m/s^2]", [
            ("closed_form/lateral.csv", "y_obs_mps2", 1.0, "y_obs (accel y)",
             dict(lw=0.6, color="tab:gray"), False),
            ("closed_form/lateral.csv", "omega_xdot_mps2", 1.0, "omega * Xdot (closed-form speed)",
             dict(lw=0.8, color=CF_COLOR), False)])

    def trajectory(self, name):
        g = self.csv("closed_form/gps.csv")
        d = self.csv("closed_form/dead_reckoning.csv")
        fig, ax = plt.subplots(figsize=(7.5, 7))
        ax.plot(g["east_m"], g["north_m"], ".", ms=2, color=GPS_COLOR, label="GPS")
        ax.plot(d["east_aligned_m"], d["north_aligned_m"], lw=0.9, color=CF_COLOR,
                label="IMU dead reckoning (closed form)")
        if self.has("optimised/trajectory_utm.csv"):
            j = self.csv("optimised/trajectory_utm.csv")
            ax.plot(j["east_m"], j["north_m"], lw=0.9, color=OPT_COLOR,
                    label="joint smoother (optimised)")
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
        ax.set_aspect("equal", "datalim")
        self.save(fig, name, "IMU vs GPS trajectory")

    # ---- what the optimisation adds ------------------------------------------------------------

    def ellipse_fit(self, name):
        o = self.csv("optimised/mag_fit.csv")
        p = read_named_values(self.path("optimised/mag_calibration.csv"))
        w = np.array([[p["soft_iron_w11"], p["soft_iron_w12"]],
                      [p["soft_iron_w12"], p["soft_iron_w22"]]])
        c = np.array([p["hard_iron_x"], p["hard_iron_y"]])
        a = np.linspace(0, 2 * math.pi, 361)
        # The fitted curve in sensor space: m = c + W^-1 F (cos a, sin a).
        curve = c[:, None] + np.linalg.solve(w, p["field_horizontal"] * np.vstack(
            [np.cos(a), np.sin(a)]))
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.5))
        ax.plot(o["mag_x_raw_T"] * UT, o["mag_y_raw_T"] * UT, ".", ms=1.5, color="tab:gray",
                label="samples")
        ax.plot(curve[0] * UT, curve[1] * UT, color=OPT_COLOR, lw=1.5, label="fitted ellipse")
        if self.has("closed_form/calibration.csv"):
            k = self.csv("closed_form/calibration.csv")
            ax.plot(k["mag_x_raw_T"][:1] * UT, k["mag_y_raw_T"][:1] * UT, "o", color="tab:gray",
                    ms=0)  # same axes as figure 1
        ax.set_xlabel("magnetic field x [uT]")
        ax.set_ylabel("magnetic field y [uT]")
        ax.set_aspect("equal", "datalim")
        ax.set_title("samples and fit")
        ax2.plot(o["t_s"], o["distance_T"] * UT, ".", ms=1.5, color=OPT_COLOR,
                 label="distance to the ellipse")
        ax2.set_xlabel("time [s]")
        ax2.set_ylabel("residual distance [uT]")
        ax2.set_title("residuals")
        self.save(fig, name, "Fitted ellipse with residuals")

    def bias_segments(self, name):
        b = self.csv("optimised/bias_segments.csv")
        fig, ax = plt.subplots(figsize=(10, 4.5))
        for i in range(len(b["start_s"])):
            t = [b["start_s"][i], b["end_s"][i]]
            v = b["bias_mps2"][i]
            s = b["sigma_mps2"][i]
            ax.plot(t, [v, v], color=OPT_COLOR, lw=2, label="bias segment (optimised)"
                    if i == 0 else None)
            if np.isfinite(s):
                ax.fill_between(t, [v - 1.96 * s] * 2, [v + 1.96 * s] * 2, color=OPT_COLOR,
                                alpha=0.25, label="95 % interval" if i == 0 else None)
        if self.has("closed_form/stationary_windows.csv"):
            w = self.csv("closed_form/stationary_windows.csv")
            if len(w["end_s"]):
                ax.plot(w["end_s"], w["accel_bias_mps2"], "o", color=CF_COLOR,
                        label="cumulative bias at stops (closed form)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("forward accelerometer bias [m/s^2]")
        self.save(fig, name, "Accelerometer bias segments over time")

    def heading_error(self, name):
        h = self.csv("heading_error.csv")
        fig, ax = plt.subplots(figsize=(10, 5))
        sources = list(dict.fromkeys(h["source"]))
        for source in sources:
            mask = np.asarray(h["source"], dtype=object) == source
            err = h["error_deg"][mask]
            rms = math.sqrt(np.nanmean(err ** 2)) if len(err) else float("nan")
            ax.plot(h["t_s"][mask], err, ".", ms=2.5,
                    label="%s (RMS %.1f deg)" % (source, rms))
        ax.set_xlabel("time [s]")
        ax.set_ylabel("heading minus GPS course, offset removed [deg]")
        self.save(fig, name, "Heading error against GPS course, every yaw source")

    def outage_error(self, name):
        o = self.csv("outage.csv")
        fig, ax = plt.subplots(figsize=(7.5, 5))
        for method, color in (("closed_form_dr", CF_COLOR), ("joint_smoother", OPT_COLOR)):
            mask = np.asarray(o["method"], dtype=object) == method
            if not mask.any():
                continue
            ax.plot(o["duration_s"][mask], o["mean_error_m"][mask], "o-", color=color,
                    label="%s, mean" % method)
            ax.plot(o["duration_s"][mask], o["max_error_m"][mask], "s--", color=color,
                    label="%s, max" % method)
        ax.set_xlabel("outage length [s]")
        ax.set_ylabel("position error inside the outage [m]")
        ax.set_yscale("log")
        self.save(fig, name, "GPS-outage error against outage length")

    def residual_histograms(self, name):
        r = self.csv("optimised/residuals.csv")
        families = list(dict.fromkeys(r["family"]))
        cols = 3
        rows = max(1, math.ceil(len(families) / cols))
        fig, axes = plt.subplots(rows, cols, figsize=(12, 3.4 * rows), squeeze=False)
        for ax, family in zip(axes.flat, families):
            mask = np.asarray(r["family"], dtype=object) == family
            values = r["whitened"][mask]
            values = values[np.isfinite(values)]
            rms = math.sqrt(np.mean(values ** 2)) if len(values) else float("nan")
            # Range: at least +-4 sigma, else what holds 99 % of the residuals (the rest clipped
            # into the end bins, so every residual is counted).
            half = max(4.0, float(np.percentile(np.abs(values), 99))) if len(values) else 4.0
            ax.hist(np.clip(values, -half, half), bins=60, range=(-half, half), density=True,
                    color=OPT_COLOR, alpha=0.7, label="%d residuals, RMS %.2f" % (len(values), rms))
            x = np.linspace(-half, half, 400)
            ax.plot(x, np.exp(-0.5 * x ** 2) / math.sqrt(2 * math.pi), color="black", lw=1.2,
                    label="standard normal")
            unit = r["unit"][int(np.argmax(mask))]
            ax.set_title("%s (residual in %s / sigma)" % (family, unit), fontsize="medium")
            ax.set_xlabel("whitened residual, residual / sigma [-]")
            ax.set_ylabel("density [-]")
        for ax in list(axes.flat)[len(families):]:
            ax.axis("off")
        self.save(fig, name, "Whitened residuals per factor family (RMS ~1 when the sigma fits)")

    def trajectory_covariance(self, name):
        j = self.csv("optimised/trajectory_utm.csv")
        c = self.csv("optimised/position_covariance_utm.csv")
        fig, ax = plt.subplots(figsize=(7.5, 7))
        ax.plot(j["east_m"], j["north_m"], lw=0.9, color=OPT_COLOR, label="joint smoother")
        if self.has("optimised/gps_fixes.csv"):
            g = self.csv("optimised/gps_fixes.csv")
            ax.plot(g["east_m"], g["north_m"], ".", ms=2, color=GPS_COLOR, label="GPS fixes")
        title = "Joint-smoother trajectory with 95 % position ellipses"
        if len(c["t_s"]) == 0:
            ax.text(0.5, 0.97, "no position covariance: the joint smoother gave none\n"
                    "(optimised/position_covariance_utm.csv is empty), so no ellipses are drawn",
                    transform=ax.transAxes, ha="center", va="top", fontsize="medium",
                    bbox=dict(facecolor="white", edgecolor="tab:gray"))
            title = "Joint-smoother trajectory (no state covariance available)"
            print("note %s: no position covariance in optimised/position_covariance_utm.csv, "
                  "no ellipses drawn" % name)
        else:
            # 95 % ellipse of a 2D Gaussian with covariance C: semi-axes sqrt(5.991 lambda_i)
            # along C's eigenvectors (5.991 = chi-square quantile, 2 degrees of freedom, 0.95).
            covs = [np.array([[c["cov_ee_m2"][i], c["cov_en_m2"][i]],
                              [c["cov_en_m2"][i], c["cov_nn_m2"][i]]]) for i in range(len(c["t_s"]))]
            axes = [np.sqrt(5.991 * np.clip(np.linalg.eigvalsh(m), 0, None)) for m in covs]
            # Metre-sized ellipses vanish on a kilometre track: enlarge them all by one stated
            # factor so the median major semi-axis is about 1 % of the track's extent.
            extent = max(np.nanmax(j["east_m"]) - np.nanmin(j["east_m"]),
                         np.nanmax(j["north_m"]) - np.nanmin(j["north_m"]), 1.0)
            median_major = float(np.median([a[1] for a in axes])) or 1.0
            scale = max(1.0, round(0.01 * extent / median_major))
            step = max(1, len(covs) // 150)
            for n, i in enumerate(range(0, len(covs), step)):
                values, vectors = np.linalg.eigh(covs[i])
                angle = math.degrees(math.atan2(vectors[1, 1], vectors[0, 1]))
                ax.add_patch(Ellipse((c["east_m"][i], c["north_m"][i]), 2 * scale * axes[i][1],
                                     2 * scale * axes[i][0], angle=angle, fill=False,
                                     color="tab:purple", lw=0.7,
                                     label=("95 % ellipse of the smoother's position" +
                                            (" (axes x%g)" % scale if scale > 1 else ""))
                                     if n == 0 else None))
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
        ax.set_aspect("equal", "datalim")
        self.save(fig, name, title)

    def holdout(self, name):
        """Held-out evaluation (holdout.csv): the GPS withheld after the split, the closed-form
        dead reckoning and the held-out joint solve against it; left the tracks, right the
        distance to each withheld fix against the time since the split."""
        h = self.csv("holdout.csv")
        fig, (track, error) = plt.subplots(1, 2, figsize=(13, 5.5))
        first = True
        for method, color, label in (("closed_form_dr", CF_COLOR, "closed-form dead reckoning"),
                                     ("joint_smoother", OPT_COLOR, "joint smoother, GPS withheld")):
            mask = np.asarray(h["method"], dtype=object) == method
            if not mask.any():
                continue
            if first:
                track.plot(h["gps_east_m"][mask], h["gps_north_m"][mask], ".", color=GPS_COLOR,
                           ms=2.5, label="GPS after the split (withheld)")
                first = False
            track.plot(h["east_m"][mask], h["north_m"][mask], "-", color=color, lw=1.2,
                       label=label)
            t = h["t_s"][mask]
            err = h["error_m"][mask]
            rms = math.sqrt(np.nanmean(err ** 2)) if len(err) else float("nan")
            error.plot(t - t[0], err, "-", color=color, label="%s (RMS %.1f m)" % (label, rms))
        track.set_xlabel("east [m]")
        track.set_ylabel("north [m]")
        track.set_aspect("equal", "datalim")
        error.set_xlabel("time since the split [s]")
        error.set_ylabel("distance to the withheld GPS fix [m]")
        self.save(fig, name, "Held out: GPS withheld after the split")


FIGURES = [
    ("01_hard_iron.png", Plotter.hard_iron),
    ("02_soft_iron.png", Plotter.soft_iron),
    ("03_mag_uncalibrated_vs_calibrated.png", Plotter.mag_calibrated),
    ("04_mag_yaw.png", Plotter.mag_yaw),
    ("05_complementary_parts.png", Plotter.complementary_parts),
    ("06_cf_vs_onboard.png", Plotter.cf_vs_onboard),
    ("07_velocity_raw.png", Plotter.velocity_raw),
    ("08_velocity_bias.png", Plotter.velocity_bias),
    ("09_gps_vs_imu_velocity.png", Plotter.gps_vs_imu_velocity),
    ("10_lateral.png", Plotter.lateral),
    ("11_trajectory.png", Plotter.trajectory),
    ("12_ellipse_fit.png", Plotter.ellipse_fit),
    ("13_bias_segments.png", Plotter.bias_segments),
    ("14_heading_error.png", Plotter.heading_error),
    ("15_outage_error.png", Plotter.outage_error),
    ("16_residual_histograms.png", Plotter.residual_histograms),
    ("17_trajectory_covariance.png", Plotter.trajectory_covariance),
    ("18_holdout.png", Plotter.holdout),
]


# Relative drawing cost of the slow figures (CPU seconds on the 15-minute simulated drive, reads
# included; the others about 0.15 s): handed out first, so that no worker is left with a slow
# figure at the end while the others are idle.
COST = {"16_residual_histograms.png": 1.0, "17_trajectory_covariance.png": 0.76,
        "18_holdout.png": 0.39, "04_mag_yaw.png": 0.23, "07_velocity_raw.png": 0.21}

_worker_plotter = None  # one Plotter per worker process: the CSV reads shared by its figures


def _start_worker(run_dir):
    global _worker_plotter
    _worker_plotter = Plotter(run_dir)


def draw_one(index, plotter=None):
    """Draws FIGURES[index] with `plotter` (default: this worker's); returns (index, skipped,
    stdout text, stderr text)."""
    plotter = plotter or _worker_plotter
    name, function = FIGURES[index]
    before = plotter.skipped
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        plotter.run(name, lambda n, f=function: f(plotter, n))
    return index, plotter.skipped > before, stdout.getvalue(), stderr.getvalue()


def select(spec):
    """'4,15,18' -> the FIGURES indices whose number is listed (None for a bad list)."""
    numbers = [s.strip() for s in spec.split(",") if s.strip()]
    if not numbers or not all(n.isdigit() for n in numbers):
        return None
    wanted = {int(n) for n in numbers}
    return [i for i, (name, _) in enumerate(FIGURES) if int(name[:2]) in wanted]


def parse_args(argv):
    """RUN_DIR [--jobs N] [--only LIST | --skip LIST] [--defer LIST --wait-for FILE [--writer
    PID]] -> (run_dir, jobs, figure indices, deferred indices, file, pid); None when the
    arguments are bad."""
    rest, jobs, run_dir = argv[1:], os.cpu_count() or 1, None
    chosen, deferred, wait_for, writer = list(range(len(FIGURES))), [], None, None
    while rest:
        flag = rest.pop(0)
        if flag == "--jobs" and rest and rest[0].isdigit() and int(rest[0]) > 0:
            jobs = int(rest.pop(0))
        elif flag in ("--only", "--skip", "--defer") and rest and select(rest[0]) is not None:
            listed = select(rest.pop(0))
            if flag == "--defer":
                deferred = listed
            else:
                chosen = [i for i in chosen if (i in listed) == (flag == "--only")]
        elif flag == "--wait-for" and rest:
            wait_for = rest.pop(0)
        elif flag == "--writer" and rest and rest[0].isdigit():
            writer = int(rest.pop(0))
        elif run_dir is None and not flag.startswith("--"):
            run_dir = flag
        else:
            return None
    if run_dir is None or not os.path.isdir(run_dir) or (wait_for is None) != (not deferred):
        return None
    deferred = [i for i in chosen if i in deferred]
    return run_dir, jobs, [i for i in chosen if i not in deferred], deferred, wait_for, writer


def alive(pid):
    """Whether process `pid` still runs (None: no process to watch)."""
    if pid is None:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def wait_for_go(path, pid):
    """Waits until `path` exists; True when it says "draw" (the deferred figures' files are
    written), False otherwise (the run stopped, or process `pid` that was to write it ended)."""
    while not os.path.exists(path):
        if not alive(pid):
            return False
        time.sleep(0.05)
    with open(path) as f:
        return f.read().strip() == "draw"


def draw(run_dir, jobs, indices, plotter):
    """Draws FIGURES[i] for i in indices, the slowest first, each to the next free worker of
    `jobs` (one: in this process, with `plotter`)."""
    order = sorted(indices, key=lambda i: -COST.get(FIGURES[i][0], 0.15))
    jobs = max(1, min(jobs, len(order)))
    if jobs == 1:
        return [draw_one(i, plotter) for i in order]
    with multiprocessing.get_context("fork").Pool(jobs, _start_worker, (run_dir,)) as pool:
        return list(pool.imap_unordered(draw_one, order, chunksize=1))


def main(argv):
    parsed = parse_args(argv)
    if parsed is None:
        sys.stderr.write("usage: nav_plot.py RUN_DIR [--jobs N] [--only LIST | --skip LIST] "
                         "[--defer LIST --wait-for FILE [--writer PID]] (RUN_DIR: the output "
                         "folder of nav run; N worker processes, default the machine's cores; "
                         "LIST: figure numbers, e.g. 15,18; the deferred figures are drawn once "
                         "FILE exists and says draw, never if process PID ends before)\n")
        return 2
    run_dir, jobs, now, deferred, wait_for, writer = parsed
    plotter = Plotter(run_dir)  # the CSV reads shared by the figures drawn in this process
    results = draw(run_dir, jobs, now, plotter)
    if deferred and wait_for_go(wait_for, writer):
        results += draw(run_dir, jobs, deferred, plotter)
    skipped = 0
    for _, was_skipped, stdout, stderr in sorted(results):
        sys.stdout.write(stdout)
        sys.stderr.write(stderr)
        skipped += was_skipped
    return 1 if skipped else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
