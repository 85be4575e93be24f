#!/usr/bin/env bash
# The main job: the longest ppd pipeline that exists today, end to end, from
# the uninstalled build. It grows with every element.
#
#   pipelines/main-job.sh [OUTDIR]      (default: out/main-job)
#
# Today: a 10 s test-pattern drive through ppdmetadump, written as a WebM
# video a browser plays and a JSON-lines file of every ppd meta per frame.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
OUT=${1:-$ROOT/out/main-job}
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
mkdir -p "$OUT"

export GST_PLUGIN_PATH="$BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"

gst-inspect-1.0 ppd >/dev/null || {
  echo "the ppd plugin is not in $BUILD/plugins: run scripts/dev.sh setup" >&2
  exit 1
}

gst-launch-1.0 -e \
  videotestsrc num-buffers=300 pattern=ball \
  ! video/x-raw,width=1280,height=720,framerate=30/1 \
  ! ppdmetadump location="$OUT/metas.jsonl" \
  ! videoconvert ! vp8enc deadline=1 cpu-used=8 ! webmmux \
  ! filesink location="$OUT/drive.webm"

frames=$(wc -l <"$OUT/metas.jsonl")
echo
echo "main job done: $frames frames"
echo "  video: $OUT/drive.webm"
echo "  metas: $OUT/metas.jsonl"
