# Sourced by file.sh, rtsp.sh, v4l2.sh and kitti.sh: finds the build, picks
# the detector, runs ppd-record into OUT/diary.db with clips in OUT/clips,
# then lists the diary.
#
#   record_into OUT SOURCE [PPD-RECORD OPTIONS...]
#
#   env: PPD_BUILD_DIR (build), PPD_DETECTOR (dnn | hog; default dnn when
#        the YOLOX model is in ../shared/data), PPD_SHARED_DATA
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${PPD_BUILD_DIR:-$ROOT/build}
export GST_PLUGIN_PATH="$BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"

record_into() {
  local out=$1 source=$2
  shift 2
  if [ ! -x "$BUILD/tools/ppd-record" ]; then
    echo "no $BUILD/tools/ppd-record: build first (scripts/dev.sh setup), or set PPD_BUILD_DIR" >&2
    return 1
  fi
  # shellcheck source=pipelines/detectors.sh
  source "$ROOT/pipelines/detectors.sh"
  local yolox=$PPD_YOLOX_MODEL
  local detector=${PPD_DETECTOR:-$([ -f "$yolox" ] && echo dnn || echo hog)}
  local detect=(--detector "$detector")
  # ppd-record runs it on a thread of its own and starts tracks from 0.3.
  [ "$detector" = dnn ] && detect+=(--model "$yolox" --model-input-size "$PPD_YOLOX_INPUT_SIZE"
                                    --detect-threads "$PPD_YOLOX_THREADS")
  mkdir -p "$out"
  # The caller's options come after these defaults: ppd-record takes the
  # last of a repeated option, so they win.
  "$BUILD/tools/ppd-record" --diary "$out/diary.db" --clips "$out/clips" "${detect[@]}" "$@" "$source"
  echo "the diary (ppd-diary list $out/diary.db):"
  "$BUILD/tools/ppd-diary" list "$out/diary.db" | sed 's/^/  /'
}
