# shellcheck shell=bash
# The rendered drive as the evaluation scripts feed it to the chain
# (sourced by tools/eval-events-sim.sh and tools/eval-track-sim.sh).
#
#   sim_drive GROUND_TRUTH SCENARIOS SEED WIDTH HEIGHT TEXTURES
#
# sets SIM_DRIVE to the gst-launch words of a source of raw video and
# leaves the drive's ground truth (and its poses) at GROUND_TRUTH.
#
# With VIDEOS set (a folder), the drive is rendered once into an H.264 file
# there, as a dashcam writes it (8 Mbit/s, a keyframe a second, as
# bench/pipeline.sh's drive), drive-SEED-WxH-SCENARIOS.mp4 with its ground
# truth beside it, kept for the next run; the chain then reads the file as
# fast as it goes. Without it the renderer feeds the chain, at 12-25 frames
# a second at 1280x720, slower than the chain: ppddetect interval=0 then
# detects on every frame, and the score says nothing of the rate the
# detector keeps on a file or a camera.
sim_drive() {
  local truth=$1 scenarios=$2 seed=$3 w=$4 h=$5 textures=$6
  local render=(ppdsimsrc scenario="$scenarios" seed="$seed" texture-folder="$textures")
  local caps="video/x-raw,width=$w,height=$h"
  if [ -z "${VIDEOS:-}" ]; then
    SIM_DRIVE=("${render[@]}" ground-truth="$truth" ! "$caps")
    return
  fi
  mkdir -p "$VIDEOS"
  local video
  video=$VIDEOS/drive-$seed-${w}x$h-$(echo "$scenarios" | md5sum | cut -c1-8).mp4
  if [ ! -s "$video" ] || [ ! -s "${video%.mp4}.json" ]; then
    local start=$SECONDS
    gst-launch-1.0 -q "${render[@]}" ground-truth="${video%.mp4}.json" ! "$caps" ! videoconvert \
      ! openh264enc bitrate=8000000 gop-size=30 ! h264parse ! mp4mux ! filesink location="$video.part"
    mv "$video.part" "$video"
    echo "seed $seed: rendered into $video in $((SECONDS - start)) s" >&2
  fi
  cp "${video%.mp4}.json" "$truth"
  local poses=${video%.mp4}.poses.txt
  if [ -f "$poses" ]; then cp "$poses" "${truth%.json}.poses.txt"; fi
  SIM_DRIVE=(filesrc location="$video" ! decodebin)
}
