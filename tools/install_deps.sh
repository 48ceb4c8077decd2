#!/usr/bin/env bash
# Installs what nav needs on Debian 12 (run as root). Every package comes from Debian.
set -euo pipefail
packages=(
  cmake g++ make pkg-config clang-format
  libeigen3-dev libceres-dev libboost-program-options-dev libgtest-dev libgmock-dev
  libbenchmark-dev libgeographiclib-dev libbz2-dev liblz4-dev libzstd-dev zlib1g-dev
  libsqlite3-dev libmd-dev nlohmann-json3-dev libyaml-cpp-dev libzip-dev
  python3 python3-matplotlib python3-numpy
  python3-dev pybind11-dev python3-pandas python3-pytest  # the Python module (docs/python.md)
  python3-rosbag  # the yardstick of tools/bench/whole_command.py (ROS1 bag reading)
  slurm-wlm munge
  chromium  # headless rendering test of nav run's report.html (tests/run)
)
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done
if [ ${#missing[@]} -gt 0 ]; then
  apt-get update
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
fi
