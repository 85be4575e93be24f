#!/usr/bin/env bash
# A KITTI odometry sequence (calib.txt with image_2/ colour or image_0/ grey
# NNNNNN.png at 10 Hz) into the driving diary. ppd-record takes the camera
# from calib.txt and the camera height as KITTI's 1.65 m.
#
#   pipelines/kitti.sh SEQUENCE_DIR [OUTDIR] [PPD-RECORD OPTIONS...]   (OUTDIR: out/kitti-SEQ)
#
#   pipelines/kitti.sh ../shared/data/kitti-odometry/00
#
# As a launch line (pipelines/kitti-odometry.sh does the same into poses):
#   gst-launch-1.0 -e multifilesrc location=SEQ/image_2/%06d.png index=0 stop-index=LAST \
#       caps=image/png,framerate=10/1 ! pngdec ! queue ! videoconvert ! video/x-raw,format=I420 \
#     ! ppdodometry calibration=SEQ/calib.txt camera-height=1.65 ! queue max-size-buffers=1 \
#     ! ppddetect ! ppdtrack ! ppdevents ! ppddiarysink location=diary.db clip-folder=clips
set -euo pipefail
SEQ=${1:?usage: kitti.sh SEQUENCE_DIR [OUTDIR] [PPD-RECORD OPTIONS...]}
. "$(dirname "${BASH_SOURCE[0]}")/record-common.sh"
OUT=$ROOT/out/kitti-$(basename "$SEQ")
if [ $# -ge 2 ] && [ "${2#-}" = "$2" ]; then OUT=$2; shift 2; else shift; fi
record_into "$OUT" "$SEQ" "$@"
