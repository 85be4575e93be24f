#!/usr/bin/env bash
# Odometry benchmark: the paper's planar 3-point RANSAC against OpenCV's
# general 5-point RANSAC (findEssentialMat + recoverPose), with the same
# features, matching and scale step, side by side in one run on one core.
# Prints per-frame cost and the KITTI errors of each.
#
#   tools/bench-odometry.sh [SHARED_DATA_DIR]   (default ../shared/data)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
DATA=${1:-$ROOT/../shared/data}/kitti-odometry
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
[ -d "$DATA/00" ] || { echo "no KITTI data in $DATA" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# name | ppd-kitti-vo options
configs=(
  "planar3 + 5-point on inliers (default)|--rejection planar3 --refine 5point"
  "planar3 + 8-point (the paper)|--rejection planar3 --refine 8point"
  "planar3 + planar refine|--rejection planar3 --refine planar"
  "5-point RANSAC (OpenCV baseline)|--rejection 5point"
)

err() {  # poses truth length -> "trans% rot"
  "$BUILD/tools/ppd-eval-odometry" "$2" "$1" --lengths "$3" 2>/dev/null |
    awk -v L="$3" '$1 == L { printf "%5.2f %% %6.4f", $2, $3 }'
}

printf "%-40s %10s %10s   %-22s %-22s %-14s\n" "configuration" "ms 00" "ms 06" "00 @50 m" "00 @100 m" "06 @25 m"
declare -A median
for c in "${configs[@]}"; do
  name=${c%%|*}
  opts=${c#*|}
  # shellcheck disable=SC2086
  m00=$("$BUILD/tools/ppd-kitti-vo" "$DATA/00" --out "$tmp/00.txt" $opts | sed -n 's/.*median \([0-9.]*\) ms.*/\1/p')
  # shellcheck disable=SC2086
  m06=$("$BUILD/tools/ppd-kitti-vo" "$DATA/06" --out "$tmp/06.txt" $opts | sed -n 's/.*median \([0-9.]*\) ms.*/\1/p')
  median[$name]=$m00
  printf "%-40s %10s %10s   %-22s %-22s %-14s\n" "$name" "$m00" "$m06" \
    "$(err "$tmp/00.txt" "$DATA/poses/00.txt" 50)" "$(err "$tmp/00.txt" "$DATA/poses/00.txt" 100)" \
    "$(err "$tmp/06.txt" "$DATA/poses/06.txt" 25 | awk '{ print $1 " %" }')"
done
echo
echo "errors: translation % and rotation deg/m (KITTI devkit metric)."
echo "reference on these frames: VISO2-M 33 ms median; 16.8 % / 0.14 @50 m, 15.8 % / 0.13 @100 m, 28.5 % @25 m (06)."
base="5-point RANSAC (OpenCV baseline)"
ours="planar3 + 5-point on inliers (default)"
awk -v a="${median[$base]}" -v b="${median[$ours]}" 'BEGIN { printf "5-point baseline / default, per-frame cost on 00: %.2fx\n", a / b }'
