#!/usr/bin/env bash
# An RTSP camera (or any rtsp:// stream) into the driving diary, live: the
# jitter buffer is 200 ms, and a leaky queue of 2 frames before the analysis
# drops the oldest frames when the chain falls behind, so that the latency
# stays bounded. Ctrl-C ends the drive: the diary and the last clip are
# finished before it exits.
#
#   pipelines/rtsp.sh URL [OUTDIR] [PPD-RECORD OPTIONS...]        (OUTDIR: out/rtsp)
#
#   pipelines/rtsp.sh rtsp://192.168.1.20:8554/cam out/rtsp --fx 900 --fy 900 --camera-height 1.3
#
# As a launch line:
#   gst-launch-1.0 -e rtspsrc location=URL latency=200 ! decodebin \
#     ! queue leaky=downstream max-size-buffers=2 max-size-bytes=0 max-size-time=0 \
#     ! videoconvert ! video/x-raw,format=I420 ! ppdodometry fx=... fy=... camera-height=... \
#     ! queue max-size-buffers=1 ! ppddetect ! ppdtrack ! ppdevents \
#     ! ppddiarysink location=out/rtsp/diary.db clip-folder=out/rtsp/clips
set -euo pipefail
URL=${1:?usage: rtsp.sh URL [OUTDIR] [PPD-RECORD OPTIONS...]}
case $URL in rtsp://* | rtsps://* | rtspt://*) ;; *) echo "rtsp.sh: $URL is not an rtsp:// URL" >&2; exit 2 ;; esac
. "$(dirname "${BASH_SOURCE[0]}")/record-common.sh"
OUT=$ROOT/out/rtsp
if [ $# -ge 2 ] && [ "${2#-}" = "$2" ]; then OUT=$2; shift 2; else shift; fi
record_into "$OUT" "$URL" "$@"
