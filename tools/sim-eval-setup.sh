# shellcheck shell=bash
# The start the simulator evaluations share, sourced with their arguments by
# eval-detection-sim.sh, eval-track-sim.sh and eval-events-sim.sh: ROOT,
# BUILD (the first argument, shifted off), DATA (it must have crops, else the
# evaluation is skipped: exit 77), OUT (made), the frame size W x H of SIZE,
# and the crops the vehicle model never saw, as ppd-train-detector splits
# them, in OUT/split.
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-$ROOT/build}
[ $# -gt 0 ] && shift
DATA=${PPD_SHARED_DATA:-$ROOT/../shared/data}
[ -d "$DATA/crops" ] || { echo "no $DATA/crops: nothing to texture vehicles with" >&2; exit 77; }
OUT=${OUT:-$(mktemp -d)}
mkdir -p "$OUT"
W=${SIZE:-1280x720}; W=${W%x*}; H=${SIZE:-1280x720}; H=${H#*x}
"$BUILD/tools/ppd-train-detector" "$DATA/crops" --write-split "$OUT/split" >/dev/null
