#!/usr/bin/env bash
# A video file (any container and codec GStreamer decodes: MP4/H.264,
# WebM/VP8, MKV, AVI, ...) into the driving diary, as fast as the machine
# goes; no frame is dropped.
#
#   pipelines/file.sh VIDEO [OUTDIR] [PPD-RECORD OPTIONS...]     (OUTDIR: out/file)
#
#   pipelines/file.sh dashcam.mp4 out/commute --fx 1108.5 --fy 1108.5 --camera-height 1.4
#   pipelines/file.sh dashcam.mp4 out/commute --realtime      # at its own pace, as a camera
#
# The same as a launch line (docs/pipelines.md explains each element):
#   gst-launch-1.0 -e uridecodebin uri=file:///.../dashcam.mp4 caps='video/x-raw(ANY)' \
#     ! queue ! videoconvert ! video/x-raw,format=I420 ! ppdodometry fx=... fy=... camera-height=1.4 \
#     ! queue max-size-buffers=1 ! ppddetect ! ppdtrack ! ppdevents \
#     ! ppddiarysink location=out/file/diary.db clip-folder=out/file/clips
set -euo pipefail
VIDEO=${1:?usage: file.sh VIDEO [OUTDIR] [PPD-RECORD OPTIONS...]}
. "$(dirname "${BASH_SOURCE[0]}")/record-common.sh"
OUT=$ROOT/out/file
if [ $# -ge 2 ] && [ "${2#-}" = "$2" ]; then OUT=$2; shift 2; else shift; fi
record_into "$OUT" "$VIDEO" "$@"
