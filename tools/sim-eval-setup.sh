# shellcheck shell=bash
# The start the simulator evaluations share, sourced with their arguments by
# eval-detection-sim.sh, eval-track-sim.sh and eval-events-sim.sh: ROOT,
# BUILD (the first argument, shifted off), DATA (it must have crops, else the
# evaluation is skipped: exit 77), OUT (made), the frame size W x H of SIZE,
# and the crops the vehicle model never saw, as ppd-train-detector splits
# them, in OUT/split; GST_PLUGIN_PATH, the build's plugins; ODOMETRY, the
# ppdodometry properties for the simulator's camera. detector_props sets
# DETECT, the ppddetect properties of DETECTOR (dnn, the default: YOLOX-nano
# from DATA/models; hog: the element's own).
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-$ROOT/build}
[ $# -gt 0 ] && shift
DATA=${PPD_SHARED_DATA:-$ROOT/../shared/data}
[ -d "$DATA/crops" ] || { echo "no $DATA/crops: nothing to texture vehicles with" >&2; exit 77; }
OUT=${OUT:-$(mktemp -d)}
mkdir -p "$OUT"
W=${SIZE:-1280x720}; W=${W%x*}; H=${SIZE:-1280x720}; H=${H#*x}
"$BUILD/tools/ppd-train-detector" "$DATA/crops" --write-split "$OUT/split" >/dev/null
export GST_PLUGIN_PATH=$BUILD/plugins
# The simulator films with the element's default camera (60 degrees, 1.4 m): nothing to learn.
# shellcheck disable=SC2034  # read by the script that sources this
ODOMETRY=$(gst-inspect-1.0 ppdodometry 2>/dev/null | grep -q '"self-calibrate"\|self-calibrate  ' && echo self-calibrate=false || true)
detector_props() {
  # shellcheck disable=SC2034
  case ${DETECTOR:-dnn} in
    dnn) DETECT=(detector=dnn model="$DATA/models/yolox-nano/yolox_nano.onnx") ;;
    hog) DETECT=() ;;
    *) echo "DETECTOR is dnn or hog" >&2; exit 2 ;;
  esac
}
