"""nav from Python: the loaders, pipelines and results of the `nav` program as numpy arrays and
pandas DataFrames (docs/python.md).

Every function takes the command line's options as keyword arguments, dashes turned into
underscores (``gps_mode="outages"`` is ``--gps-mode outages``), and checks them with the command
line's own code: a bad value raises ValueError, a bad file or an unusable input raises
:class:`nav.Error`, each with the message the command line prints.

    import nav
    drive = nav.load("datasets/default/drive.bag")
    result = nav.optimise(calibration="datasets/default/circles.bag", drive=drive)
    print(result.x_c, result.estimates)
"""

import json
import logging
import os
import tempfile

try:
    import numpy  # noqa: F401  (the module's arrays are numpy arrays)
    import pandas as pd
except ImportError as error:  # e.g. a pyenv or virtualenv python3 without them
    raise ImportError(f"nav needs numpy and pandas ({error}): use Debian's /usr/bin/python3 "
                      "(python3-numpy, python3-pandas) or install them into this interpreter "
                      "(docs/python.md)") from error

from . import _nav

__all__ = ["Error", "Drive", "Truth", "ClosedFormResult", "OptimiseResult", "CompareResult",
           "RunResult", "load", "simulate", "closed_form", "optimise", "compare", "run",
           "arguments", "version"]

Error = _nav.Error
Error.__doc__ = "A bad file, a bad input or an option the command line rejects (nav::Error)."
version = _nav.version
logger = logging.getLogger("nav")

# Options that take no value on the command line (True gives the flag, False leaves it out).
_SWITCHES = {"markdown", "quiet", "verbose", "donuts"}
# Options whose list is given after one flag (--drift-horizons 10 30 60); every other list
# repeats its flag (--msg-path a --msg-path b).
_MULTITOKEN = {"drift-horizons", "outage-durations", "route-from-gps"}


def _text(value):
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, float):
        return repr(value)
    return str(value)


def arguments(**options):
    """The command-line arguments of keyword options: ``arguments(gps_mode="none",
    declination_deg=-14.0)`` is ``["--gps-mode=none", "--declination-deg=-14.0"]``. None leaves
    an option out."""
    args = []
    for name, value in options.items():
        if value is None:
            continue
        flag = "--" + name.replace("_", "-")
        key = flag[2:]
        if isinstance(value, bool):
            if key in _SWITCHES:
                args += [flag] if value else []
            else:
                args.append(f"{flag}={'true' if value else 'false'}")
        elif isinstance(value, (list, tuple)):
            if key in _MULTITOKEN:
                args += [flag] + [_text(v) for v in value]
            else:
                args += [f"{flag}={_text(v)}" for v in value]
        else:
            args.append(f"{flag}={_text(value)}")
    return args


def _paths(value):
    """A log argument as a list of paths: a path, a list of them, or a Drive (its files)."""
    if value is None:
        return None
    if isinstance(value, Drive):
        return list(value.files)
    if isinstance(value, (str, os.PathLike)):
        return [_text(value)]
    return [_text(v) for v in value]


def _emitter(progress):
    """emit(level, line) for the module: lines at INFO go to `progress` when given, everything
    to the logger "nav" otherwise (Ceres iterations at DEBUG)."""
    def emit(level, line):
        if progress is not None and level >= logging.INFO:
            progress(line)
        else:
            logger.log(level, line)
    return emit


def _frame(columns):
    """A DataFrame over the module's arrays (no copy: copy=False keeps each column's buffer)."""
    return pd.DataFrame(columns, copy=False)


class Truth:
    """The simulator's ground truth: ``samples`` (one row per IMU sample: position and velocity
    ENU [m, m/s], yaw/pitch/roll [rad], speed, biases), ``gps`` (NAME.truth_gps.csv: per fix,
    time_ns, true position and its error ENU [m], outlier) and ``constants`` (seed, x_c_m, lever_arm_m, hard_iron_tesla, declination_rad,
    ...)."""

    def __init__(self, truth, path, gps_path):
        self.samples = _frame(truth["samples"])
        self.gps = pd.read_csv(gps_path)  # NAME.truth_gps.csv: a small table
        self.constants = dict(truth["constants"])
        self.path = path

    def __repr__(self):
        return f"Truth({len(self.samples)} samples, x_c_m={self.constants['x_c_m']:.3f})"


class Drive:
    """A loaded recording. ``imu``: t_s (seconds from the first IMU sample), time_ns (Unix time),
    accel_{x,y,z}_mps2, gyro_{x,y,z}_radps, mag_{x,y,z}_tesla in the vehicle frame (x forward,
    y left, z up; docs/conventions.md) and the onboard attitude [rad]; ``gps``: t_s, time_ns,
    latitude_deg, longitude_deg, altitude_m, hdop, fix_quality, satellites, UTM [m];
    ``warnings``: (code, message) pairs; ``skipped``: records skipped by kind; ``info``: what
    ``nav inspect --json`` says; ``files``: the logs (pass the Drive itself as calibration= or
    drive=); ``truth``: a :class:`Truth` for simulated drives, else None."""

    def __init__(self, loaded, truth=None, folder=None):
        self.imu = _frame(loaded["imu"])
        self.gps = _frame(loaded["gps"])
        self.warnings = [tuple(w) for w in loaded["warnings"]]
        self.skipped = dict(loaded["skipped"])
        self.info = json.loads(loaded["info"])
        self.files = list(loaded["files"])
        self.truth = truth
        self._folder = folder  # a simulated drive's temporary folder, removed with the Drive

    def __repr__(self):
        return (f"Drive({len(self.imu)} IMU samples, {len(self.gps)} GPS fixes, "
                f"{len(self.warnings)} warnings, files={self.files})")


def load(paths, msg_path=None, **loading_options):
    """Loads one recording (several files are merged, as the commands do): any log nav reads
    (ROS1 bag, rosbag2 / MCAP, CSV, NMEA text). The loading options are those of
    ``nav inspect --help`` (mounting, imu_topic, gps_clock, segment, mag_unit, ...); msg_path: a
    folder or a list of folders of ROS .msg files."""
    args = _paths(paths) + arguments(msg_path=msg_path, **loading_options)
    return Drive(_nav.load(args))


def simulate(route=None, seed=1, out=None, donuts=False, route_from_gps=None, **options):
    """A simulated drive with its truth (``nav simulate``): route is a route file
    (docs/simulator.md), or donuts=True for a calibration recording, or route_from_gps a log whose
    GPS track is followed. The options are those of ``nav simulate --help`` (duration,
    gyro_noise_density_dps, format, quirk, ...). The files go to `out` (as the command line
    writes them) or to a temporary folder kept as long as the returned Drive."""
    folder = None
    if out is None:
        folder = tempfile.TemporaryDirectory(prefix="nav-simulate-")
        out = folder.name
    name = options.pop("name", "drive")
    args = arguments(route=route, donuts=donuts, route_from_gps=_paths(route_from_gps),
                     seed=seed, out=out, name=name, **options)
    _nav.run_command("simulate", args)
    base = os.path.join(_text(out), name)
    logs = sorted(os.path.join(_text(out), f) for f in os.listdir(_text(out))
                  if f.startswith(name + ".") and ".truth" not in f or f == name)
    truth = Truth(_nav.read_truth(base + ".truth.csv"), base + ".truth.csv",
                  base + ".truth_gps.csv")
    return Drive(_nav.load(logs), truth=truth, folder=folder)


class _Series:
    """Series by name, also as attributes (result.series.yaw)."""

    def __init__(self, tables):
        self._tables = {name: _frame(columns) for name, columns in tables.items()}

    def __getitem__(self, name):
        return self._tables[name]

    def __getattr__(self, name):
        try:
            return self._tables[name]
        except KeyError:
            raise AttributeError(name) from None

    def __iter__(self):
        return iter(self._tables)

    def __contains__(self, name):
        return name in self._tables

    def keys(self):
        return self._tables.keys()

    def items(self):
        return self._tables.items()

    def __repr__(self):
        return "series(" + ", ".join(f"{k}: {len(v)} rows" for k, v in self._tables.items()) + ")"


class ClosedFormResult:
    """``nav closed-form``'s results: ``series`` (calibration, yaw, forward_velocity, gps,
    gps_velocity, lateral, dead_reckoning: the columns of its CSV files), ``constants`` and
    ``metrics`` (DataFrames: group, metric, estimate, value, unit), ``x_c_m`` and ``warnings``."""

    def __init__(self, result):
        self.series = _Series(result["series"])
        self.constants = pd.DataFrame(result["constants"])
        self.metrics = pd.DataFrame(result["metrics"])
        self.metrics_text = result["metrics_text"]
        self.x_c_m = result["x_c_m"]
        self.warnings = [tuple(w) for w in result["warnings"]]

    def __repr__(self):
        return f"ClosedFormResult(x_c_m={self.x_c_m:.4f}, {self.series})"


class OptimiseResult:
    """``nav optimise``'s results: ``series`` (yaw, speed, trajectory, position_covariance and,
    with GPS error states, gps_error: the columns of its CSV files), ``estimates`` (a DataFrame:
    source, name, unit, value, sigma, ci95_low, ci95_high; the lever-arm problem's x_c and the
    joint smoother's globals), ``summaries`` (each Ceres problem's BriefReport), ``magnetometer``
    (the calibration), ``gps_error_model``, ``gyro_bias_walk`` (the density learned, or why not:
    one line) and ``warnings``."""

    def __init__(self, result):
        self.series = _Series(result["series"])
        self.estimates = pd.DataFrame(result["estimates"])
        self.summaries = dict(result["summaries"])
        self.magnetometer = dict(result["magnetometer"])
        self.mag_from_drive = result["mag_from_drive"]
        self.lever_message = result["lever_message"]
        self.gps_error_model = result["gps_error_model"]
        self.gyro_bias_walk = result["gyro_bias_walk"]
        self.heading_offset_rad = result["heading_offset_rad"]
        self.warnings = [tuple(w) for w in result["warnings"]]

    def estimate(self, name, source=None):
        """The row of one estimate (value, sigma, ci95_low, ci95_high), by name (and source:
        "lever_arm" or "joint")."""
        rows = self.estimates[self.estimates["name"] == name]
        if source is not None:
            rows = rows[rows["source"] == source]
        if rows.empty:
            raise KeyError(f"no estimate {name!r}: {sorted(set(self.estimates['name']))}")
        return rows.iloc[0]

    @property
    def x_c(self):
        """The lever-arm problem's x_c [m] with its 95 % interval: (value, low, high)."""
        row = self.estimate("x_c", "lever_arm")
        return row["value"], row["ci95_low"], row["ci95_high"]

    def __repr__(self):
        return f"OptimiseResult({len(self.estimates)} estimates, {self.series})"


class CompareResult:
    """``nav compare``'s results: ``comparison`` (a DataFrame: group, metric, unit, closed_form,
    optimised; its comparison.csv), ``comparison_text``, and both sides' results
    (``closed_form``: :class:`ClosedFormResult`, ``optimised``: :class:`OptimiseResult`)."""

    def __init__(self, result):
        self.comparison = pd.DataFrame(result["comparison"])
        self.comparison_text = result["comparison_text"]
        self.closed_form = ClosedFormResult(result["closed_form"])
        self.optimised = OptimiseResult(result["optimised"])

    def __repr__(self):
        return f"CompareResult({len(self.comparison)} rows)"


class RunResult:
    """``nav run``'s results: ``comparison`` (group, metric, unit, closed_form, optimised,
    onboard, best: its comparison.csv), ``constants``, ``closed_form``, ``optimised``,
    ``summaries`` (every Ceres solve's BriefReport), ``files`` written and ``out`` (None when the
    folder was temporary)."""

    def __init__(self, result, out):
        self.comparison = pd.DataFrame(result["comparison"])
        self.constants = pd.DataFrame(result["constants"])
        self.closed_form = ClosedFormResult(result["closed_form"])
        self.optimised = OptimiseResult(result["optimised"])
        self.summaries = dict(result["run_summaries"])
        self.files = list(result["files"])
        self.figures_message = result["figures_message"]
        self.out = out

    def __repr__(self):
        return f"RunResult({len(self.comparison)} comparison rows, out={self.out!r})"


def _recording_args(calibration, drive, out, options):
    return arguments(calibration=_paths(calibration), drive=_paths(drive), out=out, **options)


def closed_form(calibration=None, drive=None, out=None, progress=None, **options):
    """The report's closed-form pipeline (``nav closed-form``; options as its --help).
    out: also write its folder. progress: called with each progress line (else logger "nav")."""
    args = _recording_args(calibration, drive, out, options)
    return ClosedFormResult(_nav.closed_form(args, _emitter(progress)))


def optimise(calibration=None, drive=None, out=None, progress=None, **options):
    """The Ceres problems (``nav optimise``; options as its --help). Without calibration the
    magnetometer is calibrated from the drive. Releases the GIL; Ctrl-C stops it
    (KeyboardInterrupt) at the next Ceres iteration."""
    args = _recording_args(calibration, drive, out, options)
    return OptimiseResult(_nav.optimise(args, _emitter(progress)))


def compare(calibration=None, drive=None, truth=None, out=None, progress=None, **options):
    """Closed form against optimised on the metrics (``nav compare``; options as its --help).
    truth: the simulator's NAME.truth.csv, or a simulated Drive (its truth)."""
    if isinstance(truth, Drive):
        truth = truth.truth.path
    elif isinstance(truth, Truth):
        truth = truth.path
    args = _recording_args(calibration, drive, out, dict(options, truth=truth))
    return CompareResult(_nav.compare(args, _emitter(progress)))


def run(calibration=None, drive=None, out=None, progress=None, **options):
    """The whole analysis (``nav run``; options as its --help): without out its folder is made in
    a temporary place and removed (figures off unless figures=True); without inputs the embedded
    default data."""
    if out is not None:
        args = _recording_args(calibration, drive, out, options)
        return RunResult(_nav.run(args, _emitter(progress)), out)
    options.setdefault("figures", False)
    with tempfile.TemporaryDirectory(prefix="nav-run-") as folder:
        args = _recording_args(calibration, drive, os.path.join(folder, "nav-run"), options)
        return RunResult(_nav.run(args, _emitter(progress)), None)
