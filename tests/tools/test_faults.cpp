// Faults a recording must survive (issue 10, docs/diary.md "Faults"):
// ppd-record killed with SIGKILL mid-drive, the disk filling up during a
// drive, the diary locked by another program, a second pipeline writing the
// same diary at the same time, and files that are not usable diaries. In
// every case: a clear error or warning, no crash, no hang, and what the
// diary held is still there. Each test prints its figures ("[ figure ]").
#include "child_process.hpp"
#include "record_suite.hpp"
#include "test_encoding.hpp"
#include "pipeline.hpp"
#include "ppd/diary/diary.hpp"
#include "test_paths.hpp"

#include <gst/gst.h>
#include <gtest/gtest.h>
#include <ppd/ppdmeta.h>
#include <sqlite3.h>

#include <signal.h>
#include <sys/mount.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

namespace fs = std::filesystem;
namespace diary = ppd::diary;
using namespace ppd::test;

namespace {

constexpr int kStartTimeoutS = 240;

double secondsSince(gint64 t0_us) { return double(g_get_monotonic_time() - t0_us) / G_USEC_PER_SEC; }

std::string fileBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The environment of a child that loads our plugin: under the sanitizers
// their runtimes first (gst-launch-1.0 is not instrumented).
gchar** childEnv() {
  gchar** env = g_get_environ();
  if (const char* preload = g_getenv("PPD_SANITIZER_PRELOAD")) {
    env = g_environ_setenv(env, "LD_PRELOAD", preload, TRUE);
    env = g_environ_setenv(env, "ASAN_OPTIONS", "detect_leaks=0:abort_on_error=1", TRUE);
  }
  return env;
}

std::vector<std::string> recordArgs(const fs::path& db, const fs::path& video, bool realtime) {
  std::vector<std::string> a = {"--diary", db.string(), "--fx", "554.256", "--fy", "554.256", "--camera-height", "1.4",
                                "--detector", "hog", "--detect-interval", "2"};
  if (realtime) a.push_back("--realtime");
  a.push_back(video.string());
  return a;
}


// Every clip the diary names is a whole file that plays to its end, as long
// as the diary says; the number of clips.
int expectClipsPlayable(const diary::Diary& d, const fs::path& folder) {
  int clips = 0;
  for (const diary::Event& e : d.events()) {
    for (const diary::Clip& clip : e.clips) {
      const fs::path p = fs::path(clip.path).is_absolute() ? fs::path(clip.path) : folder / clip.path;
      EXPECT_NE(p.extension(), ".part") << "an unfinished clip is in the diary: " << p;
      if (!fs::exists(p)) {
        ADD_FAILURE() << "the diary names a clip that is not there: " << p;
        continue;
      }
      const DecodedClip dec = decodeClip(p.string());
      EXPECT_TRUE(dec.eos) << p << ": " << dec.error;
      EXPECT_GT(dec.frames, 0u) << p;
      if (clip.start_stream_ns != diary::kNoTime && clip.end_stream_ns != diary::kNoTime) {
        const double want = (clip.end_stream_ns - clip.start_stream_ns) / 1e9;
        EXPECT_NEAR(dec.end / 1e9, want, 0.25) << p << " does not play to the end the diary gives";
      }
      clips++;
    }
  }
  return clips;
}

// The ids of the events a diary holds, read-only as a viewer would; empty
// while the file is not there yet.
struct Seen {
  std::set<uint64_t> events;
  int clips = 0;
  int without_clip = 0;  // events whose clip is still being written
  std::size_t samples = 0;
};
Seen peek(const fs::path& db) {
  Seen s;
  try {
    diary::Diary reader(db.string(), diary::Diary::Mode::ReadOnly);
    for (const diary::Event& e : reader.events()) {
      s.events.insert(e.event_id);
      s.clips += int(e.clips.size());
      if (e.clips.empty()) s.without_clip++;
    }
    for (const diary::Drive& dr : reader.drives()) s.samples += reader.trajectory(dr.id).size();
  } catch (const diary::DiaryError&) {
    // Not created yet, or its schema is being written.
  }
  return s;
}

std::size_t countFiles(const fs::path& dir, const std::string& ext) {
  std::size_t n = 0;
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(dir, ec))
    if (f.path().extension() == ext) n++;
  return n;
}

// 61 s of simulated driving with three sudden accelerations, 640x360 VP8
// in WebM, as a dashcam file would be: long enough for a clip to be
// finished before the end under the sanitizers too.
class Faults : public RecordSuite<Faults> {
 public:
  static SuiteVideo video() {
    return {"ppd-test-faults", "drive.webm",
            "ppdsimsrc scenario=sudden-acceleration,sudden-acceleration,sudden-acceleration seed=2 "
            "! video/x-raw,width=640,height=360,framerate=30/1 ! videoconvert ! " + std::string(kVp8Encoder) +
                " ! webmmux",
            300};
  }
};

// ---------------------------------------------------------------------------
// SIGKILL mid-drive, after an event and a finished clip: the diary reopens
// consistent with every event committed before, the clips it names play to
// their end (the one being written is not among them), and a new drive goes
// into the same diary beside the old one.
TEST_F(Faults, KillNineMidDriveKeepsTheDiaryAndItsFinishedClips) {
  const fs::path out = testFolder("kill9");
  const fs::path db = out / "diary.db";
  Child c = startRecord(recordArgs(db, video_, true), out / "record.log");
  ASSERT_GT(c.pid, 0);

  // Killed once a clip is stored, when possible while the clip of a later
  // event is being written (within 12 s of the first clip).
  Seen seen;
  int code = 0;
  const gint64 deadline = g_get_monotonic_time() + kStartTimeoutS * G_USEC_PER_SEC;
  gint64 first_clip = 0;
  while (g_get_monotonic_time() < deadline) {
    ASSERT_FALSE(exited(c, &code)) << "ppd-record ended (status " << code << ") before it was killed:\n"
                                   << readFile(c.log);
    g_usleep(100000);
    seen = peek(db);
    if (seen.clips > 0 && !first_clip) first_clip = g_get_monotonic_time();
    if (seen.clips > 0 && (seen.without_clip > 0 || secondsSince(first_clip) > 12)) break;
  }
  if (seen.clips == 0) {
    kill(c.pid, SIGKILL);
    waitChild(c, 10);
    FAIL() << "no clip in the diary within " << kStartTimeoutS << " s:\n" << readFile(c.log);
  }
  ASSERT_EQ(kill(c.pid, SIGKILL), 0);
  ASSERT_EQ(waitChild(c, 30), 128 + SIGKILL);
  const std::size_t parts = countFiles(out / "clips", ".part");

  // The first open after the kill recovers the WAL.
  const gint64 t0 = g_get_monotonic_time();
  std::size_t events_after = 0, samples_after = 0;
  int clips_after = 0;
  {
    diary::Diary d(db.string());
    ASSERT_EQ(d.check(), "ok");
    const double reopen_s = secondsSince(t0);
    std::set<uint64_t> kept;
    for (const diary::Event& e : d.events()) kept.insert(e.event_id);
    for (uint64_t id : seen.events) EXPECT_TRUE(kept.count(id)) << "event " << id << " committed before the kill is lost";
    ASSERT_EQ(d.drives().size(), 1u);
    clips_after = expectClipsPlayable(d, out);
    // A clip is written as NAME.part and renamed when finished: every clip
    // file under its own name is one the diary names.
    std::set<fs::path> named;
    for (const diary::Event& e : d.events())
      for (const diary::Clip& clip : e.clips) named.insert(fs::path(clip.path).filename());
    for (const auto& f : fs::directory_iterator(out / "clips")) {
      if (f.path().extension() == ".webm") {
        EXPECT_TRUE(named.count(f.path().filename())) << "a clip file the diary does not name: " << f.path();
      }
    }
    EXPECT_GE(clips_after, seen.clips);
    events_after = kept.size();
    samples_after = d.trajectory(d.drives()[0].id).size();
    EXPECT_GE(samples_after, seen.samples);
    std::printf("[ figure ] kill -9: reopened and checked in %.3f s; events %zu before the kill (%d with its clip "
                "being written), %zu after; clips %d before, %d after (all play to their end); trajectory samples "
                "%zu before, %zu after; %zu unfinished .part clip(s) left, not in the diary\n",
                reopen_s, seen.events.size(), seen.without_clip, events_after, seen.clips, clips_after, seen.samples,
                samples_after, parts);
  }

  // A new drive into the same diary, to its end.
  Child again = startRecord(recordArgs(db, video_, false), out / "record2.log");
  ASSERT_EQ(waitChild(again, 600), 0) << readFile(again.log);
  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  const auto drives = d.drives();
  ASSERT_EQ(drives.size(), 2u);
  diary::EventFilter first;
  first.drive_id = drives[0].id;
  EXPECT_EQ(d.events(first).size(), events_after) << "the killed drive's events changed";
  EXPECT_EQ(d.trajectory(drives[0].id).size(), samples_after);
  diary::EventFilter second;
  second.drive_id = drives[1].id;
  EXPECT_FALSE(d.events(second).empty()) << "the new drive has no events";
  expectClipsPlayable(d, out);
}

// ---------------------------------------------------------------------------
// The disk fills up mid-drive (a small tmpfs holding the diary and the
// clips): a warning naming the diary and "no space left on device", the
// drive plays to its end (no crash, no hang), clips that do not fit are
// removed, and the diary keeps what it held and stays consistent.

// Fills the file system of `dir` with a file until ENOSPC (or `max` bytes).
std::size_t fillUp(const fs::path& file, std::size_t max) {
  FILE* f = std::fopen(file.c_str(), "wb");
  if (!f) return 0;
  std::setvbuf(f, nullptr, _IONBF, 0);
  const std::string block(4096, 'f');
  std::size_t n = 0;
  while (n < max && std::fwrite(block.data(), 1, block.size(), f) == block.size()) n += block.size();
  std::fclose(f);
  return n;
}

TEST_F(Faults, ADiskThatFillsUpMidDriveWarnsAndKeepsTheDiary) {
  const fs::path out = testFolder("full");
  const bool mounted = mount("tmpfs", out.c_str(), "tmpfs", 0, "size=3m") == 0;
  struct Unmount {
    fs::path dir;
    bool on;
    ~Unmount() {
      if (on) umount2(dir.c_str(), MNT_DETACH);
    }
  } unmount{out, mounted};
  if (!mounted) {
    // Without mount rights a per-file size limit stands in for a full disk
    // (EFBIG instead of ENOSPC), set in ppd-record through a shell.
    std::printf("[ note ] cannot mount a tmpfs here (%s): running under ulimit -f instead\n", g_strerror(errno));
  }
  const fs::path db = out / "diary.db";
  std::vector<std::string> args = recordArgs(db, video_, true);
  Child c;
  if (mounted) {
    c = startRecord(args, dir_ / "full-record.log");
  } else {
    std::string cmd = "trap '' XFSZ; ulimit -f 256; exec";
    cmd += std::string(" '") + std::getenv("PPD_RECORD") + "'";
    for (const std::string& a : args) cmd += " '" + a + "'";
    gchar** env = childEnv();
    c = spawn({"/bin/sh", "-c", cmd}, env, dir_ / "full-record.log");
    g_strfreev(env);
  }
  ASSERT_GT(c.pid, 0);

  // The first event in, the disk is filled.
  Seen seen;
  int code = 0;
  const gint64 deadline = g_get_monotonic_time() + kStartTimeoutS * G_USEC_PER_SEC;
  while (seen.events.empty() && g_get_monotonic_time() < deadline) {
    ASSERT_FALSE(exited(c, &code)) << "ppd-record ended (status " << code << ") before its first event:\n"
                                   << readFile(c.log);
    g_usleep(100000);
    seen = peek(db);
  }
  ASSERT_FALSE(seen.events.empty()) << readFile(c.log);
  std::size_t filled = 0;
  if (mounted) filled = fillUp(out / "filler", 64u << 20);
  const gint64 t_full = g_get_monotonic_time();
  code = waitChild(c, 300);
  const double to_exit_s = secondsSince(t_full);
  const std::string log = readFile(c.log);
  ASSERT_NE(code, -1) << "ppd-record hung on a full disk:\n" << log;
  EXPECT_EQ(code, 0) << "the drive did not play to its end:\n" << log;
  if (mounted) {
    EXPECT_NE(log.find("No space left on device for the diary \"" + db.string() + "\""), std::string::npos) << log;
  } else {
    EXPECT_NE(log.find(db.string()), std::string::npos) << log;
  }
  fs::remove(out / "filler");

  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  std::set<uint64_t> kept;
  for (const diary::Event& e : d.events()) kept.insert(e.event_id);
  for (uint64_t id : seen.events) EXPECT_TRUE(kept.count(id)) << "event " << id << " stored before the disk filled is lost";
  const int clips = expectClipsPlayable(d, out);
  EXPECT_EQ(countFiles(out / "clips", ".part"), 0u) << "a clip that did not fit was left behind";
  std::size_t warnings = 0;
  for (std::size_t at = log.find("warning:"); at != std::string::npos; at = log.find("warning:", at + 1)) {
    warnings++;
    std::printf("[ warning ] %s\n", log.substr(at, log.find('\n', at) - at).c_str());
  }
  std::printf("[ figure ] disk full (%s, %zu KiB filler): ppd-record went on to its end in %.1f s after the disk "
              "filled, exit %d, %zu warning line(s); events %zu before, %zu after; clips %d before, %d after\n",
              mounted ? "tmpfs 3 MiB" : "ulimit -f 256", filled / 1024, to_exit_s, code, warnings,
              seen.events.size(), kept.size(), seen.clips, clips);
}

// ---------------------------------------------------------------------------
// In-process pipelines over the simulator: deterministic, so a faulty run
// can be compared with a clean one event for event.

const char* const kSimPipeline =
    "ppdsimsrc scenario=sudden-acceleration seed=3 "
    "! video/x-raw,format=I420,width=320,height=180 ! ppdodometry fx=277.128 fy=277.128 camera-height=1.4 "
    "! ppdevents ! ppddiarysink name=diary commit-interval=0.5 location=";

using EventKey = std::tuple<uint64_t, std::string, bool, int64_t, int64_t>;

std::vector<EventKey> eventKeys(const diary::Diary& d, int64_t drive_id) {
  diary::EventFilter f;
  f.drive_id = drive_id;
  std::vector<EventKey> out;
  for (const diary::Event& e : d.events(f))
    out.emplace_back(e.event_id, e.type, e.complete, e.start_stream_ns, e.end_stream_ns);
  std::sort(out.begin(), out.end());
  return out;
}

struct SinkRun {
  bool eos = false;
  std::string error;
  std::vector<std::string> warnings;
  std::vector<GstClockTime> event_pts;  // buffers with events into the sink
  double longest_stall = 0;             // s between two buffers into the sink
  double wall = 0;
};

// Runs the simulated drive into `db`; `at_pts(pts)` is called in the
// streaming thread before each buffer reaches the sink.
template <typename F>
SinkRun runSim(const std::string& db, F at_pts, const std::string& line = kSimPipeline) {
  SinkRun r;
  GstElement* p = parseLaunch(line + db);
  if (!p) return r;
  gint64 last_us = 0;
  forEachBufferInto(p, "diary", [&r, &at_pts, &last_us](GstBuffer* b) {
    const gint64 now = g_get_monotonic_time();
    if (last_us) r.longest_stall = std::max(r.longest_stall, double(now - last_us) / G_USEC_PER_SEC);
    if (PpdEventMeta* m = ppd_buffer_get_event_meta(b))
      if (m->n_events > 0) r.event_pts.push_back(GST_BUFFER_PTS(b));
    at_pts(GST_BUFFER_PTS(b));
    last_us = g_get_monotonic_time();
  });
  const gint64 t0 = g_get_monotonic_time();
  GstBus* bus = gst_element_get_bus(p);
  if (gst_element_set_state(p, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) r.error = "cannot start";
  while (r.error.empty() && !r.eos) {
    GstMessage* m = gst_bus_timed_pop_filtered(
        bus, 300 * GST_SECOND, GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR | GST_MESSAGE_WARNING));
    if (!m) {
      r.error = "timed out";
      break;
    }
    GError* err = nullptr;
    if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_EOS) {
      r.eos = true;
    } else if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) {
      gst_message_parse_error(m, &err, nullptr);
      r.error = err->message;
    } else {
      gst_message_parse_warning(m, &err, nullptr);
      r.warnings.push_back(err->message);
    }
    g_clear_error(&err);
    gst_message_unref(m);
  }
  gst_element_set_state(p, GST_STATE_NULL);  // stop(): the last retries and commit
  // Warnings posted while stopping.
  while (GstMessage* m = gst_bus_pop_filtered(bus, GST_MESSAGE_WARNING)) {
    GError* err = nullptr;
    gst_message_parse_warning(m, &err, nullptr);
    r.warnings.push_back(err->message);
    g_clear_error(&err);
    gst_message_unref(m);
  }
  r.wall = secondsSince(t0);
  gst_object_unref(bus);
  gst_object_unref(p);
  return r;
}

// A second program's connection holding a write lock (BEGIN IMMEDIATE) on
// the diary for `hold_s` from the moment the stream reaches `from`.
class Locker {
 public:
  Locker(const std::string& db, GstClockTime from, double hold_s) : db_(db), from_(from), hold_s_(hold_s) {}
  ~Locker() {
    if (thread_.joinable()) thread_.join();
  }
  // In the streaming thread: the first buffer at `from` waits for the lock.
  void operator()(GstClockTime pts) {
    if (started_ || !GST_CLOCK_TIME_IS_VALID(pts) || pts < from_) return;
    started_ = true;
    thread_ = std::thread([this] { hold(); });
    std::unique_lock<std::mutex> g(lock_);
    cond_.wait(g, [this] { return locked_; });
  }
  double held() const { return held_s_; }
  bool ok() const { return ok_; }

 private:
  void hold() {
    sqlite3* db = nullptr;
    sqlite3_open_v2(db_.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr);
    sqlite3_busy_timeout(db, 20000);
    ok_ = sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) == SQLITE_OK;
    const gint64 t0 = g_get_monotonic_time();
    {
      std::lock_guard<std::mutex> g(lock_);
      locked_ = true;
    }
    cond_.notify_all();
    if (ok_) g_usleep(gulong(hold_s_ * G_USEC_PER_SEC));
    sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
    held_s_ = secondsSince(t0);
    sqlite3_close(db);
  }
  std::string db_;
  GstClockTime from_;
  double hold_s_;
  bool started_ = false;
  std::thread thread_;
  std::mutex lock_;
  std::condition_variable cond_;
  bool locked_ = false;
  std::atomic<bool> ok_{false};
  double held_s_ = 0;
};

TEST(FaultsInProcess, ALockedDiaryMakesTheWriterWaitOrRetryAndLosesNothing) {
  const std::string ref_db = tempPath("reference.db");
  const SinkRun ref = runSim(ref_db, [](GstClockTime) {});
  ASSERT_TRUE(ref.eos) << ref.error;
  ASSERT_FALSE(ref.event_pts.empty()) << "the simulated drive has no events";
  std::vector<EventKey> want;
  std::size_t want_samples = 0;
  {
    diary::Diary d(ref_db, diary::Diary::Mode::ReadOnly);
    want = eventKeys(d, d.drives().at(0).id);
    want_samples = d.trajectory(d.drives().at(0).id).size();
  }
  ASSERT_FALSE(want.empty());
  // The last buffer with an event: its write is the event's last update.
  const GstClockTime last_event = ref.event_pts.back();
  std::printf("[ figure ] reference: %zu events, %zu samples, longest stall into the sink %.3f s, %.1f s\n",
              want.size(), want_samples, ref.longest_stall, ref.wall);

  struct Case {
    const char* what;
    double hold_s;
    bool warn;
  };
  for (const Case& k : {Case{"a write lock held 3 s (under the busy timeout)", 3.0, false},
                        Case{"a write lock held 8 s (over the busy timeout)", 8.0, true}}) {
    const std::string db = tempPath("locked.db");
    Locker locker(db, last_event, k.hold_s);
    const SinkRun r = runSim(db, [&locker](GstClockTime pts) { locker(pts); });
    EXPECT_TRUE(locker.ok()) << k.what << ": the lock was not taken";
    EXPECT_TRUE(r.eos) << k.what << ": " << r.error;
    EXPECT_EQ(r.error, "") << k.what;
    std::string busy;
    for (const std::string& w : r.warnings)
      if (w.find("locked by another program") != std::string::npos) busy = w;
    if (k.warn) {
      EXPECT_NE(busy, "") << k.what << ": no warning";
      EXPECT_NE(busy.find(db), std::string::npos) << busy;
    } else {
      EXPECT_EQ(r.warnings.size(), 0u) << k.what << ": " << r.warnings.at(0);
    }
    diary::Diary d(db, diary::Diary::Mode::ReadOnly);
    EXPECT_EQ(d.check(), "ok");
    ASSERT_EQ(d.drives().size(), 1u);
    EXPECT_EQ(eventKeys(d, d.drives()[0].id), want) << k.what << ": events lost or left unfinished";
    EXPECT_EQ(d.trajectory(d.drives()[0].id).size(), want_samples) << k.what;
    std::printf("[ figure ] %s: held %.2f s; the writer stalled at most %.2f s; %zu warning(s)%s%s; "
                "events %zu of %zu, samples %zu of %zu\n",
                k.what, locker.held(), r.longest_stall, r.warnings.size(), busy.empty() ? "" : ": ", busy.c_str(),
                eventKeys(d, d.drives()[0].id).size(), want.size(), d.trajectory(d.drives()[0].id).size(),
                want_samples);
  }

  // A reader holding a read transaction all along (a viewer mid-query)
  // does not hold the writer up at all.
  {
    const std::string db = tempPath("read.db");
    { diary::Diary create(db); }
    sqlite3* reader = nullptr;
    ASSERT_EQ(sqlite3_open_v2(db.c_str(), &reader, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(reader, "BEGIN; SELECT count(*) FROM events", nullptr, nullptr, nullptr), SQLITE_OK);
    const SinkRun r = runSim(db, [](GstClockTime) {});
    sqlite3_exec(reader, "COMMIT", nullptr, nullptr, nullptr);
    sqlite3_close(reader);
    EXPECT_TRUE(r.eos) << r.error;
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.at(0);
    EXPECT_LT(r.longest_stall, 2.0);
    diary::Diary d(db, diary::Diary::Mode::ReadOnly);
    EXPECT_EQ(d.check(), "ok");
    EXPECT_EQ(eventKeys(d, d.drives().at(0).id), want);
    std::printf("[ figure ] a read transaction held all along: the writer stalled at most %.3f s (reference "
                "%.3f s), %.1f s for the drive (reference %.1f s)\n",
                r.longest_stall, ref.longest_stall, r.wall, ref.wall);
  }
}

// ---------------------------------------------------------------------------
// Two pipelines (two cameras) writing one new diary at the same time: both
// drives in, distinct ids, every event of each, no corruption.
TEST(FaultsInProcess, TwoPipelinesWritingOneDiaryBothGetTheirDrive) {
  // A commit and a trajectory sample at every frame: the two writers meet
  // all the time.
  std::string line = kSimPipeline;
  line.replace(line.find("commit-interval=0.5"), 19, "commit-interval=0 sample-interval=0.01");
  const std::string ref_db = tempPath("reference.db");
  const SinkRun ref = runSim(ref_db, [](GstClockTime) {}, line);
  ASSERT_TRUE(ref.eos) << ref.error;
  std::vector<EventKey> want;
  std::size_t want_samples = 0;
  {
    diary::Diary d(ref_db, diary::Diary::Mode::ReadOnly);
    want = eventKeys(d, d.drives().at(0).id);
    want_samples = d.trajectory(d.drives().at(0).id).size();
  }
  // Separate processes, as two recorders would be: gst-launch-1.0 each.
  const std::string db = tempPath("shared.db");
  line += db;
  gchar** env = childEnv();
  const fs::path logs = fs::path(db).parent_path();
  std::vector<Child> children;
  const gint64 t0 = g_get_monotonic_time();
  for (int i = 0; i < 2; i++) {
    gchar** argv = nullptr;
    ASSERT_TRUE(g_shell_parse_argv(("gst-launch-1.0 " + line).c_str(), nullptr, &argv, nullptr));
    std::vector<std::string> args;
    gchar* exe = g_find_program_in_path("gst-launch-1.0");
    ASSERT_NE(exe, nullptr);
    args.push_back(exe);
    g_free(exe);
    for (int a = 1; argv[a]; a++) args.push_back(argv[a]);
    g_strfreev(argv);
    children.push_back(spawn(args, env, logs / ("launch" + std::to_string(i) + ".log")));
  }
  g_strfreev(env);
  for (Child& c : children) {
    const fs::path log = c.log;
    EXPECT_EQ(waitChild(c, 300), 0) << readFile(log);
    const std::string text = readFile(log);
    EXPECT_EQ(text.find("WARNING"), std::string::npos) << text;
  }
  const double wall = secondsSince(t0);
  diary::Diary d(db, diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  const auto drives = d.drives();
  ASSERT_EQ(drives.size(), 2u);
  EXPECT_NE(drives[0].id, drives[1].id);
  for (const diary::Drive& dr : drives) {
    EXPECT_EQ(eventKeys(d, dr.id), want) << "drive " << dr.id;
    EXPECT_EQ(d.trajectory(dr.id).size(), want_samples) << "drive " << dr.id;
  }
  std::printf("[ figure ] two writers at once: drives %" G_GINT64_FORMAT " and %" G_GINT64_FORMAT
              ", %zu and %zu events (reference %zu), %zu and %zu samples, %.1f s for both (one alone %.1f s)\n",
              drives[0].id, drives[1].id, eventKeys(d, drives[0].id).size(), eventKeys(d, drives[1].id).size(),
              want.size(), d.trajectory(drives[0].id).size(), d.trajectory(drives[1].id).size(), wall, ref.wall);
}

// ---------------------------------------------------------------------------
// Files that are not usable diaries, given to ppd-record: exit 1 at start
// with the file and the reason, the file byte for byte as it was.
TEST_F(Faults, ABadDiaryFileStopsPpdRecordAtStartAndIsLeftAsItWas) {
  const fs::path out = testFolder("bad");
  auto raw = [](const fs::path& p, const char* sql) {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(p.c_str(), &db), SQLITE_OK);
    EXPECT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
    sqlite3_close(db);
  };
  struct Bad {
    fs::path file;
    const char* reason;
  };
  std::vector<Bad> bad;
  {
    const fs::path p = out / "newer.db";
    {
      diary::Diary d(p.string());
      diary::DriveInfo info;
      d.beginDrive(info);
    }
    raw(p, "PRAGMA journal_mode = DELETE; PRAGMA user_version = 99");
    bad.push_back({p, "newer than this program knows"});
  }
  {
    const fs::path p = out / "random.db";
    std::ofstream f(p, std::ios::binary);
    uint32_t x = 99;
    for (int i = 0; i < 16384; i++) {
      x = x * 1103515245u + 12345u;
      f.put(char(x >> 16));
    }
    bad.push_back({p, "not a database"});
  }
  {
    const fs::path p = out / "cut.db";
    {
      diary::Diary d(p.string());
      diary::DriveInfo info;
      const int64_t drive = d.beginDrive(info);
      for (int i = 0; i < 400; i++) {
        diary::TrajectorySample s;
        s.t = i;
        d.addSample(drive, s);
      }
      d.commit();
    }
    fs::resize_file(p, fs::file_size(p) / 2);
    bad.push_back({p, "malformed"});
  }
  {
    const fs::path p = out / "songs.db";
    raw(p, "CREATE TABLE songs (title TEXT)");
    bad.push_back({p, "not a ppd diary"});
  }
  for (const Bad& b : bad) {
    const std::string before = fileBytes(b.file);
    const gint64 t0 = g_get_monotonic_time();
    Child c = startRecord(recordArgs(b.file, video_, false), out / (b.file.stem().string() + ".log"));
    const int code = waitChild(c, 120);
    const double took = secondsSince(t0);
    const std::string log = readFile(c.log);
    EXPECT_EQ(code, 1) << b.file << ":\n" << log;
    EXPECT_NE(log.find("error: Cannot record into the diary \"" + b.file.string() + "\""), std::string::npos)
        << log;
    EXPECT_NE(log.find(b.reason), std::string::npos) << log;
    EXPECT_TRUE(fileBytes(b.file) == before) << b.file << " was changed";
    std::printf("[ figure ] %s: exit %d after %.2f s, file unchanged: %s\n", b.file.filename().c_str(), code, took,
                fileBytes(b.file) == before ? "yes" : "NO");
  }
}

}  // namespace
