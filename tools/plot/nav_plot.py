#!/usr/bin/env python3
"""Figures of a `nav run` output folder (docs/usage.md).

    python3 tools/plot/nav_plot.py RUN_DIR

Reads the CSV files nav run wrote (closed_form/*.csv, optimised/*.csv, heading_error.csv,
outage.csv) and writes PNGs into RUN_DIR/figures/: the lab report's eleven figures with the
optimised estimates overlaid where both exist, and six figures of what the optimisation adds.
Prints "wrote figures/NAME.png" per figure; a figure whose inputs are missing is skipped with a
message on stderr. Exit status 0 when every figure was drawn, 1 when some were skipped, 3 when
matplotlib or numpy is missing.
"""
import csv
import math
import os
import sys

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


def read_columns(path):
    """CSV with a header -> dict of numpy arrays (text columns kept as lists)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError("%s is empty" % path)
    header, body = rows[0], rows[1:]
    out = {}
    for i, name in enumerate(header):
        values = [r[i] if i < len(r) else "nan" for r in body]
        try:
            out[name] = np.array([float(v) for v in values])
        except ValueError:
            out[name] = values
    return out


def read_named_values(path):
    """name,value,unit CSV -> dict name -> float."""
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

    def hard_iron(self, name):
        c = self.csv("closed_form/calibration.csv")
        fig, ax = plt.subplots(figsize=(6.5, 6))
        ax.plot(c["mag_x_raw_T"] * UT, c["mag_y_raw_T"] * UT, ".", ms=1.5, color="tab:gray",
                label="raw")
        ax.plot(c["mag_x_hard_iron_T"] * UT, c["mag_y_hard_iron_T"] * UT, ".", ms=1.5,
                color=CF_COLOR, label="hard-iron corrected (closed form)")
        if self.has("optimised/mag_calibration.csv"):
            p = read_named_values(self.path("optimised/mag_calibration.csv"))
            cx = 0.5 * (np.nanmax(c["mag_x_raw_T"]) + np.nanmin(c["mag_x_raw_T"]))
            cy = 0.5 * (np.nanmax(c["mag_y_raw_T"]) + np.nanmin(c["mag_y_raw_T"]))
            ax.plot([cx * UT], [cy * UT], "x", color=CF_COLOR, ms=12, mew=2,
                    label="centre, closed form")
            ax.plot([p["hard_iron_x"] * UT], [p["hard_iron_y"] * UT], "+", color=OPT_COLOR,
                    ms=14, mew=2, label="centre, ellipse fit")
        ax.set_xlabel("magnetic field x (vehicle) [uT]")
        ax.set_ylabel("magnetic field y (vehicle) [uT]")
        ax.set_aspect("equal", "datalim")
        self.save(fig, name, "Hard-iron calibration (circles)")

    def soft_iron(self, name):
        c = self.csv("closed_form/calibration.csv")
        fig, ax = plt.subplots(figsize=(6.5, 6))
        ax.plot(c["mag_x_hard_iron_T"] * UT, c["mag_y_hard_iron_T"] * UT, ".", ms=1.5,
                color="tab:gray", label="hard-iron corrected")
        ax.plot(c["mag_x_calibrated_T"] * UT, c["mag_y_calibrated_T"] * UT, ".", ms=1.5,
                color=CF_COLOR, label="soft-iron calibrated (closed form)")
        if self.has("optimised/mag_fit.csv"):
            o = self.csv("optimised/mag_fit.csv")
            ax.plot(o["mag_x_calibrated_T"] * UT, o["mag_y_calibrated_T"] * UT, ".", ms=1.5,
                    color=OPT_COLOR, label="calibrated (ellipse fit)")
        ax.set_xlabel("magnetic field x [uT]")
        ax.set_ylabel("magnetic field y [uT]")
        ax.set_aspect("equal", "datalim")
        self.save(fig, name, "Soft-iron calibration (circles)")

    def mag_calibrated(self, name):
        c = self.csv("closed_form/calibration.csv")
        fig, ax = plt.subplots(figsize=(6.5, 6))
        ax.plot(c["mag_x_raw_T"] * UT, c["mag_y_raw_T"] * UT, ".", ms=1.5, color="tab:gray",
                label="uncalibrated")
        ax.plot(c["mag_x_calibrated_T"] * UT, c["mag_y_calibrated_T"] * UT, ".", ms=1.5,
                color=CF_COLOR, label="calibrated (closed form)")
        if self.has("optimised/mag_fit.csv"):
            o = self.csv("optimised/mag_fit.csv")
            ax.plot(o["mag_x_calibrated_T"] * UT, o["mag_y_calibrated_T"] * UT, ".", ms=1.5,
                    color=OPT_COLOR, label="calibrated (ellipse fit)")
        ax.set_xlabel("magnetic field x [uT]")
        ax.set_ylabel("magnetic field y [uT]")
        ax.set_aspect("equal", "datalim")
        self.save(fig, name, "Uncalibrated vs calibrated magnetometer")

    def mag_yaw(self, name):
        y = self.csv("closed_form/yaw.csv")
        fig, ax = plt.subplots(figsize=(10, 4.5))
        ax.plot(y["t_s"], y["yaw_mag_raw_rad"] * DEG, lw=0.8, color="tab:gray", label="raw")
        ax.plot(y["t_s"], y["yaw_mag_calibrated_rad"] * DEG, lw=0.8, color=CF_COLOR,
                label="calibrated (closed form)")
        if self.has("optimised/mag_yaw.csv"):
            o = self.csv("optimised/mag_yaw.csv")
            ax.plot(o["t_s"], o["yaw_mag_optimised_rad"] * DEG, lw=0.8, color=OPT_COLOR,
                    label="calibrated (ellipse fit)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("magnetometer yaw, ENU (unwrapped) [deg]")
        self.save(fig, name, "Magnetometer yaw: calibrated vs raw (drive)")

    def complementary_parts(self, name):
        y = self.csv("closed_form/yaw.csv")
        fig, ax = plt.subplots(figsize=(10, 4.5))
        ax.plot(y["t_s"], y["cf_mag_part_rad"] * DEG, lw=0.8, label="low-pass magnetometer yaw")
        ax.plot(y["t_s"], y["cf_gyro_part_rad"] * DEG, lw=0.8, label="high-pass gyro yaw")
        ax.plot(y["t_s"], y["yaw_complementary_rad"] * DEG, lw=1.2, color="black",
                label="complementary filter")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("yaw, ENU (unwrapped) [deg]")
        self.save(fig, name, "Low-pass magnetometer vs high-pass gyro vs complementary filter")

    def cf_vs_onboard(self, name):
        y = self.csv("closed_form/yaw.csv")
        fig, ax = plt.subplots(figsize=(10, 4.5))
        ax.plot(y["t_s"], y["yaw_complementary_rad"] * DEG, lw=0.8, color=CF_COLOR,
                label="complementary filter (closed form)")
        if np.isfinite(y["yaw_onboard_rad"]).any():
            ax.plot(y["t_s"], y["yaw_onboard_rad"] * DEG, lw=0.8, color=ONBOARD_COLOR,
                    label="VN-100 onboard yaw")
        if self.has("optimised/yaw.csv"):
            o = self.csv("optimised/yaw.csv")
            ax.plot(o["t_s"], o["yaw_enu_rad"] * DEG, lw=0.8, color=OPT_COLOR,
                    label="yaw smoother (optimised)")
        if self.has("optimised/trajectory.csv"):
            j = self.csv("optimised/trajectory.csv")
            ax.plot(j["t_s"], j["yaw_enu_rad"] * DEG, lw=0.8, ls="--", color="tab:purple",
                    label="joint smoother (optimised)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("yaw, ENU (unwrapped) [deg]")
        self.save(fig, name, "Complementary filter vs onboard IMU yaw")

    def velocity_raw(self, name):
        v = self.csv("closed_form/forward_velocity.csv")
        fig, ax = plt.subplots(figsize=(10, 4.5))
        ax.plot(v["t_s"], v["speed_raw_mps"], lw=0.8, label="raw integral of accel x")
        ax.plot(v["t_s"], v["speed_offset_removed_mps"], lw=0.8, label="after offset removal")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("forward velocity [m/s]")
        self.save(fig, name, "Raw vs offset-corrected forward velocity")

    def velocity_bias(self, name):
        v = self.csv("closed_form/forward_velocity.csv")
        fig, ax = plt.subplots(figsize=(10, 4.5))
        ax.plot(v["t_s"], v["speed_mps"], lw=0.8, color=CF_COLOR,
                label="bias-adjusted (closed form)")
        if self.has("optimised/speed.csv"):
            o = self.csv("optimised/speed.csv")
            ax.plot(o["t_s"], o["speed_mps"], lw=0.8, color=OPT_COLOR,
                    label="speed + bias segments (optimised)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("forward velocity [m/s]")
        self.save(fig, name, "Bias-adjusted forward velocity")

    def gps_vs_imu_velocity(self, name):
        v = self.csv("closed_form/forward_velocity.csv")
        g = self.csv("closed_form/gps_velocity.csv")
        fig, ax = plt.subplots(figsize=(10, 4.5))
        ax.plot(g["t_s"], g["speed_mps"], ".", ms=2, color=GPS_COLOR, label="GPS")
        ax.plot(v["t_s"], v["speed_mps"], lw=0.8, color=CF_COLOR, label="IMU (closed form)")
        if self.has("optimised/trajectory.csv"):
            j = self.csv("optimised/trajectory.csv")
            ax.plot(j["t_s"], j["speed_mps"], lw=0.8, color=OPT_COLOR,
                    label="joint smoother (optimised)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("forward velocity [m/s]")
        self.save(fig, name, "GPS vs IMU velocity")

    def lateral(self, name):
        lat = self.csv("closed_form/lateral.csv")
        fig, ax = plt.subplots(figsize=(10, 4.5))
        ax.plot(lat["t_s"], lat["y_obs_mps2"], lw=0.6, color="tab:gray", label="y_obs (accel y)")
        ax.plot(lat["t_s"], lat["omega_xdot_mps2"], lw=0.8, color=CF_COLOR,
                label="omega * Xdot (closed-form speed)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("lateral acceleration [m/s^2]")
        self.save(fig, name, "omega * Xdot vs y_obs")

    def trajectory(self, name):
        g = self.csv("closed_form/gps.csv")
        d = self.csv("closed_form/dead_reckoning.csv")
        fig, ax = plt.subplots(figsize=(7.5, 7))
        ax.plot(g["east_m"], g["north_m"], ".", ms=2, color=GPS_COLOR, label="GPS")
        ax.plot(d["east_aligned_m"], d["north_aligned_m"], lw=0.9, color=CF_COLOR,
                label="IMU dead reckoning (closed form)")
        if self.has("optimised/trajectory.csv"):
            j = self.csv("optimised/trajectory.csv")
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
            mask = np.array([s == source for s in h["source"]])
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
            mask = np.array([m == method for m in o["method"]])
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
            mask = np.array([f == family for f in r["family"]])
            values = r["residual"][mask]
            values = values[np.isfinite(values)]
            unit = r["unit"][int(np.argmax(mask))]
            lo, hi = np.percentile(values, [0.5, 99.5]) if len(values) else (0, 1)
            ax.hist(np.clip(values, lo, hi), bins=60, color=OPT_COLOR, alpha=0.8,
                    label="%d residuals" % len(values))
            ax.set_title(family)
            ax.set_xlabel("residual [%s]" % unit)
            ax.set_ylabel("count")
        for ax in list(axes.flat)[len(families):]:
            ax.axis("off")
        self.save(fig, name, "Residuals at the solution per factor family")

    def trajectory_covariance(self, name):
        j = self.csv("optimised/trajectory.csv")
        g = self.csv("optimised/gps_fixes.csv")
        fig, ax = plt.subplots(figsize=(7.5, 7))
        ax.plot(j["east_m"], j["north_m"], lw=0.9, color=OPT_COLOR, label="joint smoother")
        ax.plot(g["east_m"], g["north_m"], ".", ms=2, color=GPS_COLOR, label="GPS fixes")
        # 95 % ellipse of a 2D Gaussian with sigma per axis: radius sqrt(5.991) sigma.
        step = max(1, len(g["t_s"]) // 120)
        for i in range(0, len(g["t_s"]), step):
            r = 2.0 * math.sqrt(5.991) * g["sigma_m"][i]
            ax.add_patch(Ellipse((g["east_m"][i], g["north_m"][i]), r, r, fill=False,
                                 color="tab:gray", lw=0.6,
                                 label="GPS 95 % ellipse (sigma x HDOP)" if i == 0 else None))
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
        ax.set_aspect("equal", "datalim")
        self.save(fig, name, "Trajectory with covariance ellipses (GPS measurement; the smoother "
                  "gives no state covariance yet)")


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
]


def main(argv):
    if len(argv) != 2 or not os.path.isdir(argv[1]):
        sys.stderr.write("usage: nav_plot.py RUN_DIR (the output folder of nav run)\n")
        return 2
    plotter = Plotter(argv[1])
    for name, function in FIGURES:
        plotter.run(name, lambda n, f=function: f(plotter, n))
    return 1 if plotter.skipped else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
