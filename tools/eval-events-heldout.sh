#!/usr/bin/env bash
# Issue 7's end-to-end figure: nine drives (seeds the bundled event model was
# not trained on, two in other chapter orders; a development set, since the
# chain was changed after looking at them: the name is historical) rendered and
# run through the whole chain by tools/eval-events-sim.sh, then scored
# together (IoU 0.5, one to one). A drive takes 15-25 min on two cores; drives
# already recorded in OUT are kept, so an interrupted run goes on where it
# stopped.
#
#   OUT=DIR tools/eval-events-heldout.sh [BUILD_DIR]
#   env: SEEDS (a subset, in the order to record them; default all nine)
#        REPLAY=1: score the events this build's recogniser finds again in the
#        recorded metas (ppd-eval-events --replay), for drives recorded before
#        a change to the events code alone; the element gives the same on them
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-$ROOT/build}
OUT=${OUT:?set OUT to a folder for the drives}
mkdir -p "$OUT"
PAPER=long-stopping,overtake,overtaken,sudden-acceleration,sudden-stop-pedestrian,sudden-stop-vehicle
order() {
  case $1 in
    108) echo sudden-stop-vehicle,overtaken,long-stopping,sudden-stop-pedestrian,overtake,sudden-acceleration ;;
    109) echo overtake,sudden-acceleration,sudden-stop-vehicle,long-stopping,overtaken,sudden-stop-pedestrian ;;
    *) echo "$PAPER" ;;
  esac
}
PAIRS=()
for seed in ${SEEDS:-102 103 104 105 106 107 108 109 201}; do
  REUSE=1 OUT="$OUT/r$seed" SCENARIOS=$(order "$seed") SEEDS=$seed "$ROOT/tools/eval-events-sim.sh" "$BUILD" \
    >"$OUT/r$seed.log" 2>&1 || { cat "$OUT/r$seed.log" >&2; exit 1; }
  echo "seed $seed, as recorded: $(grep -E '^total' "$OUT/r$seed.log")"
  PAIR=("$OUT/r$seed/drive-$seed.json" "$OUT/r$seed/metas-$seed.jsonl")
  if [ "${REPLAY:-0}" = 1 ]; then
    echo "seed $seed, replayed:    $("$BUILD/tools/ppd-eval-events" --score --replay "${PAIR[@]}" | grep -E '^total')"
  fi
  PAIRS+=("${PAIR[@]}")
done
REPLAY_ARGS=()
[ "${REPLAY:-0}" = 1 ] && REPLAY_ARGS=(--replay)
"$BUILD/tools/ppd-eval-events" --score "${REPLAY_ARGS[@]}" "${PAIRS[@]}"
