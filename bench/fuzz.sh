#!/usr/bin/env bash
# The fuzzers of issue 10 (docs/fuzzing.md): builds fuzz/ with clang and
# libFuzzer + ASan + UBSan in build-fuzz, runs each target for FUZZ_SECONDS,
# one after the other, and prints per target the seconds, executions,
# executions per second, coverage (libFuzzer's cov and ft), corpus size and
# crashes found. Exits non-zero when any target found a crash, a leak, a
# timeout or an out-of-memory input (kept in build-fuzz/artifacts/<target>/).
#
#   bench/fuzz.sh [TARGET...]       (default: every target)
#
# FUZZ_SECONDS (600) per target; FUZZ_NICE (10) the niceness to run at.
# The working corpus of each target is build-fuzz/fuzz-corpus/<target>/,
# kept between runs; fuzz/corpus/<target>/ seeds it and is never written.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${PPD_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
SECONDS_PER_TARGET=${FUZZ_SECONDS:-600}
NICE=${FUZZ_NICE:-10}
ALL_TARGETS=(json scenario event-model calibration meta-json serve-api)
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=("${ALL_TARGETS[@]}")

log() { printf '\033[1m[fuzz]\033[0m %s\n' "$*" >&2; }

dict_of() {
  case "$1" in
    json | scenario | event-model | meta-json) echo "$ROOT/fuzz/json.dict" ;;
    calibration) echo "$ROOT/fuzz/calibration.dict" ;;
    serve-api) echo "$ROOT/fuzz/serve-api.dict" ;;
  esac
}

if ! command -v clang++ >/dev/null; then
  log "installing clang"
  sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -q clang
fi

if [ ! -f "$BUILD/build.ninja" ]; then
  CC=clang CXX=clang++ meson setup "$BUILD" "$ROOT" -Dfuzzing=true \
    -Db_sanitize=address,undefined -Db_lundef=false -Dintrospection=disabled
fi
ASAN_OPTIONS=detect_leaks=0 nice -n "$NICE" meson compile -C "$BUILD" -j2 "${TARGETS[@]/#/fuzz-}"

mkdir -p "$BUILD/tmp"
export TMPDIR=$BUILD/tmp
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$ROOT/tests/lsan.supp:print_suppressions=0
export G_DEBUG=fatal-criticals
export GST_REGISTRY=$BUILD/tmp/registry.bin

rows=()
failed=0
for t in "${TARGETS[@]}"; do
  exe=$BUILD/fuzz/fuzz-$t
  work=$BUILD/fuzz-corpus/$t
  artifacts=$BUILD/artifacts/$t
  logf=$BUILD/fuzz-$t.log
  mkdir -p "$work" "$artifacts"
  before=$(find "$artifacts" -type f | wc -l)
  log "fuzzing $t for $SECONDS_PER_TARGET s (log: $logf)"
  start=$(date +%s.%N)
  rc=0
  nice -n "$NICE" "$exe" "$work" "$ROOT/fuzz/corpus/$t" \
    -dict="$(dict_of "$t")" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$artifacts/" >"$logf" 2>&1 || rc=$?
  end=$(date +%s.%N)
  secs=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.0f", b - a }')
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$logf" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$logf" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$logf" | tail -1 | cut -d' ' -f2)
  ft=$(grep -o 'ft: [0-9]*' "$logf" | tail -1 | cut -d' ' -f2)
  files=$(find "$work" -type f | wc -l)
  kb=$(find "$work" -type f -printf '%s\n' | awk '{ s += $1 } END { printf "%.0f", s / 1024 }')
  crashes=$(($(find "$artifacts" -type f | wc -l) - before))
  # A crash stops libFuzzer before its final stats: count the inputs run.
  [ -n "$execs" ] || execs=$(grep -o '^#[0-9]*' "$logf" | tail -1 | tr -d '#')
  if [ "$rc" -ne 0 ] || [ "$crashes" -gt 0 ]; then
    failed=1
    [ "$crashes" -gt 0 ] || crashes="exit $rc"
    log "$t: finding, see $logf and $artifacts/"
    grep -m3 -E 'ERROR: |runtime error|invariant failed|SUMMARY' "$logf" >&2 || true
  fi
  rows+=("$(printf '%-12s %8s %12s %10s %6s %7s %8s %8s %8s' "$t" "$secs" "${execs:-?}" "${rate:-?}" \
    "${cov:-?}" "${ft:-?}" "$files" "${kb}K" "$crashes")")
done

printf '\n%-12s %8s %12s %10s %6s %7s %8s %8s %8s\n' target seconds execs execs/s cov ft corpus bytes crashes
printf '%s\n' "${rows[@]}"
exit $failed
