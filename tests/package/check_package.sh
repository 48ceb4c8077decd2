#!/usr/bin/env bash
# Installs nav from BUILD_DIR into a scratch prefix and builds a consumer project against it
# with find_package(nav), then runs the consumer.
set -euo pipefail
build_dir=$1
source_dir=$2
scratch="$build_dir/test-output/package"
rm -rf "$scratch" && mkdir -p "$scratch"
cmake --install "$build_dir" --prefix "$scratch/prefix" > "$scratch/install.log"
cmake -S "$source_dir/tests/package/consumer" -B "$scratch/build" \
  -DCMAKE_PREFIX_PATH="$scratch/prefix" > "$scratch/configure.log"
cmake --build "$scratch/build" > "$scratch/build.log"
"$scratch/build/consumer"
