#!/usr/bin/env bash
# A V4L2 camera (a USB webcam, a capture card) into the driving diary, live:
# raw or MJPEG frames are decoded, a leaky queue of 2 frames drops the
# oldest when the chain falls behind. Ctrl-C ends the drive cleanly.
#
#   pipelines/v4l2.sh [DEVICE] [OUTDIR] [PPD-RECORD OPTIONS...]   (/dev/video0, out/v4l2)
#
#   pipelines/v4l2.sh /dev/video2 out/v4l2 --fx 620 --fy 620 --camera-height 1.25
#
# The camera's own size and rate are used; to ask for one, record with a
# launch line instead:
#   gst-launch-1.0 -e v4l2src device=/dev/video0 ! image/jpeg,width=1280,height=720,framerate=30/1 \
#     ! decodebin ! queue leaky=downstream max-size-buffers=2 max-size-bytes=0 max-size-time=0 \
#     ! videoconvert ! video/x-raw,format=I420 ! ppdodometry fx=... fy=... camera-height=... \
#     ! queue max-size-buffers=1 ! ppddetect ! ppdtrack ! ppdevents \
#     ! ppddiarysink location=out/v4l2/diary.db clip-folder=out/v4l2/clips
set -euo pipefail
DEVICE=/dev/video0
if [ $# -ge 1 ] && [ "${1#-}" = "$1" ]; then DEVICE=$1; shift; fi
if [ ! -c "$DEVICE" ]; then
  echo "v4l2.sh: $DEVICE is not a video device (ls /dev/video*; v4l2-ctl --list-devices)" >&2
  exit 1
fi
. "$(dirname "${BASH_SOURCE[0]}")/record-common.sh"
OUT=$ROOT/out/v4l2
if [ $# -ge 1 ] && [ "${1#-}" = "$1" ]; then OUT=$1; shift; fi
record_into "$OUT" "$DEVICE" "$@"
