#!/usr/bin/env bash
# The end-to-end benchmark (issue 10): on a 1280x720 30 fps simulated drive
# (H.264 in MP4, as dashcams write) and on the real clips in
# ../shared/data/dashcam, frames per second of decoding alone, of each
# element added in turn and of the whole default pipeline, all in one run;
# CPU time per element; peak memory of each stage (tools/ppd-bench-pipeline).
#
#   bench/pipeline.sh [DETECTOR (hog)] [SECONDS (30)] [OUTDIR]
#
# DETECTOR hog is ppd-record's default, on a thread of its own and at least
# every second frame; dnn takes YOLOX-nano (PPD_MODEL, default
# ../shared/data/models/yolox-nano/yolox_nano.onnx) on a thread of its own at
# 320x320; both as ppd-record's pipelines run them (pipelines/detectors.sh).
# Extra options for the tool in PPD_BENCH_ARGS, after those (for example
# "--interval 1": every frame).
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
DETECTOR=${1:-hog}
SECONDS_=${2:-30}
OUT=${3:-$(mktemp -d)}
DATA=${PPD_SHARED_DATA:-$ROOT/../shared/data}
# shellcheck source=pipelines/detectors.sh
source "$ROOT/pipelines/detectors.sh"
mkdir -p "$OUT"
export GST_PLUGIN_PATH=$BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}

args=(--detector "$DETECTOR")
# The detector as the pipelines run it (pipelines/detectors.sh).
[ "$DETECTOR" = dnn ] && args+=(--model "$PPD_YOLOX_MODEL" --interval auto --threads "$PPD_YOLOX_THREADS"
                                --detect-props "model-input-size=$PPD_YOLOX_INPUT_SIZE")
[ "$DETECTOR" = hog ] && args+=(--interval auto --max-interval "$PPD_HOG_MAX_INTERVAL")
# shellcheck disable=SC2206
args+=(${PPD_BENCH_ARGS:-})

# The simulator's camera: 60 degrees, 1.4 m; at 1280 px wide fx = 1108.5.
drive=$OUT/drive-1280x720-30fps.mp4
if [ ! -s "$drive" ]; then
  echo "rendering ${SECONDS_} s of a 1280x720 30 fps drive into $drive"
  gst-launch-1.0 -q ppdsimsrc scenario=drive drive-duration="$SECONDS_" seed=5 \
    ! video/x-raw,width=1280,height=720,framerate=30/1 ! videoconvert \
    ! openh264enc bitrate=8000000 gop-size=30 ! h264parse ! mp4mux ! filesink location="$drive"
fi
nproc_=$(nproc)
echo "machine: $nproc_ cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
"$BUILD/tools/ppd-bench-pipeline" "${args[@]}" --fx 1108.5 --camera-height 1.4 "$drive"
for clip in "$DATA"/dashcam/*.mp4; do
  [ -e "$clip" ] || continue
  "$BUILD/tools/ppd-bench-pipeline" "${args[@]}" "$clip"
done
