#!/usr/bin/env bash
# Rebuilds the bundled events model (models/events-default.json) from the
# scenario library: the sub-event classifiers and one STR tree per event, as
# ppdevents loads by default. Deterministic: the same tree gives the same file.
#
#   scripts/train-events-model.sh [OUTPUT]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
OUT=${1:-$ROOT/models/events-default.json}
meson compile -C "$BUILD" ppd-train >/dev/null
"$BUILD/tools/ppd-train" --library "$ROOT/scenarios" --seed 1 --output "$OUT"
