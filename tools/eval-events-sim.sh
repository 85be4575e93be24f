#!/usr/bin/env bash
# End-to-end event scores: rendered drives (vehicles wearing crops the vehicle
# detector never saw) through the whole chain, ppdodometry ! ppddetect !
# ppdtrack ! ppdevents, scored against the drives' ground truth by the
# paper's protocol (IoU 0.5, one to one):
#
#   tools/eval-events-sim.sh [BUILD_DIR] [ppdevents properties...]
#   env: SCENARIOS (comma list, one drive per seed; default: every library
#        scenario), SEEDS (space list, default "101 102": seeds the bundled
#        event model was not trained on, which are 1-10 and 1001-1010),
#        DETECTOR (dnn | hog), SIZE (1280x720), INTERVAL (1; 0 auto), DETECT_PROPS (more ppddetect
#        properties: max-interval=2 model-input-size=320), OUT (a temporary folder),
#        TRACK (ppdtrack properties; with dnn, default birth-score=0.3: YOLOX
#        scores the rendered cars 0.3-0.6, below the default 0.5 made for HOG),
#        VIDEOS (render each drive once into a file there and run the chain
#        from it at its own pace: tools/sim-drive.sh; without it the
#        renderer, slower than the chain, feeds it, and interval=0 detects
#        on every frame)
#
# Each drive's records stay in OUT (drive-SEED.json, metas-SEED.jsonl), so
# `ppd-eval-events --score --replay --model M ...` can try another model on
# them without rendering again.
set -euo pipefail
# shellcheck source=tools/sim-eval-setup.sh
source "$(dirname "${BASH_SOURCE[0]}")/sim-eval-setup.sh"
ALL=$(cd "$ROOT/scenarios" && ls *.json | sed 's/\.json$//' | paste -sd, -)

detector_props
TRACK_DEFAULT=""
if [ "${DETECTOR:-dnn}" = dnn ]; then TRACK_DEFAULT="birth-score=0.3"; fi
# shellcheck source=tools/sim-drive.sh
source "$ROOT/tools/sim-drive.sh"
PAIRS=()
for seed in ${SEEDS:-101 102}; do
  [ -s "$OUT/metas-$seed.jsonl" ] && [ "${REUSE:-0}" = 1 ] || {
    sim_drive "$OUT/drive-$seed.json" "${SCENARIOS:-$ALL}" "$seed" "$W" "$H" "$OUT/split/vehicles-held-out.txt"
    start=$(date +%s)
    gst-launch-1.0 -q "${SIM_DRIVE[@]}" ! videoconvert ! ppdodometry $ODOMETRY \
      ! ppddetect interval="${INTERVAL:-1}" "${DETECT[@]}" ${DETECT_PROPS:-} ! ppdtrack ${TRACK-$TRACK_DEFAULT} ! ppdevents "$@" \
      ! ppdmetadump location="$OUT/metas-$seed.jsonl" ! fakesink
    echo "seed $seed: $(wc -l <"$OUT/metas-$seed.jsonl") frames in $(( $(date +%s) - start )) s" >&2
  }
  PAIRS+=("$OUT/drive-$seed.json" "$OUT/metas-$seed.jsonl")
done
"$BUILD/tools/ppd-eval-events" --score "${PAIRS[@]}"
