#!/usr/bin/env bash
# Regenerates the embedded default data in datasets/default/ from its checked-in configs with
# `nav simulate` (datasets/README.md). Run from anywhere after building:
#   bash tools/make_default_datasets.sh [path/to/nav]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
nav="${1:-$root/build/tools/nav}"
cd "$root"
"$nav" simulate --config datasets/default/circles.cfg --out datasets/default
"$nav" simulate --config datasets/default/drive.cfg --out datasets/default
