"""nav.load and nav.simulate: the drive's columns against nav inspect, errors, one copy."""

import json
import subprocess

import numpy as np
import pytest

import nav


def test_default_drive_has_the_imu_samples_nav_inspect_counts(default_data, executable):
    drive = nav.load(default_data["drive"])
    inspect = json.loads(subprocess.run([executable, "inspect", "--json", default_data["drive"]],
                                        capture_output=True, text=True, check=True).stdout)
    assert len(drive.imu) == 37521
    assert inspect["imu"]["count"] == 37521
    assert len(drive.gps) == inspect["gps"]["count"] == 913
    # .info is nav inspect --json of the same recording.
    assert drive.info == inspect


def test_columns_are_si_in_the_vehicle_frame(default_data):
    drive = nav.load(default_data["drive"])
    imu = drive.imu
    assert imu["t_s"].iloc[0] == 0.0
    assert np.all(np.diff(imu["time_ns"].to_numpy()) > 0)
    # 40 Hz, gravity along +z (vehicle z up), magnetometer in tesla (the bag holds gauss).
    assert np.median(np.diff(imu["t_s"])) == pytest.approx(0.025, abs=1e-4)
    assert imu["accel_z_mps2"].median() == pytest.approx(9.8, abs=0.2)
    field = np.sqrt(imu["mag_x_tesla"] ** 2 + imu["mag_y_tesla"] ** 2 + imu["mag_z_tesla"] ** 2)
    assert 2e-5 < field.median() < 1e-4
    gps = drive.gps
    assert gps["latitude_deg"].between(-90, 90).all()
    assert np.isfinite(gps["utm_easting_m"]).all()
    assert drive.warnings == [tuple(w.values()) for w in drive.info["warnings"]]


def _owner_is_the_module(array):
    """Whether `array` is a view of a buffer the module owns (a capsule at the end of its bases)."""
    base = array
    while getattr(base, "base", None) is not None:
        base = base.base
    return type(base).__name__ == "PyCapsule"


def test_dataframe_columns_are_views_of_the_module_buffers(default_data):
    drive = nav.load(default_data["drive"])
    for column in ("t_s", "accel_x_mps2", "gyro_z_radps", "mag_y_tesla"):
        assert _owner_is_the_module(drive.imu[column].to_numpy()), column
    assert _owner_is_the_module(drive.gps["latitude_deg"].to_numpy())


def test_a_missing_file_raises_nav_error_naming_it(tmp_path):
    missing = tmp_path / "no_such.bag"
    with pytest.raises(nav.Error, match="no_such.bag"):
        nav.load(missing)


def test_a_corrupt_bag_raises_nav_error(default_data, tmp_path):
    corrupt = tmp_path / "corrupt.bag"
    with open(default_data["drive"], "rb") as f:
        corrupt.write_bytes(f.read(4096) + b"\x00" * 64)  # a bag cut inside its first chunk
    with pytest.raises(nav.Error, match="corrupt.bag"):
        nav.load(corrupt)


def test_bad_loading_option_values_raise_value_error_with_the_cli_message(default_data, cli):
    with pytest.raises(ValueError) as error:
        nav.load(default_data["drive"], segment_gap="long")
    code, stderr = cli.error("inspect", default_data["drive"], "--segment-gap=long")
    assert code == 2
    assert str(error.value) in stderr
    with pytest.raises(ValueError, match="no_such_thing|no-such-thing"):
        nav.load(default_data["drive"], no_such_thing=1)
    # A value the option parses but the loader rejects: nav.Error, as the CLI's error line.
    with pytest.raises(nav.Error) as error:
        nav.load(default_data["drive"], mounting="sideways")
    code, stderr = cli.error("inspect", default_data["drive"], "--mounting=sideways")
    assert code == 1
    assert str(error.value) in stderr


def test_simulate_gives_the_drive_and_its_truth(short_drive, circles):
    truth = short_drive.truth
    assert len(short_drive.imu) == len(truth.samples)
    assert len(short_drive.gps) == len(truth.gps)
    assert truth.constants["seed"] == 5
    assert short_drive.imu["t_s"].iloc[-1] == pytest.approx(truth.samples["t_s"].iloc[-1])
    assert len(circles.imu) > 1000 and circles.truth.constants["seed"] == 4


def test_simulate_is_deterministic_given_its_seed(default_data):
    def sim(seed):
        return nav.simulate(route=default_data["route"], duration=30, seed=seed)
    a, b, c = sim(9), sim(9), sim(10)
    assert a.imu.equals(b.imu)
    assert not a.imu["gyro_z_radps"].equals(c.imu["gyro_z_radps"])


def test_simulate_keeps_its_temporary_files_while_the_drive_lives(default_data):
    import os
    drive = nav.simulate(route=default_data["route"], duration=20, seed=2)
    assert all(os.path.exists(f) for f in drive.files)
    again = nav.load(drive)  # a Drive is accepted wherever logs are
    assert again.imu.equals(drive.imu)
