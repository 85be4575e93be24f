#!/usr/bin/env bash
# Detection AP on a rendered drive whose vehicles wear crops the vehicle model
# never saw (the held-out blocks of shared/data/crops):
#
#   tools/eval-detection-sim.sh [BUILD_DIR] [ppddetect properties...]
#   env: SCENARIOS (overtake,pedestrian-crossing), SEED (2), SIZE (1280x720),
#        INTERVAL (5), MIN_HEIGHT (25), OUT (a temporary folder)
#
# Renders the drive with ppdsimsrc, runs ppdodometry ! ppddetect on it and
# scores the objects against the drive's ground truth with ppd-eval-detection.
set -euo pipefail
# shellcheck source=tools/sim-eval-setup.sh
source "$(dirname "${BASH_SOURCE[0]}")/sim-eval-setup.sh"
gst-launch-1.0 -q ppdsimsrc scenario="${SCENARIOS:-overtake,pedestrian-crossing}" seed="${SEED:-2}" \
    ground-truth="$OUT/drive.json" texture-folder="$OUT/split/vehicles-held-out.txt" \
  ! "video/x-raw,width=$W,height=$H" ! videoconvert ! ppdodometry $ODOMETRY \
  ! ppddetect interval="${INTERVAL:-5}" "$@" ! ppdmetadump location="$OUT/objects.jsonl" ! fakesink
"$BUILD/tools/ppd-eval-detection" --sim "$OUT/drive.json" "$OUT/objects.jsonl" --min-height "${MIN_HEIGHT:-25}"
