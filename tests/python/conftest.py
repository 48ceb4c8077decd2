"""Fixtures of the Python module's tests: the nav executable and the source folder (from CTest's
environment: NAV_EXECUTABLE, NAV_SOURCE_DIR), short simulated recordings, and the CLI's output
of a command on the same inputs."""

import os
import subprocess

import pandas as pd
import pytest

import nav


def _required(name):
    value = os.environ.get(name)
    if not value:
        pytest.fail(f"{name} is not set (CTest sets it; see tests/CMakeLists.txt)")
    return value


@pytest.fixture(scope="module")
def executable():
    return _required("NAV_EXECUTABLE")


@pytest.fixture(scope="module")
def source_dir():
    return _required("NAV_SOURCE_DIR")


@pytest.fixture(scope="module")
def default_data(source_dir):
    folder = os.path.join(source_dir, "datasets", "default")
    return {"circles": os.path.join(folder, "circles.bag"),
            "drive": os.path.join(folder, "drive.bag"),
            "route": os.path.join(folder, "drive_route.txt")}


@pytest.fixture(scope="module")
def circles(tmp_path_factory):
    """A simulated donuts recording (seed 4)."""
    return nav.simulate(donuts=True, seed=4, out=tmp_path_factory.mktemp("circles"))


@pytest.fixture(scope="module")
def short_drive(tmp_path_factory, default_data):
    """The first 150 s of the default route (seed 5): a short drive for exact comparisons."""
    return nav.simulate(route=default_data["route"], duration=150, seed=5,
                        out=tmp_path_factory.mktemp("short_drive"))


class Cli:
    """Runs `nav COMMAND ARGS... --out DIR` and reads what it wrote."""

    def __init__(self, executable, folder):
        self.executable = executable
        self.folder = folder

    def __call__(self, command, *args, out_name="out"):
        out = os.path.join(self.folder, f"{command}-{out_name}")
        run = subprocess.run([self.executable, command, *args, "--out", out],
                             capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        return out

    def error(self, command, *args):
        """The CLI's stderr and exit code for arguments it rejects."""
        run = subprocess.run([self.executable, command, *args], capture_output=True, text=True)
        return run.returncode, run.stderr


@pytest.fixture(scope="module")
def cli(executable, tmp_path_factory):
    return Cli(executable, str(tmp_path_factory.mktemp("cli")))


def read_csv(folder, name):
    return pd.read_csv(os.path.join(folder, name))
