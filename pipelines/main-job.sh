#!/usr/bin/env bash
# The main job: the longest ppd pipeline that exists today, end to end, from
# the uninstalled build. It grows with every element.
#
#   pipelines/main-job.sh [OUTDIR]      (default: out/main-job)
#
# Today: a simulated 60 s drive (ppdsimsrc, chapters drawn from the scenario
# library) through the visual odometry (ppdodometry), the event recogniser
# (ppdevents, on the ego motion alone until ppdtrack exists) and ppdmetadump,
# written as a WebM video a browser plays, the ego motion and events per
# frame, the driving diary (ppddiarysink: the drive, its trajectory and
# events, a WebM clip of each event) and the drive's ground truth (events,
# ego trajectory, objects) with its KITTI poses; then the recogniser scored
# by the paper's protocol, and the diary listed and summarised.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
OUT=${1:-$ROOT/out/main-job}
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
DURATION=${PPD_DRIVE_DURATION:-60}
SEED=${PPD_SEED:-1}
mkdir -p "$OUT"

export GST_PLUGIN_PATH="$BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"

gst-inspect-1.0 ppdsimsrc >/dev/null || {
  echo "the ppd plugin is not in $BUILD/plugins: run scripts/dev.sh setup" >&2
  exit 1
}

# The diary of this run only: a diary holds many drives, and a second run
# into the same folder would otherwise list the first one's too.
rm -rf "$OUT/diary.db" "$OUT/diary.db-wal" "$OUT/diary.db-shm" "$OUT/clips"

echo "simulating and recording a ${DURATION} s drive (seed $SEED) ..."
gst-launch-1.0 -q -e \
  ppdsimsrc scenario=drive drive-duration="$DURATION" seed="$SEED" ground-truth="$OUT/drive.json" \
  ! video/x-raw,format=I420 \
  ! ppdodometry fx=1108.5125 fy=1108.5125 camera-height=1.4 \
  ! ppdevents \
  ! ppdmetadump location="$OUT/metas.jsonl" \
  ! tee name=t \
  t. ! queue ! videoconvert ! vp8enc deadline=1 cpu-used=8 threads=2 target-bitrate=4000000 keyframe-max-dist=30 \
     ! webmmux ! filesink location="$OUT/drive.webm" \
  t. ! queue ! ppddiarysink location="$OUT/diary.db" clip-folder="$OUT/clips"

frames=$(wc -l <"$OUT/metas.jsonl")
# Events found on the way (from the ego motion alone until ppdtrack exists):
# one line per recognised event.
grep -o '"events":\[[^]]*\]' "$OUT/metas.jsonl" | grep -o '"type":"[^"]*"' | sed 's/"type":/  recognised /' || true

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
echo "  metas:        $OUT/metas.jsonl   (ego motion per frame, from ppdodometry)"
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
