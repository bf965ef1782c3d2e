#!/usr/bin/env bash
# Set up (packages, build) and run the whole test suite (every test at 1 and
# 2 OpenMP threads). The build must print no compiler warnings.
set -euo pipefail
cd "$(dirname "$0")/.."
log=$(mktemp); trap 'rm -f "$log"' EXIT
bash scripts/setup.sh 2>&1 | tee "$log"
if grep -q "warning:" "$log"; then
  echo "test: the build printed compiler warnings:" >&2
  grep "warning:" "$log" | sort | uniq -c >&2
  exit 1
fi
ctest --test-dir build --output-on-failure -j1
