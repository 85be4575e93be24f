#!/usr/bin/env bash
# PNG screenshots of ppdoverlay, one a second, at 540 and 720 rows, on a
# simulated drive (a sudden stop for a crossing pedestrian, then a car
# overtaking the ego) and on ../shared/data/dashcam/solidWhiteRight.mp4, so that a
# person can check the overlay is readable. The analysis runs once per
# video at its own size; the video is then scaled to each height before
# the overlay (metas follow a scale), so the overlay draws at the size it
# is seen at.
#
#   tools/overlay-screenshots.sh [OUTDIR]          (OUTDIR: out/overlay-screenshots)
#
#   env: PPD_BUILD_DIR (build), PPD_DETECTOR (dnn | hog; dnn when the
#        YOLOX model is in ../shared/data), PPD_SHARED_DATA
#
# Writes OUTDIR/sim-540-NNN.png, sim-720-NNN.png, dashcam-540-NNN.png,
# dashcam-720-NNN.png (NNN: the second of the video).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
DATA=${PPD_SHARED_DATA:-$ROOT/../shared/data}
OUT=${1:-$ROOT/out/overlay-screenshots}
export GST_PLUGIN_PATH="$BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"
gst-inspect-1.0 ppdoverlay >/dev/null || { echo "no ppdoverlay in $BUILD/plugins: build first" >&2; exit 1; }

YOLOX=$DATA/models/yolox-nano/yolox_nano.onnx
DETECTOR=${PPD_DETECTOR:-$([ -f "$YOLOX" ] && echo dnn || echo hog)}
case $DETECTOR in
  dnn) DETECT="detector=dnn model=$YOLOX"; TRACK="birth-score=0.3" ;;
  *) DETECT=""; TRACK="" ;;
esac
mkdir -p "$OUT"
rm -f "$OUT"/sim-*.png "$OUT"/dashcam-*.png

# shoot NAME SOURCE ODOMETRY-PROPERTIES: the source's frames through the
# chain, then at 540 and 720 rows through ppdoverlay, one PNG a second.
shoot() {
  local name=$1 source=$2 odometry=$3 branches="" h w
  for h in 540 720; do
    w=$(( h * 16 / 9 ))
    branches+=" t. ! queue max-size-buffers=4 ! videoscale ! video/x-raw,width=$w,height=$h,pixel-aspect-ratio=1/1"
    branches+=" ! ppdoverlay ! videorate drop-only=true ! video/x-raw,framerate=1/1 ! videoconvert"
    branches+=" ! pngenc ! multifilesink sync=false location=$OUT/$name-$h-%03d.png"
  done
  echo "$name: $DETECTOR detector ..."
  # shellcheck disable=SC2086  # the properties are words
  gst-launch-1.0 -q -e $source ! videoconvert ! video/x-raw,format=I420 \
    ! ppdodometry $odometry ! ppddetect $DETECT ! ppdtrack $TRACK ! ppdevents \
    ! tee name=t $branches
}

shoot sim "ppdsimsrc scenario=sudden-stop-pedestrian,overtaken seed=3 ! video/x-raw,width=1280,height=720,framerate=30/1" \
  "fx=1108.5125 fy=1108.5125 camera-height=1.4"
if [ -f "$DATA/dashcam/solidWhiteRight.mp4" ]; then
  shoot dashcam "filesrc location=$DATA/dashcam/solidWhiteRight.mp4 ! decodebin" "camera-height=1.4"
else
  echo "no $DATA/dashcam/solidWhiteRight.mp4: dashcam screenshots skipped" >&2
fi
ls "$OUT" | sed -n '1~8p' | sed "s|^|$OUT/|"
echo "$(ls "$OUT"/*.png | wc -l) screenshots in $OUT"
