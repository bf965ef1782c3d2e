#!/usr/bin/env bash
# Set up (packages, build) and run the whole test suite (every test at 1 and
# 2 OpenMP threads).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
ctest --test-dir build --output-on-failure -j1
