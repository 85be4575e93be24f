#!/usr/bin/env bash
# The soak (issue 10, point 4): a long generated drive through the default
# pipeline, as fast as the machine goes, with the process's memory sampled
# along the way, the events scored against the drive's ground truth, and a
# 1-minute drive through the same pipeline under valgrind (docs/soak.md).
#
#   bench/soak.sh [BUILD_DIR]     the stages in STAGES, then the report
#   bench/soak.sh report OUT      the figures of the run in OUT (finished, or
#                                 still going: what has been sampled so far)
#
# env: SOAK_MINUTES (120) length of the drive; SIZE (640x360) and FPS (30) of
#      the frames; SEED (301: a seed no model was taught on) of the chapter
#      order and of every chapter; OUT (a temporary folder); SAMPLE_S (10);
#      STAGES ("render soak valgrind"); VALGRIND_MINUTES (1) of chapters and
#      VALGRIND_FRAMES (720) of them run, VALGRIND_SIZE (320x180) and
#      VALGRIND_FPS (10) of the valgrind drive (memcheck runs the chain some
#      50x slower: 720 frames are 8.5 min on a quiet 2-core machine, about
#      half an hour on a loaded one). 720 frames, not a minute's 600: the
#      drive's first event, a sudden acceleration at 60.7-65.0 s, is then
#      recognised and its clip written, so the event and clip paths run
#      under memcheck too;
#      SEGMENT_MINUTES (20).
#
# The drive: rounds of the library's event scenarios (those ppd-eval-events
# scores) in an order shuffled per round by SEED, each followed by one of
# the event-free scenarios in turn (cruise, normal-stop, oncoming-pass,
# pedestrian-crossing, turn-left), until SOAK_MINUTES are filled; rendered
# by ppdsimsrc (is-live=false) in the same process, straight into ppd-record's
# chain:
#
#   ppdsimsrc ! queue ! videoconvert ! I420 ! ppdodometry ! queue(1)
#     ! ppddetect (hog) ! queue(1) ! ppdtrack ! ppdevents ! ppdmetadump
#     ! ppddiarysink location=OUT/diary.db clip-folder=OUT/clips
#
# ppdmetadump is the one element ppd-record does not have: its records are
# what the scorer reads (and what the sampler reads the media time from).
# The render's cost is reported apart: a render-only run of the drive's first
# minute, and the CPU time of the source's thread in the soak itself.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

report_only=0
if [ "${1:-}" = report ]; then
  report_only=1
  OUT=${2:?usage: bench/soak.sh report OUT}
  BUILD=$(cat "$OUT/build-dir" 2>/dev/null || echo "$ROOT/build")
else
  BUILD=$(cd "${1:-$ROOT/build}" && pwd)
  OUT=${OUT:-$(mktemp -d)}
fi
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

MINUTES=${SOAK_MINUTES:-120}
SIZE=${SIZE:-640x360}
FPS=${FPS:-30}
SEED=${SEED:-301}
SAMPLE_S=${SAMPLE_S:-10}
STAGES=${STAGES:-render soak valgrind}
VG_MINUTES=${VALGRIND_MINUTES:-1}
VG_FRAMES=${VALGRIND_FRAMES:-720}
VG_SIZE=${VALGRIND_SIZE:-320x180}
VG_FPS=${VALGRIND_FPS:-10}
SEGMENT_MINUTES=${SEGMENT_MINUTES:-20}
DATA=${PPD_SHARED_DATA:-$ROOT/../shared/data}
export GST_PLUGIN_PATH=$BUILD/plugins
# A registry of our own: the valgrind run must not scan plugins (nor fork
# the scanner) under valgrind, and the others' builds do not disturb it.
export GST_REGISTRY=$OUT/registry.bin

# The chapters of a drive of at least $1 minutes, comma-separated.
chapters() {
  python3 - "$ROOT/scenarios" "$1" "$SEED" <<'EOF'
import json, os, random, sys
folder, minutes, seed = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
scored = {"long-stopping", "overtake", "overtaken", "sudden-acceleration", "sudden-stop-pedestrian",
          "sudden-stop-vehicle", "cut-in", "tailgating", "near-collision"}
events, fillers, length = [], [], {}
for f in sorted(os.listdir(folder)):
    if not f.endswith(".json"):
        continue
    name = f[:-5]
    d = json.load(open(os.path.join(folder, f)))
    length[name] = float(d.get("duration", 30))
    intended = set(d.get("intended_events", []))
    if intended & scored:
        events.append(name)
    elif not intended:
        fillers.append(name)
fillers.sort(key=lambda n: n != "cruise")  # cruise first
rng = random.Random(seed)
out, total, k = [], 0.0, 0
while total < minutes * 60:
    order = events[:]
    rng.shuffle(order)
    for e in order:
        for name in (e, fillers[k % len(fillers)]):
            out.append(name)
            total += length[name]
        k += 1
        if total >= minutes * 60:
            break
print(",".join(out))
EOF
}

# Runs the chain on a drive: $1 minutes, $2 size, $3 output prefix, then an
# optional command to run gst-launch under (valgrind). Leaves the PID in
# $3.pid; the caller waits.
launch() {
  local minutes=$1 size=$2 prefix=$3
  shift 3
  local w=${size%x*} h=${size#*x}
  mkdir -p "$prefix.clips"
  rm -f "$prefix.db" "$prefix.db-wal" "$prefix.db-shm" "$prefix.metas.jsonl"
  "$@" gst-launch-1.0 -q \
    ppdsimsrc name=sim scenario="$(chapters "$minutes")" seed="$SEED" ${NUM_BUFFERS:+num-buffers=$NUM_BUFFERS} \
      ground-truth="$prefix.truth.json" texture-folder="$OUT/split/vehicles-held-out.txt" \
    ! "video/x-raw,width=$w,height=$h,framerate=$FPS/1" \
    ! queue name=entry ! videoconvert ! video/x-raw,format=I420 ! ppdodometry \
    ! queue name=analysis max-size-buffers=1 max-size-bytes=0 max-size-time=0 \
    ! ppddetect ! queue name=tracking max-size-buffers=1 max-size-bytes=0 max-size-time=0 \
    ! ppdtrack ! ppdevents ! ppdmetadump location="$prefix.metas.jsonl" \
    ! ppddiarysink location="$prefix.db" clip-folder="$prefix.clips" \
    >"$prefix.log" 2>&1 &
  echo $! >"$prefix.pid"
}

# CPU ticks (user + system) of each thread of process $1, by thread name.
threads() {
  local t
  for t in /proc/"$1"/task/*; do
    printf '%s\t%s\n' "$(cat "$t/comm" 2>/dev/null)" \
      "$(sed 's/^.*) //' "$t/stat" 2>/dev/null | awk '{print $12 + $13}')"
  done 2>/dev/null | sort
}

# Samples process $1 every SAMPLE_S s until it ends: wall s, media s (the
# last record's pts), VmRSS kB, CPU ticks, load average (1 min), and the
# resident memory's anonymous and file-backed parts (RssAnon, RssFile kB).
sample() {
  local pid=$1 prefix=$2 t0 now pts rss cpu anon file
  t0=$(date +%s.%N)
  printf 'wall_s\tmedia_s\trss_kb\tcpu_ticks\tload1\trss_anon_kb\trss_file_kb\n' >"$prefix.samples.tsv"
  while kill -0 "$pid" 2>/dev/null; do
    rss=$(awk '/^VmRSS/{print $2}' "/proc/$pid/status" 2>/dev/null || true)
    anon=$(awk '/^RssAnon/{print $2}' "/proc/$pid/status" 2>/dev/null || true)
    file=$(awk '/^RssFile/{print $2}' "/proc/$pid/status" 2>/dev/null || true)
    cpu=$(sed 's/^.*) //' "/proc/$pid/stat" 2>/dev/null | awk '{print $12 + $13}' || true)
    pts=$(tail -c 65536 "$prefix.metas.jsonl" 2>/dev/null | grep -o '"pts":[0-9]*' | tail -n 1 | cut -d: -f2 || true)
    now=$(date +%s.%N)
    if [ -n "$rss" ]; then
      printf '%.1f\t%.2f\t%s\t%s\t%s\t%s\t%s\n' "$(echo "$now - $t0" | bc)" "$(echo "${pts:-0} / 1000000000" | bc -l)" \
        "$rss" "$cpu" "$(cut -d' ' -f1 /proc/loadavg)" "${anon:-0}" "${file:-0}" >>"$prefix.samples.tsv"
      threads "$pid" >"$prefix.threads.tmp" && [ -s "$prefix.threads.tmp" ] && mv "$prefix.threads.tmp" "$prefix.threads.tsv"
    fi
    sleep "$SAMPLE_S" &
    wait $! || true
  done
}

setup() {
  echo "$BUILD" >"$OUT/build-dir"
  [ -d "$DATA/crops" ] || { echo "no $DATA/crops: nothing to texture vehicles with" >&2; exit 77; }
  [ -s "$OUT/split/vehicles-held-out.txt" ] ||
    "$BUILD/tools/ppd-train-detector" "$DATA/crops" --write-split "$OUT/split" >/dev/null
  gst-inspect-1.0 ppdsimsrc >/dev/null  # fills the registry, outside valgrind
}

stage_render() {
  # What rendering alone costs: the drive's first minute, to fakesink.
  local w=${SIZE%x*} h=${SIZE#*x} n=$((60 * FPS)) t0 t1
  t0=$(date +%s.%N)
  gst-launch-1.0 -q ppdsimsrc scenario="$(chapters 1)" seed="$SEED" num-buffers=$n \
    texture-folder="$OUT/split/vehicles-held-out.txt" \
    ! "video/x-raw,width=$w,height=$h,framerate=$FPS/1" ! fakesink
  t1=$(date +%s.%N)
  printf 'render_frames=%s\nrender_wall_s=%s\n' "$n" "$(echo "$t1 - $t0" | bc)" >"$OUT/render.env"
}

stage_soak() {
  local prefix=$OUT/soak rc=0
  {
    echo "minutes=$MINUTES"; echo "size=$SIZE"; echo "fps=$FPS"; echo "seed=$SEED"
    echo "start_utc='$(date -u +%FT%TZ)'"; echo "start_s=$(date +%s.%N)"
    echo "uptime_start='$(uptime)'"
  } >"$prefix.env"
  launch "$MINUTES" "$SIZE" "$prefix"
  local pid
  pid=$(cat "$prefix.pid")
  echo "soak: $MINUTES min of $SIZE at $FPS fps, gst-launch PID $pid, samples in $prefix.samples.tsv" >&2
  sample "$pid" "$prefix"
  wait "$pid" || rc=$?
  {
    echo "end_s=$(date +%s.%N)"; echo "end_utc='$(date -u +%FT%TZ)'"; echo "uptime_end='$(uptime)'"; echo "rc=$rc"
  } >>"$prefix.env"
  [ "$rc" = 0 ] || { echo "soak: gst-launch exited $rc (see $prefix.log)" >&2; return 1; }
}

stage_valgrind() {
  local prefix=$OUT/valgrind rc=0 supp=()
  [ -f /usr/share/glib-2.0/valgrind/glib.supp ] && supp+=(--suppressions=/usr/share/glib-2.0/valgrind/glib.supp)
  supp+=(--suppressions="$ROOT/bench/soak.supp")
  echo "valgrind: $VG_FRAMES frames of $VG_SIZE at $VG_FPS fps (log $prefix.memcheck.txt)" >&2
  local t0
  t0=$(date +%s)
  # VALGRIND_FRAMES of the chapters of VG_MINUTES (they fill a little more).
  FPS=$VG_FPS NUM_BUFFERS=$VG_FRAMES G_SLICE=always-malloc G_DEBUG=gc-friendly launch "$VG_MINUTES" "$VG_SIZE" "$prefix" \
    valgrind --tool=memcheck --leak-check=full --errors-for-leak-kinds=definite \
      --show-leak-kinds=definite,indirect --num-callers=40 --error-exitcode=99 \
      --fullpath-after="$ROOT/" \
      --log-file="$prefix.memcheck.txt" "${supp[@]}"
  wait "$(cat "$prefix.pid")" || rc=$?
  printf 'rc=%s\nwall_s=%s\nframes=%s\nsize=%s\nfps=%s\n' "$rc" "$(( $(date +%s) - t0 ))" \
    "$(grep -c '' "$prefix.metas.jsonl" 2>/dev/null || echo 0)" "$VG_SIZE" "$VG_FPS" >"$prefix.env"
}

if [ "$report_only" = 0 ]; then
  setup
  for s in $STAGES; do "stage_$s"; done
fi

# ---- the figures ----
if [ -f "$OUT/soak.env" ]; then
  MINUTES=$(sed -n 's/^minutes=//p' "$OUT/soak.env")
  SEED=$(sed -n 's/^seed=//p' "$OUT/soak.env")
  CHAPTERS=$(chapters "$MINUTES")
fi
export OUT SEGMENT_MINUTES CHAPTERS
python3 - "$BUILD/tools/ppd-eval-events" <<'EOF'
import json, os, re, subprocess, sys
scorer = sys.argv[1]
out = os.environ["OUT"]
seg_min = float(os.environ["SEGMENT_MINUTES"])

def env(path):
    d = {}
    if os.path.exists(path):
        for line in open(path):
            if "=" in line:
                k, v = line.rstrip("\n").split("=", 1)
                d[k] = v.strip("'")
    return d

r = env(os.path.join(out, "render.env"))
if r:
    f, w = int(r["render_frames"]), float(r["render_wall_s"])
    print(f"render only (ppdsimsrc ! fakesink, the drive's first minute): {f} frames in {w:.1f} s, {f / w:.1f} fps")

p = os.path.join(out, "soak")
s = env(p + ".env")
rows = []
if os.path.exists(p + ".samples.tsv"):
    for line in list(open(p + ".samples.tsv"))[1:]:
        a = line.split()
        if len(a) >= 5:
            anon = int(a[5]) if len(a) >= 7 else None
            rows.append((float(a[0]), float(a[1]), int(a[2]), int(a[3]), a[4], anon))
if s:
    fps = float(s["fps"])
    print(f"soak: {s['minutes']} min drive, {s['size']} at {s['fps']} fps, seed {s['seed']}, started {s['start_utc']}")
    print(f"  load at start: {s['uptime_start'].split('load average:')[-1].strip()}")
    done = "end_s" in s
    if done:
        print(f"  load at end:   {s['uptime_end'].split('load average:')[-1].strip()}  (exit status {s['rc']})")
    frames = sum(1 for l in open(p + ".metas.jsonl") if l.endswith("\n")) if os.path.exists(p + ".metas.jsonl") else 0
    wall = float(s["end_s"]) - float(s["start_s"]) if done else (rows[-1][0] if rows else 0)
    media = frames / fps
    state = "" if done else " (STILL RUNNING: figures so far)"
    if wall > 0:
        print(f"  wall {wall:.0f} s, {frames} frames = {media:.0f} s of drive, {frames / wall:.1f} fps, "
              f"real-time factor {media / wall:.2f}{state}")
    if rows:
        ticks = os.sysconf("SC_CLK_TCK")
        print(f"  CPU time {rows[-1][3] / ticks:.0f} s over {rows[-1][0]:.0f} s sampled "
              f"({rows[-1][3] / ticks / max(rows[-1][0], 1):.2f} cores)")
    if os.path.exists(p + ".threads.tsv"):
        ticks = os.sysconf("SC_CLK_TCK")
        th = {}
        for line in open(p + ".threads.tsv"):
            a = line.rstrip("\n").split("\t")
            if len(a) == 2 and a[1]:
                th[a[0]] = th.get(a[0], 0) + int(a[1])
        total = sum(th.values()) or 1
        print("  CPU by thread (at the last sample): " + ", ".join(
            f"{n} {v / ticks:.0f} s ({100 * v / total:.0f} %)" for n, v in sorted(th.items(), key=lambda x: -x[1]) if v))
        if "sim:src" in th:
            rest = total - th["sim:src"]
            print(f"  the chain without the render: {rest / ticks:.0f} s CPU of {total / ticks:.0f} s")
    if rows:
        at5 = next((x for x in rows if x[1] >= 300), None)
        last = rows[-1]
        mx = max(rows, key=lambda x: x[2])
        first = next((x for x in rows if x[1] > 0), rows[0])  # the earliest ones may predate the exec
        print(f"  RSS: at the first frame sampled (drive {first[1]:.0f} s) {first[2] / 1024:.1f} MB; "
              f"max {mx[2] / 1024:.1f} MB (at drive {mx[1] / 60:.1f} min)")
        if at5:
            print(f"  RSS at drive minute 5 ({at5[1] / 60:.2f}): {at5[2] / 1024:.1f} MB; at the last sample "
                  f"(drive {last[1] / 60:.2f} min): {last[2] / 1024:.1f} MB; growth {(last[2] - at5[2]) / 1024:+.1f} MB "
                  f"(target < 20 MB)")
            after = [x for x in rows if x[1] >= 300]
            print(f"  RSS from minute 5 on: min {min(x[2] for x in after) / 1024:.1f} MB, "
                  f"max {max(x[2] for x in after) / 1024:.1f} MB")
            if at5[5] is not None and last[5] is not None:
                print(f"  of which anonymous (heap, not the libraries' pages): {at5[5] / 1024:.1f} -> "
                      f"{last[5] / 1024:.1f} MB ({(last[5] - at5[5]) / 1024:+.1f} MB)")
        print("  drive min   wall s    RSS MB   load")
        nxt = 0.0
        for x in rows:
            if x[1] > 0 and x[1] >= nxt * 60:
                print(f"  {x[1] / 60:8.1f} {x[0]:8.0f} {x[2] / 1024:9.1f}   {x[4]}")
                nxt = (int(x[1] / 600) + 1) * 10
        if last[1] < nxt * 60 and last is not rows[0]:
            print(f"  {last[1] / 60:8.1f} {last[0]:8.0f} {last[2] / 1024:9.1f}   {last[4]}  (last sample)")

    truth = p + ".truth.json"
    sd = os.path.join(out, "score")
    os.makedirs(sd, exist_ok=True)
    labels, drive_s = None, frames / fps
    if done and os.path.exists(truth):
        labels = json.load(open(truth)).get("events", [])
    elif frames > 0:
        # Still running: the ground truth is written at the end. The labels
        # come from the simulation alone (not from the pictures), so a
        # 16x16 render of the frames processed so far gives the same ones;
        # scored up to the last chapter boundary 5 s before the last frame
        # processed (no label spans a boundary; events are reported within
        # about 2 s of their end).
        lt = os.path.join(sd, "partial.truth.json")
        subprocess.run(["gst-launch-1.0", "-q", "ppdsimsrc", "scenario=" + os.environ["CHAPTERS"], "seed=" + s["seed"],
                        f"num-buffers={frames}", "ground-truth=" + lt, "!",
                        f"video/x-raw,width=16,height=16,framerate={s['fps']}/1", "!", "fakesink"], check=True)
        g = json.load(open(lt))
        bounds = [f["t"] for a, f in zip(g["frames"], g["frames"][1:]) if f["chapter"] != a["chapter"]]
        drive_s = max([0.0] + [b for b in bounds if b <= frames / fps - 5])
        labels = [l for l in g["events"] if l["start"] < drive_s]
        print(f"  (still running: events scored up to drive minute {drive_s / 60:.1f}, labels from a 16x16 render)")
    if labels is not None and os.path.exists(p + ".metas.jsonl"):
        found = {}
        for line in open(p + ".metas.jsonl"):
            if '"events":[{' not in line or not line.endswith("\n"):
                continue
            for e in json.loads(line).get("events", []):
                if e["start_stream_time"] * 1e-9 < drive_s:
                    found[e["id"]] = e  # the last report of each event, as the scorer takes it
        nseg = max(1, int(-(-drive_s // (seg_min * 60))))
        def score(name, lo, hi):
            g = os.path.join(sd, name + ".truth.json")
            m = os.path.join(sd, name + ".metas.jsonl")
            json.dump({"events": [l for l in labels if lo <= l["start"] < hi]}, open(g, "w"))
            with open(m, "w") as f:
                for e in found.values():
                    if lo <= e["start_stream_time"] * 1e-9 < hi:
                        f.write(json.dumps({"events": [e]}) + "\n")
            return subprocess.run([scorer, "--score", g, m], capture_output=True, text=True, check=True).stdout
        whole = score("whole", -1e9, 1e9)
        print(f"events, the whole drive (ppd-eval-events --score, IoU 0.5, one to one; {len(labels)} labels of any type):")
        print("  " + whole.rstrip().replace("\n", "\n  "))
        print(f"per {seg_min:.0f}-minute segment (a label or a detection counted in the segment where it starts):")
        print("  segment          labels  found  right      P      R     F1")
        for k in range(nseg):
            lo, hi = k * seg_min * 60, (k + 1) * seg_min * 60
            t = [l for l in score(f"seg{k + 1}", lo, hi).splitlines() if l.startswith("total")][0].split()
            print(f"  {lo / 60:5.0f}-{min(hi, drive_s) / 60:5.1f} min  {t[1]:>6} {t[2]:>6} {t[3]:>6} {t[4]:>6} {t[5]:>6} {t[6]:>6}")

v = env(os.path.join(out, "valgrind.env"))
mc = os.path.join(out, "valgrind.memcheck.txt")
if v and os.path.exists(mc):
    text = open(mc).read()
    what = f"{v['frames']} frames of {v['size']} at {v['fps']} fps" if "frames" in v else "the valgrind drive"
    print(f"valgrind (memcheck, {what}; exit status {v['rc']}, {v['wall_s']} s):")
    for key in ("definitely lost", "indirectly lost", "possibly lost", "still reachable", "suppressed"):
        m = re.findall(r"==\d+==\s+" + key + r": ([\d,]+) bytes in ([\d,]+) blocks", text)
        if m:
            print(f"  {key}: {m[-1][0]} bytes in {m[-1][1]} blocks")
    m = re.findall(r"ERROR SUMMARY: (\d+) errors from (\d+) contexts", text)
    if m:
        print(f"  errors: {m[-1][0]} from {m[-1][1]} contexts")
    ours = 0
    for block in re.split(r"\n==\d+== \n", text):
        # With --fullpath-after the project's sources are named from the
        # repository's root (lib/..., plugins/..., or build/../plugins/...
        # as the build compiles them from the build folder).
        if re.search(r"libgstppd|\((build[^/]*/\.\./)?(lib|plugins|metadata|tools)/[^)]*:\d+\)", block) and \
           re.search(r"Invalid|uninitialised|definitely lost|indirectly lost|Mismatched|overlap", block):
            ours += 1
    print(f"  reports with a frame in our code (libppd, libgstppd, libgstppdmeta): {ours}")
EOF
