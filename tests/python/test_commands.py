"""nav.closed_form, nav.optimise, nav.compare and nav.run equal the command line's files on the
same inputs; out= writes the command line's folder; bad options raise the CLI's messages."""

import filecmp
import os

import numpy as np
import pandas as pd
import pytest

import nav
from conftest import read_csv


def assert_frame_equals_file(frame, folder, name, rtol=1e-8):
    """Every column of the CLI's `name` equals the module's column of that name (the files round
    to 9-10 significant digits)."""
    written = read_csv(folder, name)
    assert len(written) == len(frame), name
    for column in written.columns:
        assert column in frame.columns, f"{name}: the module has no column {column!r}"
        np.testing.assert_allclose(frame[column].to_numpy(dtype=float),
                                   written[column].to_numpy(dtype=float), rtol=rtol, atol=1e-9,
                                   equal_nan=True, err_msg=f"{name}: {column}")


@pytest.fixture(scope="module")
def optimised(circles, short_drive, cli):
    out = cli("optimise", "--calibration", *circles.files, "--drive", *short_drive.files)
    return nav.optimise(calibration=circles, drive=short_drive), out


def test_optimise_series_equal_the_cli_files(optimised):
    result, out = optimised
    for series, name in [("yaw_smoother", "yaw_smoother.csv"), ("speed", "speed.csv"),
                         ("trajectory", "trajectory.csv"),
                         ("position_covariance", "position_covariance.csv")]:
        assert_frame_equals_file(result.series[series], out, name)
    if os.path.exists(os.path.join(out, "gps_error.csv")):
        assert_frame_equals_file(result.series.gps_error, out, "gps_error.csv", rtol=1e-3)


def test_optimise_estimates_equal_the_cli_files(optimised):
    result, out = optimised
    globals_ = read_csv(out, "joint_globals.csv")
    joint = result.estimates[result.estimates["source"] == "joint"].reset_index(drop=True)
    assert list(joint["name"]) == list(globals_["name"])
    np.testing.assert_allclose(joint["value"], globals_["value"], rtol=1e-7, atol=1e-12)
    held = globals_["sigma"] == 0  # a held global is written with sigma 0
    np.testing.assert_allclose(joint["ci95_low"][~held], globals_["ci95_low"][~held], rtol=1e-7,
                               atol=1e-12)
    lever = read_csv(out, "lever_arm.csv").set_index("name")
    x_c, low, high = result.x_c
    assert x_c == pytest.approx(float(lever.loc["x_c", "value"]), rel=1e-8)
    assert (low, high) == pytest.approx((float(lever.loc["x_c", "ci95_low"]),
                                         float(lever.loc["x_c", "ci95_high"])), rel=1e-8)
    assert low < x_c < high
    summary = open(os.path.join(out, "summary.txt")).read()
    for name in ("magnetometer", "yaw", "speed", "joint"):
        assert result.summaries[name] in summary, name
    # the gyro bias walk as learned (or why not), the line summary.txt carries
    assert result.gyro_bias_walk.startswith("gyro bias walk ")
    assert result.gyro_bias_walk in summary


def test_optimise_out_writes_the_cli_folder(optimised, circles, short_drive, tmp_path):
    _, cli_out = optimised
    out = tmp_path / "optimise"
    nav.optimise(calibration=circles, drive=short_drive, out=out)
    names = sorted(os.listdir(cli_out))
    assert sorted(os.listdir(out)) == names
    match, mismatch, errors = filecmp.cmpfiles(cli_out, out, names, shallow=False)
    assert errors == []
    # The files hold exact numbers: a covariance summed in another thread order differs in its
    # last bits, so the numeric files that differ must agree to a relative 1e-9.
    for name in mismatch:
        assert name.endswith(".csv"), name
        a, b = read_csv(cli_out, name), read_csv(out, name)
        assert list(a.columns) == list(b.columns) and len(a) == len(b), name
        for column in a.columns:
            if a[column].dtype.kind in "fi":
                np.testing.assert_allclose(a[column], b[column], rtol=1e-9, atol=1e-15,
                                           equal_nan=True, err_msg=f"{name}: {column}")
            else:
                assert list(a[column]) == list(b[column]), f"{name}: {column}"


def test_closed_form_on_the_default_data_equals_the_cli_files(default_data, cli):
    out = cli("closed-form", "--calibration", default_data["circles"], "--drive",
              default_data["drive"])
    result = nav.closed_form(calibration=default_data["circles"], drive=default_data["drive"])
    for series in ("calibration", "yaw", "forward_velocity", "gps", "gps_velocity", "lateral",
                   "dead_reckoning"):
        assert_frame_equals_file(result.series[series], out, series + ".csv")
    metrics = read_csv(out, "metrics.csv")
    assert list(result.metrics["metric"]) == list(metrics["metric"])
    # metrics.csv has 6 significant digits.
    np.testing.assert_allclose(result.metrics["value"], metrics["value"], rtol=1e-5,
                               equal_nan=True)
    constants = read_csv(out, "constants.csv").set_index("name")
    for name, value in zip(result.constants["metric"], result.constants["value"]):
        assert value == pytest.approx(float(constants.loc[name, "value"]), rel=1e-6,
                                      nan_ok=True), name
    assert result.x_c_m == pytest.approx(float(constants.loc["x_c_mean", "value"]), rel=1e-6)


def test_compare_table_equals_the_cli_file(circles, short_drive, cli):
    args = ["--outage-metric=false"]
    out = cli("compare", "--calibration", *circles.files, "--drive", *short_drive.files,
              "--truth", short_drive.truth.path, *args)
    result = nav.compare(calibration=circles, drive=short_drive, truth=short_drive,
                         outage_metric=False)
    written = read_csv(out, "comparison.csv")
    table = result.comparison
    assert list(table["metric"]) == list(written["metric"])
    assert list(table["group"]) == list(written["group"])
    for column in ("closed_form", "optimised"):
        np.testing.assert_allclose(table[column], written[column], rtol=1e-5, equal_nan=True)
    assert any(table["group"] == "truth")
    assert result.comparison_text == open(os.path.join(out, "comparison.txt")).read()


def test_run_comparison_equals_the_cli_file(circles, short_drive, cli, tmp_path):
    args = ["--figures=false", "--outage-solves=false", "--quiet"]
    cli_out = cli("run", "--calibration", *circles.files, "--drive", *short_drive.files, *args)
    lines = []
    result = nav.run(calibration=circles, drive=short_drive, out=tmp_path / "run", figures=False,
                     outage_solves=False, progress=lines.append)
    written = read_csv(cli_out, "comparison.csv")
    assert list(result.comparison["metric"]) == list(written["metric"])
    for column in ("closed_form", "optimised", "onboard"):
        np.testing.assert_allclose(result.comparison[column], written[column], rtol=1e-5,
                                   equal_nan=True)
    assert os.path.exists(tmp_path / "run" / "report.html")
    assert lines, "nav.run's progress lines reach the callback"
    # Without out= the folder is temporary: the results are the same.
    again = nav.run(calibration=circles, drive=short_drive, figures=False, outage_solves=False)
    assert again.out is None
    pd.testing.assert_frame_equal(again.comparison, result.comparison)


def test_bad_option_values_raise_the_cli_messages(short_drive, cli):
    drive = short_drive.files
    # Not a number: Boost's message (ValueError), as nav optimise prints it.
    with pytest.raises(ValueError) as error:
        nav.optimise(drive=short_drive, keyframe_stride="eight")
    code, stderr = cli.error("optimise", "--drive", *drive, "--out", "x", "--keyframe-stride=eight")
    assert code == 2 and str(error.value) in stderr
    # Parsed, then rejected by the settings' check: nav.Error with the CLI's error line.
    with pytest.raises(nav.Error) as error:
        nav.optimise(drive=short_drive, gps_mode="sometimes")
    code, stderr = cli.error("optimise", "--drive", *drive, "--out", "x", "--gps-mode=sometimes")
    assert code == 1 and str(error.value) in stderr
    with pytest.raises(ValueError, match="unrecognised|unrecognized"):
        nav.closed_form(drive=short_drive, no_such_option=3)
    with pytest.raises(nav.Error, match="unknown value 'cubic'"):
        nav.compare(drive=short_drive, soft_iron_angle="cubic")
    # Negative numbers pass as values, not as options.
    nav.closed_form(drive=short_drive, fixed_rotation=-20.0, alignment="fixed")


def test_a_missing_drive_raises_nav_error(tmp_path):
    with pytest.raises(nav.Error, match="missing.bag"):
        nav.optimise(drive=tmp_path / "missing.bag")
