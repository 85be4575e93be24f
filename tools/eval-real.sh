#!/usr/bin/env bash
# The real-footage benchmark (issue 24, docs/real-footage.md): every real
# clip in ../shared/data through ppd-record as a user would run it, with no
# calibration given, then again with the calibration where one exists (KITTI:
# its calib.txt and the 1.65 m camera height), and once more with the camera
# the first run learnt (ppd-record --save-calibration, then --calibration:
# the two passes a user makes to calibrate from the video), scored against
# the hand labels of tests/data/real-footage.json by ppd-eval-real.
#
#   tools/eval-real.sh [BUILD_DIR]        (default: build)
#
#   env: DETECTOR (hog | dnn; default hog; dnn is YOLOX-nano from
#        ../shared/data/models/yolox-nano), PPD_SHARED_DATA (../shared/data),
#        OUT (where the runs go; default out/eval-real), CLIPS (a space
#        separated subset, e.g. "kitti-00 kitti-06"; the totals are then the
#        subset's: for looking into a clip, never for a figure to report),
#        RECORD_ARGS (more ppd-record options, e.g. "--detect-interval auto")
#
# BUILD_DIR gives the plugins (the elements being judged) and ppd-record; a
# build whose ppd-record has no --metas / --no-calibration (before this
# benchmark) is driven by this checkout's build/tools/ppd-record instead,
# which only builds the same pipeline. The scorer is always this checkout's.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=$(cd "${1:-$ROOT/build}" && pwd)
DATA=${PPD_SHARED_DATA:-$ROOT/../shared/data}
OUT=${OUT:-$ROOT/out/eval-real}
DETECTOR=${DETECTOR:-hog}
LABELS=$ROOT/tests/data/real-footage.json
SCORER=$ROOT/build/tools/ppd-eval-real

if [ ! -d "$DATA/dashcam" ] || [ ! -d "$DATA/kitti-odometry" ]; then
  echo "eval-real: skipped: no real clips in $DATA (dashcam/, kitti-odometry/); set PPD_SHARED_DATA" >&2
  exit 77
fi
[ -x "$SCORER" ] || { echo "eval-real: no $SCORER: build this checkout first (meson compile -C build)" >&2; exit 1; }
[ -d "$BUILD/plugins" ] || { echo "eval-real: no $BUILD/plugins" >&2; exit 1; }
RECORD=$BUILD/tools/ppd-record
if ! "$RECORD" --help 2>/dev/null | grep -q -- '--metas'; then
  echo "eval-real: $RECORD has no --metas: recording with $ROOT/build/tools/ppd-record and the plugins of $BUILD"
  RECORD=$ROOT/build/tools/ppd-record
fi
export GST_PLUGIN_PATH="$BUILD/plugins"
case $DETECTOR in
  hog) DETECT=(--detector hog) ;;
  dnn) DETECT=(--detector dnn --model "$DATA/models/yolox-nano/yolox_nano.onnx") ;;
  *) echo "eval-real: DETECTOR is hog or dnn" >&2; exit 2 ;;
esac
# shellcheck disable=SC2206
DETECT+=(${RECORD_ARGS:-})

rm -rf "$OUT"
mkdir -p "$OUT"
RUNS=()
# run CLIP MODE SOURCE [PPD-RECORD OPTIONS...]
run() {
  local clip=$1 mode=$2 source=$3
  shift 3
  if [ -n "${CLIPS:-}" ] && [[ " $CLIPS " != *" $clip "* ]]; then return; fi
  local dir=$OUT/$mode/$clip
  mkdir -p "$dir"
  local t0=$SECONDS
  if ! "$RECORD" --quiet --no-clips --diary "$dir/diary.db" --metas "$dir/metas.jsonl" "${DETECT[@]}" "$@" \
      "$source" 2>"$dir/record.log"; then
    echo "eval-real: ppd-record failed on $clip ($mode); see $dir/record.log" >&2
    tail -5 "$dir/record.log" >&2
    exit 1
  fi
  echo "  $mode $clip: $(wc -l <"$dir/metas.jsonl") frames in $((SECONDS - t0)) s"
  RUNS+=(--run "$clip" "$mode" "$dir/metas.jsonl" "$dir/diary.db")
}

echo "eval-real: plugins $BUILD/plugins, detector $DETECTOR, runs in $OUT"
start=$SECONDS
# A build that cannot save what it learnt has no self-calibrated runs.
SAVE=()
if "$RECORD" --help 2>/dev/null | grep -q -- '--save-calibration'; then SAVE=(--save-calibration); fi
# uncal CLIP SOURCE [OPTIONS...]: no calibration, saving the camera learnt
uncal() {
  local clip=$1 source=$2
  shift 2
  if [ ${#SAVE[@]} -gt 0 ]; then
    run "$clip" uncal "$source" "$@" "${SAVE[@]}" "$OUT/uncal/$clip.camera.yaml"
  else
    run "$clip" uncal "$source" "$@"
  fi
}
for clip in solidWhiteRight udacity-project-small1 udacity-project-small2 udacity-project-cut test_video; do
  uncal "$clip" "$DATA/dashcam/$clip.mp4"
done
uncal kitti-00 "$DATA/kitti-odometry/00" --no-calibration
uncal kitti-06 "$DATA/kitti-odometry/06" --no-calibration
# With the calibration: KITTI's calib.txt and 1.65 m (ppd-record's default for
# a KITTI folder, as pipelines/kitti.sh runs it). The dashcam clips have none.
run kitti-00 calib "$DATA/kitti-odometry/00"
run kitti-06 calib "$DATA/kitti-odometry/06"
# Self-calibrated: every clip again with the camera its first run learnt.
if [ ${#SAVE[@]} -gt 0 ]; then
  for clip in solidWhiteRight udacity-project-small1 udacity-project-small2 udacity-project-cut test_video; do
    run "$clip" selfcal "$DATA/dashcam/$clip.mp4" --calibration "$OUT/uncal/$clip.camera.yaml"
  done
  for seq in 00 06; do
    run kitti-$seq selfcal "$DATA/kitti-odometry/$seq" --no-calibration --calibration "$OUT/uncal/kitti-$seq.camera.yaml"
  done
fi
echo "recorded in $((SECONDS - start)) s"

echo
echo "uncal: no calibration given; calib: with the calibration; selfcal: with the camera the uncal run learnt"
echo "(its ppd-camera, saved and given back). set D development (tuned on), U untouched."
echo "speed%: mean relative error of the per-frame speed vs the label, rms%: its RMS; 80-125: seconds whose"
echo "mean speed is in 80-125 km/h (freeway clips); dist%: the diary's distance vs the label; stopped: the"
echo "diary's time stopped; found/miss/F: events found / missed / false (same type, intervals overlap, one"
echo "to one); F/min: false events per minute; ids/car: confirmed track ids (median box >= the labels' size)"
echo "per labelled car; dup: longest run of frames two confirmed tracks overlap (IoU > 0.5); jumps: times a"
echo "confirmed track's box moved more than its width from one frame to the next (handed to another object)."
"$SCORER" --labels "$LABELS" --data "$DATA" "${RUNS[@]}"
