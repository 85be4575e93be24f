#!/usr/bin/env bash
# Runs ppdodometry over a KITTI odometry sequence and writes KITTI-format poses.
#
#   pipelines/kitti-odometry.sh SEQ_DIR [POSES_OUT] [CAMERA_HEIGHT]
#
# SEQ_DIR holds calib.txt and image_0/NNNNNN.png (10 Hz). The poses are the
# element's planar ego motion (x, z, yaw, pitch) as 3x4 camera poses; score
# them with build/tools/ppd-eval-odometry TRUTH POSES_OUT.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SEQ=${1:?usage: kitti-odometry.sh SEQ_DIR [POSES_OUT] [CAMERA_HEIGHT]}
OUT=${2:-poses.txt}
HEIGHT=${3:-1.65}
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
export GST_PLUGIN_PATH="$BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"

first=$(ls "$SEQ/image_0" | sort | head -n 1)
last=$(ls "$SEQ/image_0" | sort | tail -n 1)
metas=$(mktemp)
trap 'rm -f "$metas"' EXIT

gst-launch-1.0 -q \
  multifilesrc location="$SEQ/image_0/%06d.png" index="$((10#${first%.png}))" \
    stop-index="$((10#${last%.png}))" caps=image/png,framerate=10/1 \
  ! pngdec ! ppdodometry calibration="$SEQ/calib.txt" camera-height="$HEIGHT" \
  ! ppdmetadump location="$metas" ! fakesink

# Ego pose (x, y, z; attitude R = Ry(yaw) Rx(-pitch) Rz(roll)) -> camera pose in
# the first camera's coordinates (x right, y down, z forward).
/usr/bin/python3 - "$metas" "$OUT" <<'PY'
import json, math, sys

def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

with open(sys.argv[2], "w") as out:
    for line in open(sys.argv[1]):
        e = json.loads(line)["ego_motion"]
        cy, sy = math.cos(e["yaw"]), math.sin(e["yaw"])
        cp, sp = math.cos(e["pitch"]), math.sin(e["pitch"])
        cr, sr = math.cos(e.get("roll", 0.0)), math.sin(e.get("roll", 0.0))
        r = mul(mul([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]], [[1, 0, 0], [0, cp, sp], [0, -sp, cp]]),
                [[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]])
        t = [e["x"], e.get("y", 0.0), e["z"]]
        out.write(" ".join("%.9e" % v for v in
                           [r[0][0], r[0][1], r[0][2], t[0], r[1][0], r[1][1], r[1][2], t[1],
                            r[2][0], r[2][1], r[2][2], t[2]]) + "\n")
PY
echo "poses: $OUT ($(wc -l <"$OUT") frames)"
