#!/usr/bin/env bash
# The main job: the longest ppd pipeline that exists today, end to end, from
# the uninstalled build. It grows with every element.
#
#   pipelines/main-job.sh [OUTDIR]      (default: out/main-job)
#
# A simulated 167 s drive through the paper's six events (ppdsimsrc: long
# stopping, overtake, overtaken, sudden acceleration, sudden stops for a
# pedestrian and for a car; seed 201, which the bundled event model never
# saw) at 1280x720, through the whole chain: visual odometry (ppdodometry),
# detection (ppddetect: YOLOX-nano from ../shared/data/models when it is
# there, else the bundled HOG models), tracking (ppdtrack), event
# recognition (ppdevents) and ppdmetadump, into the driving diary
# (ppddiarysink: the drive, its trajectory, events and actor tracks, a WebM
# clip of each event) and a WebM video of the whole drive; the drive's ground
# truth (events, ego trajectory, objects) with its KITTI poses beside. Then
# the recognised events are scored against the ground truth, the diary is
# checked against it (ppd-eval-diary: every recognised event with a clip that
# covers it plus the rolls, the summary within 2 %), the recogniser is
# scored by the paper's protocol, and the diary is listed and summarised.
#
#   env: PPD_SCENARIOS (comma list of library scenarios), PPD_SEED (201),
#        PPD_DETECTOR (dnn | hog; default dnn when the model is there),
#        PPD_DETECT_PROPS (more ppddetect properties; "interval=1": YOLOX on
#        every frame, not on a thread of its own as often as it keeps up;
#        "model-input-size=0 threads=-1": at its own 416, not 320)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
OUT=${1:-$ROOT/out/main-job}
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
SCENARIOS=${PPD_SCENARIOS:-long-stopping,overtake,overtaken,sudden-acceleration,sudden-stop-pedestrian,sudden-stop-vehicle}
SEED=${PPD_SEED:-201}
# shellcheck source=pipelines/detectors.sh
source "$ROOT/pipelines/detectors.sh"
YOLOX=$PPD_YOLOX_MODEL
DETECTOR=${PPD_DETECTOR:-$([ -f "$YOLOX" ] && echo dnn || echo hog)}
case $DETECTOR in
  # YOLOX scores the rendered cars 0.3-0.6: tracks start from 0.3 (ppdtrack's
  # default 0.5 suits the HOG detectors' scale).
  # On a thread of its own, as often as it keeps up, at 320x320, a core
  # left to the stream (pipelines/detectors.sh).
  dnn) DETECT=(detector=dnn model="$YOLOX" interval=0 model-input-size="$PPD_YOLOX_INPUT_SIZE"
               threads="$PPD_YOLOX_THREADS"); TRACK=(birth-score="$PPD_YOLOX_BIRTH_SCORE") ;;
  hog) DETECT=(interval="$PPD_HOG_INTERVAL" max-interval="$PPD_HOG_MAX_INTERVAL"); TRACK=() ;;
  *) echo "PPD_DETECTOR is dnn or hog" >&2; exit 2 ;;
esac
mkdir -p "$OUT"

export GST_PLUGIN_PATH="$BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"

gst-inspect-1.0 ppdsimsrc >/dev/null || {
  echo "the ppd plugin is not in $BUILD/plugins: run scripts/dev.sh setup" >&2
  exit 1
}

# The diary of this run only: a diary holds many drives, and a second run
# into the same folder would otherwise list the first one's too.
rm -rf "$OUT/diary.db" "$OUT/diary.db-wal" "$OUT/diary.db-shm" "$OUT/clips"

echo "simulating and recording a drive of $SCENARIOS (seed $SEED; detector $DETECTOR) ..."
start=$(date +%s)
gst-launch-1.0 -q -e \
  ppdsimsrc scenario="$SCENARIOS" seed="$SEED" ground-truth="$OUT/drive.json" \
  ! video/x-raw,format=I420,width=1280,height=720 \
  ! ppdodometry fx=1108.5125 fy=1108.5125 camera-height=1.4 \
  ! ppddetect "${DETECT[@]}" ${PPD_DETECT_PROPS:-} \
  ! ppdtrack "${TRACK[@]}" \
  ! ppdevents \
  ! ppdmetadump location="$OUT/metas.jsonl" \
  ! tee name=t \
  t. ! queue ! videoconvert ! vp8enc deadline=1 cpu-used=8 threads=2 target-bitrate=4000000 keyframe-max-dist=30 \
     ! webmmux ! filesink location="$OUT/drive.webm" \
  t. ! queue ! ppddiarysink location="$OUT/diary.db" clip-folder="$OUT/clips"

frames=$(wc -l <"$OUT/metas.jsonl")
seconds=$(( $(date +%s) - start ))
# Rendering included: the simulator draws every frame in the same pipeline.
echo "$frames frames in $seconds s ($(awk -v f="$frames" -v s="$seconds" 'BEGIN { printf "%.1f", (s > 0 ? f / s : 0) }') frames a second, rendering included)"

echo "the recognised events against the drive's ground truth (IoU >= 0.5, one to one):"
"$BUILD/tools/ppd-eval-events" --score "$OUT/drive.json" "$OUT/metas.jsonl" | sed 's/^/  /'
echo "the diary against the drive's ground truth (ppd-eval-diary):"
"$BUILD/tools/ppd-eval-diary" "$OUT/diary.db" "$OUT/drive.json" | sed 's/^/  /' || true

echo "scoring the event recogniser by the paper's protocol (noisy simulated trajectories) ..."
"$BUILD/tools/ppd-eval-events" --rounds 50 --csv "$OUT/events-pr.csv" --plot "$OUT/events-pr.png" \
  >"$OUT/events-eval.txt" 2>/dev/null
sed -n '/paper/,/^total/p' "$OUT/events-eval.txt"
echo
echo "main job done: $frames frames"
echo "  video:        $OUT/drive.webm   (open it in a browser or any player)"
echo "  ground truth: $OUT/drive.json   (events, ego trajectory, objects per frame)"
echo "  events:       $OUT/events-eval.txt, $OUT/events-pr.png   (recogniser scores, PR curves)"
echo "  KITTI poses:  $OUT/drive.poses.txt"
echo "  metas:        $OUT/metas.jsonl   (ego motion, objects, tracks and events per frame)"
echo "  diary:        $OUT/diary.db   (clips in $OUT/clips; ppd-diary list|search|summary|export)"
echo "  odometry against the ground truth (ppd-eval-odometry --sim):"
"$BUILD/tools/ppd-eval-odometry" --sim "$OUT/drive.json" "$OUT/metas.jsonl" | sed 's/^/    /'
if [ -x /usr/bin/python3 ]; then
  /usr/bin/python3 - "$OUT/drive.json" <<'PY'
import json, sys
gt = json.load(open(sys.argv[1]))
print("  chapters:     " + ", ".join(c["name"] for c in gt["chapters"]))
for e in gt["events"]:
    print("  event: %-24s %6.1f - %6.1f s  mean speed %4.1f km/h%s" % (
        e["type"], e["start"], e["end"], e["mean_speed"] * 3.6,
        ("  cause: " + e["cause"]) if e["cause"] else ""))
PY
fi

echo
echo "the driving diary (ppd-diary list):"
"$BUILD/tools/ppd-diary" list "$OUT/diary.db" | sed 's/^/  /'
echo "driving habits (ppd-diary summary):"
"$BUILD/tools/ppd-diary" summary "$OUT/diary.db" | sed 's/^/  /'

echo
echo "open the diary in a browser (the viewer, at http://127.0.0.1:8470/ until Ctrl-C):"
echo "  $BUILD/tools/ppd-diary serve $OUT/diary.db"
