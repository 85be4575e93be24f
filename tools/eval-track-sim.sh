#!/usr/bin/env bash
# Tracking scores on a rendered drive whose vehicles wear crops the vehicle
# detector never saw (the held-out blocks of shared/data/crops):
#
#   tools/eval-track-sim.sh [BUILD_DIR] [ppdtrack properties...]
#   env: DETECTOR (dnn | hog), SCENARIOS (overtake,pedestrian-crossing), SEED (2),
#        SIZE (1280x720), INTERVAL (1; 0 auto), DETECT_PROPS (more
#        ppddetect properties: max-interval=2 model-input-size=320), OUT (a temporary folder),
#        VIDEOS (render the drive once into a file there and run the chain
#        from it at its own pace: tools/sim-drive.sh)
#
# Renders the drive with ppdsimsrc, runs ppdodometry ! ppddetect ! ppdtrack
# on it, and scores the tracks against the drive's ground truth with
# ppd-eval-mot --sim. DETECTOR=dnn is YOLOX-nano from shared/data/models.
set -euo pipefail
# shellcheck source=tools/sim-eval-setup.sh
source "$(dirname "${BASH_SOURCE[0]}")/sim-eval-setup.sh"
detector_props
# shellcheck source=tools/sim-drive.sh
source "$ROOT/tools/sim-drive.sh"
sim_drive "$OUT/drive.json" "${SCENARIOS:-overtake,pedestrian-crossing}" "${SEED:-2}" "$W" "$H" \
  "$OUT/split/vehicles-held-out.txt"
gst-launch-1.0 -q "${SIM_DRIVE[@]}" ! videoconvert ! ppdodometry $ODOMETRY \
  ! ppddetect interval="${INTERVAL:-1}" "${DETECT[@]}" ${DETECT_PROPS:-} ! ppdtrack "$@" \
  ! ppdmetadump location="$OUT/tracks.jsonl" ! fakesink
"$BUILD/tools/ppd-eval-mot" --sim "$OUT/drive.json" "$OUT/tracks.jsonl"
