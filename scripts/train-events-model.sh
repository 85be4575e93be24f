#!/usr/bin/env bash
# Rebuilds the bundled events model (models/events-default.json): from the
# scenario library, the sub-event classifiers and one STR tree per event; then
# more examples for those trees from drives recorded through the whole chain
# (models/chain/, see its README), taught by ITI. ppdevents loads it by
# default. Deterministic: the same inputs give the same file.
#
#   scripts/train-events-model.sh [OUTPUT]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
OUT=${1:-$ROOT/models/events-default.json}
meson compile -C "$BUILD" ppd-train >/dev/null
"$BUILD/tools/ppd-train" --library "$ROOT/scenarios" --seed 1 --output "$OUT"
"$BUILD/tools/ppd-train" --model "$OUT" --output "$OUT" "$ROOT/models/chain/labels.json"
