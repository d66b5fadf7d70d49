#!/usr/bin/env bash
# Exudyn and flexmb on the same machine, one after the other in one run:
# the peer numbers the README quotes. Needs Exudyn in a virtualenv (see
# benches/exudyn/README.md); not part of CI.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${EXUDYN_PYTHON:-/tmp/exu/bin/python}
OUT=${OUT:-/tmp/exudyn_results.json}
"$PY" benches/exudyn/compare.py --elements 30,120 --out "$OUT"
cargo bench --bench peer -- --exudyn "$OUT"
