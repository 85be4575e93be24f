#!/usr/bin/env bash
# ppd's one entry point on a Debian 12 machine: install what the project needs,
# build it with meson, and run the main job or the test suite.
#
#   scripts/dev.sh main    the main job end to end (see README.md)
#   scripts/dev.sh test    the whole test suite: a -Werror build, then an
#                          AddressSanitizer + UBSan build, each running every test
#   scripts/dev.sh setup   install the packages and build, nothing else
#   scripts/dev.sh deps    install the packages only
#
# Idempotent: packages already installed and builds already configured are
# reused, so a second run costs seconds.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"

# Debian 12 packages. Build tools and libraries first, then what runs.
PACKAGES=(
  meson ninja-build pkg-config g++ git
  libglib2.0-dev libjson-glib-dev libsqlite3-dev libsoup-3.0-dev
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev libgstreamer-plugins-bad1.0-dev
  libopencv-dev libopencv-contrib-dev libeigen3-dev libmosquitto-dev
  libgtest-dev libgmock-dev
  gobject-introspection libgirepository1.0-dev gir1.2-gstreamer-1.0
  gir1.2-gst-plugins-base-1.0 gir1.2-json-1.0 python3-gi python3-gst-1.0
  gstreamer1.0-tools gstreamer1.0-plugins-base gstreamer1.0-plugins-good
  gstreamer1.0-plugins-bad gstreamer1.0-libav gir1.2-gst-rtsp-server-1.0
  mosquitto mosquitto-clients postgresql libpq-dev
  chromium nodejs
)
# Wanted as commands, from Debian's package only when no other install has
# them (a Node.js build that bundles npm conflicts with Debian's npm).
COMMANDS=(npm)

log() { printf '\033[1m[ppd]\033[0m %s\n' "$*" >&2; }

install_deps() {
  local missing=() p
  for p in "${PACKAGES[@]}"; do
    # A package another one provides (nodejs from elsewhere) counts as there.
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' ||
      { [ "$p" = nodejs ] && command -v node >/dev/null; } ||
      missing+=("$p")
  done
  for p in "${COMMANDS[@]}"; do
    command -v "$p" >/dev/null || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  log "installing ${#missing[@]} Debian packages: ${missing[*]}"
  local sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update -q
  # With recommends, as the set the project was developed and tested against.
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -q "${missing[@]}"
}

# build DIR [meson options...]: configure once, then compile.
build() {
  local dir=$1
  shift
  if [ -f "$dir/build.ninja" ]; then
    meson configure "$dir" "$@" >/dev/null
  else
    meson setup "$dir" "$@"
  fi
  # The introspection scanner runs a program linked with the sanitizers; its
  # own exit-time leak report is not ours to act on.
  ASAN_OPTIONS=detect_leaks=0 meson compile -C "$dir"
}

run_tests() {
  local dir=$1
  shift
  log "running the test suite in $dir"
  meson test -C "$dir" --print-errorlogs --num-processes "$(nproc)" "$@"
}

case "${1:-}" in
  deps)
    install_deps
    ;;
  setup)
    install_deps
    build build
    ;;
  main)
    install_deps
    build build
    exec "$ROOT/pipelines/main-job.sh" "${@:2}"
    ;;
  test)
    install_deps
    build build -Dwerror=true
    run_tests build
    build build-asan -Dwerror=true -Db_sanitize=address,undefined -Db_lundef=false
    # Instrumented code runs several times slower: the tests' time limits
    # guard against hangs, so they stretch with it.
    run_tests build-asan --timeout-multiplier 3
    log "all tests passed in both builds"
    ;;
  *)
    sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
    ;;
esac
