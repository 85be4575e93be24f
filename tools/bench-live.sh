#!/usr/bin/env bash
# Live-source benchmark (issue 9): a simulated camera (ppdsimsrc is-live=true,
# 30 fps) delivering frames faster than the whole chain processes them,
# recorded by ppd-record through its V4L2 path (the camera stands in for
# v4l2src: PPD_RECORD_V4L2_SOURCE) with the live leaky queue, for DURATION
# seconds. Prints the latency from capture to the diary sink (ppd-record's
# once-a-second samples: max and 95th percentile), the frames processed and
# dropped, and the speeds in the diary against the simulator's ground truth.
#
#   tools/bench-live.sh [DURATION_S (300)] [WIDTHxHEIGHT (640x360)] [DETECTOR (dnn)] [OUTDIR]
#
# PPD_SIM_PROPS adds properties to the camera (drop-late=false: a camera that
# delivers every frame late when the machine is busy, as the simulator did
# before it dropped frames as cameras do).
#
# DETECTOR dnn takes YOLOX-nano (PPD_MODEL, default
# ../shared/data/models/yolox-nano/yolox_nano.onnx) as the pipelines run it,
# on a thread of its own at 320x320; on every frame (before issue 26) the
# chain managed a few frames a second on a 2-core machine while the camera
# rendered 30, and dropped most, as on a real camera. (At 1280x720 the
# simulator itself cannot render 30 frames a second there: its own lag
# would count as latency.)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
DURATION=${1:-300}
SIZE=${2:-640x360}
DETECTOR=${3:-dnn}
# shellcheck source=pipelines/detectors.sh
source "$ROOT/pipelines/detectors.sh"
model_args=()
# As the pipelines run YOLOX (pipelines/detectors.sh).
[ "$DETECTOR" = dnn ] && model_args=(--model "$PPD_YOLOX_MODEL" --model-input-size "$PPD_YOLOX_INPUT_SIZE"
                                     --detect-threads "$PPD_YOLOX_THREADS")
OUT=${4:-$(mktemp -d)}
W=${SIZE%x*}
H=${SIZE#*x}
mkdir -p "$OUT"
rm -f "$OUT"/diary.db*
export GST_PLUGIN_PATH=$BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}
# The simulator's camera: 60 degrees, 1.4 m.
FX=$(awk -v w="$W" 'BEGIN { printf "%.4f", (w / 2) / (sin(3.14159265358979 / 6) / cos(3.14159265358979 / 6)) }')

export PPD_RECORD_V4L2_SOURCE="ppdsimsrc scenario=drive drive-duration=$((DURATION + 30)) seed=11 is-live=true ${PPD_SIM_PROPS:-} \
ground-truth=$OUT/drive.json ! capsfilter caps=video/x-raw,width=$W,height=$H,framerate=30/1"
"$BUILD/tools/ppd-record" --diary "$OUT/diary.db" --no-clips --fx "$FX" --fy "$FX" --camera-height 1.4 \
  --detector "$DETECTOR" "${model_args[@]}" /dev/ppd-bench-camera > "$OUT/record.log" 2>&1 &
pid=$!
sleep "$DURATION"
kill -INT "$pid"
wait "$pid" || { echo "ppd-record failed:" >&2; tail -20 "$OUT/record.log" >&2; exit 1; }

echo "live source ${W}x${H} at 30 fps, detector $DETECTOR, $DURATION s (output in $OUT)"
# Progress lines: "frames N  F fps  stream ...  dropped D  latency L s"
awk '/^frames / {
       for (i = 1; i <= NF; i++) { if ($i == "latency") lat[n++] = $(i + 1); if ($i == "dropped") d = $(i + 1); if ($i == "fps") f = $(i - 1) }
       frames = $2
     }
     END {
       if (n == 0) { print "no latency samples"; exit 1 }
       # sort the samples
       for (i = 0; i < n; i++) for (j = i + 1; j < n; j++) if (lat[j] < lat[i]) { t = lat[i]; lat[i] = lat[j]; lat[j] = t }
       p95 = lat[int(0.95 * (n - 1))]
       printf "latency capture to diary sink: max %.2f s, p95 %.2f s, median %.2f s over %d samples (1 s apart)\n", lat[n - 1], p95, lat[int((n - 1) / 2)], n
       printf "frames processed %d, dropped %d\n", frames, d
     }' "$OUT/record.log"

# Speeds: the diary's trajectory (running time = the camera's capture time,
# frame = t * 30) against the simulator's per-frame truth, where it moves.
/usr/bin/python3 - "$OUT/diary.db" "$OUT/drive.json" <<'EOF'
import json, math, sqlite3, sys
db = sqlite3.connect("file:%s?mode=ro" % sys.argv[1], uri=True)
frames = json.load(open(sys.argv[2]))["frames"]
rows = db.execute("SELECT t_ms, speed_cms FROM trajectory ORDER BY t_ms").fetchall()
errors = []
for t_ms, speed_cms in rows:
    k = round(t_ms / 1000.0 * 30)
    if 30 <= k < len(frames):
        truth = frames[k]["ego"]["speed"]
        if truth > 2.0:
            errors.append((speed_cms / 100.0 - truth) / truth)
if not errors:
    sys.exit("no trajectory samples while moving")
errors.sort(key=abs)
rms = math.sqrt(sum(e * e for e in errors) / len(errors))
mean = sum(errors) / len(errors)
within = sum(1 for e in errors if abs(e) <= 0.05) / len(errors)
print("speed vs ground truth over %d diary samples while moving: RMS %.1f %%, bias %+.1f %%, "
      "median |error| %.1f %%, %.0f %% of samples within 5 %%" %
      (len(errors), 100 * rms, 100 * mean, 100 * abs(errors[len(errors) // 2]), 100 * within))
d = db.execute("SELECT duration, distance FROM drives ORDER BY id DESC LIMIT 1").fetchone()
last = min(len(frames) - 1, round(rows[-1][0] / 1000.0 * 30))
truth_distance = frames[last]["ego"]["distance"] - frames[0]["ego"]["distance"]
print("distance in the diary %.0f m, ground truth %.0f m (%+.1f %%)" %
      (d[1], truth_distance, 100 * (d[1] - truth_distance) / max(1.0, truth_distance)))
EOF
