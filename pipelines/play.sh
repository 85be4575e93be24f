#!/usr/bin/env bash
# Plays a video file in a window with what ppd sees drawn on it: playbin
# with ppdbin (odometry, detection, tracking, events and ppdoverlay) as its
# video filter, so sound, seeking and the window are the player's own.
# YOLOX-nano from ../shared/data/models when it is there, the bundled HOG
# models otherwise (as pipelines/file.sh).
#
#   pipelines/play.sh VIDEO [PPDBIN PROPERTIES...]
#
#   pipelines/play.sh dashcam.mp4
#   pipelines/play.sh dashcam.mp4 fx=1108.5 fy=1108.5 camera-height=1.4
#
#   env: PPD_BUILD_DIR (build), PPD_DETECTOR (dnn | hog), PPD_SHARED_DATA,
#        PPD_VIDEO_SINK (autovideosink)
#
# The same by hand:
#   gst-launch-1.0 playbin uri=file:///.../dashcam.mp4 \
#     video-filter="ppdbin overlay=true detector=dnn detector-model=.../yolox_nano.onnx detect-interval=0 detector-input-size=320 detect-threads=0 track-birth-score=0.3"
set -euo pipefail
VIDEO=${1:?usage: play.sh VIDEO [PPDBIN PROPERTIES...]}
shift
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
export GST_PLUGIN_PATH="$BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"
gst-inspect-1.0 ppdbin >/dev/null 2>&1 || { echo "no ppdbin in $BUILD/plugins: build first, or set PPD_BUILD_DIR" >&2; exit 1; }
[ -f "$VIDEO" ] || { echo "no such file: $VIDEO" >&2; exit 1; }

# shellcheck source=pipelines/detectors.sh
source "$ROOT/pipelines/detectors.sh"
YOLOX=$PPD_YOLOX_MODEL
DETECTOR=${PPD_DETECTOR:-$([ -f "$YOLOX" ] && echo dnn || echo hog)}
FILTER="ppdbin overlay=true detector=$DETECTOR"
# YOLOX scores rendered and real cars lower than HOG: tracks start from 0.3.
# On a thread of its own at 320x320, as the recorder runs it (pipelines/detectors.sh).
[ "$DETECTOR" = dnn ] && FILTER+=" detector-model=$YOLOX detect-interval=0 detector-input-size=$PPD_YOLOX_INPUT_SIZE detect-threads=$PPD_YOLOX_THREADS track-birth-score=$PPD_YOLOX_BIRTH_SCORE"
[ "$DETECTOR" = hog ] && FILTER+=" detect-interval=$PPD_HOG_INTERVAL detect-max-interval=$PPD_HOG_MAX_INTERVAL"
# The caller's properties come last: the last of a repeated one wins.
[ $# -gt 0 ] && FILTER+=" $*"
URI="file://$(cd "$(dirname "$VIDEO")" && pwd)/$(basename "$VIDEO")"
echo "playing $URI with $FILTER"
exec gst-launch-1.0 playbin uri="$URI" video-filter="$FILTER" video-sink="${PPD_VIDEO_SINK:-autovideosink}"
