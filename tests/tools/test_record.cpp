// ppd-record as a user runs it (PPD_RECORD): a child process recording a
// simulated drive file at its own pace (--realtime), interrupted by SIGINT
// mid-drive, must leave a valid diary with the drive and its trajectory and
// playable clips, and exit 0; a missing source and one that is not video
// must exit 1 with a message that says so.
#include "ppd/diary/diary.hpp"
#include "test_paths.hpp"

#include <gst/gst.h>
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace diary = ppd::diary;

namespace {

// Generous: the machine may be a loaded 2-core one, the build instrumented.
constexpr int kStartTimeoutS = 240;
constexpr int kStopTimeoutS = 120;

std::string readFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs a launch line to EOS in this process; "" or the error.
std::string runToEos(const std::string& line, guint64* frames = nullptr, const char* count_at = nullptr) {
  GError* err = nullptr;
  GstElement* pipeline = gst_parse_launch(line.c_str(), &err);
  if (!pipeline) {
    std::string m = err ? err->message : "parse failed";
    g_clear_error(&err);
    return m;
  }
  g_clear_error(&err);  // a warning-level error (missing property) still gives a pipeline
  guint64 count = 0;
  if (count_at) {
    GstElement* e = gst_bin_get_by_name(GST_BIN(pipeline), count_at);
    GstPad* pad = gst_element_get_static_pad(e, "sink");
    gst_pad_add_probe(
        pad, GST_PAD_PROBE_TYPE_BUFFER,
        [](GstPad*, GstPadProbeInfo*, gpointer data) {
          (*static_cast<guint64*>(data))++;
          return GST_PAD_PROBE_OK;
        },
        &count, nullptr);
    gst_object_unref(pad);
    gst_object_unref(e);
  }
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(pipeline);
  GstMessage* msg = gst_bus_timed_pop_filtered(bus, 300 * GST_SECOND,
                                               GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  std::string result;
  if (!msg) {
    result = "no EOS within 300 s";
  } else if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR) {
    GError* e = nullptr;
    gst_message_parse_error(msg, &e, nullptr);
    result = e->message;
    g_error_free(e);
  }
  if (msg) gst_message_unref(msg);
  gst_object_unref(bus);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(pipeline);
  if (frames) *frames = count;
  return result;
}

struct Child {
  pid_t pid = -1;
  fs::path log;  // its stdout and stderr
};

// Starts ppd-record with `args`, output to `log`.
Child startRecord(const std::vector<std::string>& args, const fs::path& log) {
  const char* exe = std::getenv("PPD_RECORD");
  std::vector<std::string> argv_s = {exe ? exe : "ppd-record"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);

  // Under the sanitizers the child gets their runtimes first, as the
  // gst-launch-1.0 of test_diarysink does (ppd-record is instrumented
  // itself, but what it starts need not be). The suite's ASAN_OPTIONS and
  // LSan suppressions stay: a leak in ppd-record fails its exit status.
  gchar** env = g_get_environ();
  if (const char* preload = g_getenv("PPD_SANITIZER_PRELOAD")) env = g_environ_setenv(env, "LD_PRELOAD", preload, TRUE);
  Child c;
  c.log = log;
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  c.pid = fork();
  if (c.pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    execve(argv[0], argv.data(), env);
    _exit(127);
  }
  close(fd);
  g_strfreev(env);
  return c;
}

// Waits for the child's end; its exit status, or -1 (killed) after the
// timeout, or 128 + signal.
int waitChild(Child& c, int timeout_s) {
  const gint64 deadline = g_get_monotonic_time() + gint64(timeout_s) * G_USEC_PER_SEC;
  int status = 0;
  while (g_get_monotonic_time() < deadline) {
    const pid_t r = waitpid(c.pid, &status, WNOHANG);
    if (r == c.pid) {
      c.pid = -1;
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    g_usleep(50000);
  }
  kill(c.pid, SIGKILL);
  waitpid(c.pid, &status, 0);
  c.pid = -1;
  return -1;
}

bool exited(Child& c, int* code) {
  int status = 0;
  if (waitpid(c.pid, &status, WNOHANG) != c.pid) return false;
  c.pid = -1;
  *code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return true;
}

class PpdRecord : public ::testing::Test {
 protected:
  static fs::path dir_;
  static fs::path video_;

  // One simulated drive for the suite: 14 s of the sudden-acceleration
  // scenario at 640x360, VP8 in WebM, as a dashcam file would be.
  static void SetUpTestSuite() {
    gchar* d = g_dir_make_tmp("ppd-test-record-XXXXXX", nullptr);
    ASSERT_NE(d, nullptr);
    dir_ = d;
    g_free(d);
    video_ = dir_ / "drive.webm";
    const std::string err = runToEos(
        "ppdsimsrc scenario=sudden-acceleration seed=2 ! video/x-raw,width=640,height=360,framerate=30/1 "
        "! videoconvert ! vp8enc deadline=1 cpu-used=8 ! webmmux ! filesink location=" +
        video_.string());
    ASSERT_EQ(err, "") << "could not make the drive video";
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  void SetUp() override {
    if (!std::getenv("PPD_RECORD")) GTEST_SKIP() << "PPD_RECORD is not set (run through meson test)";
    if (video_.empty() || !fs::exists(video_)) GTEST_FAIL() << "no drive video";
  }
};

fs::path PpdRecord::dir_;
fs::path PpdRecord::video_;

TEST_F(PpdRecord, SigintMidDriveLeavesAValidDiaryAndPlayableClips) {
  const fs::path out = dir_ / "sigint";
  fs::create_directories(out);
  const fs::path db = out / "diary.db";
  Child c = startRecord({"--diary", db.string(), "--fx", "554.256", "--fy", "554.256", "--camera-height", "1.4",
                         "--detector", "hog", "--realtime", video_.string()},
                        out / "record.log");
  ASSERT_GT(c.pid, 0);

  // Poll the diary read-only until it holds a drive with trajectory and an
  // event (its clip is then open, in its post-roll), or, should no event
  // come, 8 s of trajectory; the file lasts 14 s.
  bool ready = false, event_seen = false;
  int code = 0;
  const gint64 deadline = g_get_monotonic_time() + kStartTimeoutS * G_USEC_PER_SEC;
  while (!ready && g_get_monotonic_time() < deadline) {
    ASSERT_FALSE(exited(c, &code)) << "ppd-record ended (status " << code << ") before it was interrupted:\n"
                                   << readFile(c.log);
    g_usleep(200000);
    try {
      diary::Diary reader(db.string(), diary::Diary::Mode::ReadOnly);
      for (const diary::Drive& dr : reader.drives()) {
        const auto t = reader.trajectory(dr.id);
        event_seen = !reader.events().empty();
        ready = !t.empty() && (event_seen || t.back().t > 8.0);
      }
    } catch (const diary::DiaryError&) {
      // Not created yet, or the schema is being written.
    }
  }
  if (!ready) {
    kill(c.pid, SIGKILL);
    waitChild(c, 10);
    FAIL() << "no trajectory in the diary within " << kStartTimeoutS << " s:\n" << readFile(c.log);
  }

  ASSERT_EQ(kill(c.pid, SIGINT), 0);
  const gint64 t0 = g_get_monotonic_time();
  code = waitChild(c, kStopTimeoutS);
  const double stop_s = double(g_get_monotonic_time() - t0) / G_USEC_PER_SEC;
  const std::string log = readFile(c.log);
  ASSERT_EQ(code, 0) << log;
  std::printf("[ stopped ] %.2f s from SIGINT to exit; event before SIGINT: %s\n", stop_s, event_seen ? "yes" : "no");
  EXPECT_NE(log.find("stopping"), std::string::npos) << log;
  EXPECT_NE(log.find("frames "), std::string::npos) << "no progress line:\n" << log;
  EXPECT_NE(log.find("recorded "), std::string::npos) << "no summary:\n" << log;

  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  const auto drives = d.drives();
  ASSERT_EQ(drives.size(), 1u);
  const auto traj = d.trajectory(drives[0].id);
  ASSERT_FALSE(traj.empty());
  EXPECT_GT(drives[0].totals.duration, 0.0);
  EXPECT_NE(drives[0].info.source_uri.find("drive.webm"), std::string::npos) << drives[0].info.source_uri;

  // Every clip the diary names is on disk, whole, and decodes to EOS.
  int clips = 0;
  for (const diary::Event& e : d.events()) {
    for (const diary::Clip& clip : e.clips) {
      const fs::path p = fs::path(clip.path).is_absolute() ? fs::path(clip.path) : out / clip.path;
      ASSERT_TRUE(fs::exists(p)) << p;
      guint64 frames = 0;
      EXPECT_EQ(runToEos("filesrc location=" + p.string() + " ! matroskademux ! vp8dec ! fakesink name=out", &frames,
                         "out"),
                "")
          << p;
      EXPECT_GT(frames, 0u) << p;
      clips++;
    }
  }
  if (event_seen) {
    EXPECT_GT(clips, 0) << "an event was stored before SIGINT but it has no clip";
  }
  for (const auto& f : fs::directory_iterator(out / "clips"))
    EXPECT_NE(f.path().extension(), ".part") << "an unfinished clip was left: " << f.path();
  std::printf("[ diary   ] %zu trajectory samples to %.2f s, %zu events, %d clips\n", traj.size(), traj.back().t,
              d.events().size(), clips);
}

// A second Ctrl-C is the user who will not wait: out at once, status 130,
// and the diary still as the last commit left it.
TEST_F(PpdRecord, ASecondSigintAbortsAtOnce) {
  const fs::path out = dir_ / "abort";
  fs::create_directories(out);
  const fs::path db = out / "diary.db";
  Child c = startRecord({"--diary", db.string(), "--fx", "554.256", "--fy", "554.256", "--detector", "hog",
                         "--realtime", video_.string()},
                        out / "record.log");
  ASSERT_GT(c.pid, 0);
  // Until the first progress line: the pipeline is running.
  const gint64 deadline = g_get_monotonic_time() + kStartTimeoutS * G_USEC_PER_SEC;
  int code = 0;
  while (readFile(c.log).find("frames ") == std::string::npos && g_get_monotonic_time() < deadline) {
    ASSERT_FALSE(exited(c, &code)) << "ended (status " << code << "):\n" << readFile(c.log);
    g_usleep(100000);
  }
  ASSERT_EQ(kill(c.pid, SIGINT), 0);
  // The first one is being handled once it says so.
  while (readFile(c.log).find("stopping") == std::string::npos && g_get_monotonic_time() < deadline) {
    if (exited(c, &code)) break;
    g_usleep(5000);
  }
  if (c.pid > 0) {
    kill(c.pid, SIGINT);
    code = waitChild(c, 60);
  }
  // 0 when the first one had already finished the drive (a fast machine).
  std::printf("[ status  ] %d after the second SIGINT\n", code);
  EXPECT_TRUE(code == 130 || code == 0) << code << "\n" << readFile(c.log);
  if (code == 130) {
    EXPECT_NE(readFile(c.log).find("aborted"), std::string::npos) << readFile(c.log);
  }
  if (fs::exists(db)) {
    diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
    EXPECT_EQ(d.check(), "ok");
  }
}

// A free TCP port on 127.0.0.1 (the kernel's pick; released for the server).
int freePort() {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof sa;
  int port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len) == 0)
    port = ntohs(sa.sin_port);
  close(fd);
  return port;
}

// The RTSP path (rtsp.sh's): the drive served live by gst-rtsp-server on
// 127.0.0.1, recorded, then SIGINT: exit 0, the drive with an rtsp:// URI.
TEST_F(PpdRecord, AnRtspStreamIsRecordedUntilSigint) {
  const char* python = "/usr/bin/python3";
  if (system("/usr/bin/python3 -c \"import gi; gi.require_version('GstRtspServer', '1.0')\" 2>/dev/null") != 0)
    GTEST_SKIP() << "no gst-rtsp-server for Python (Debian: gir1.2-gst-rtsp-server-1.0)";
  const fs::path out = dir_ / "rtsp";
  fs::create_directories(out);
  const int port = freePort();
  ASSERT_GT(port, 0);

  // The server needs none of our plugins: keep it off the test's registry
  // and plugin path, so that it never loads the instrumented plugin.
  std::vector<std::string> sargv_s = {python, ppd::test::sourceRoot() + "/tests/tools/rtsp_server.py",
                                      std::to_string(port), video_.string()};
  std::vector<char*> sargv;
  for (auto& a : sargv_s) sargv.push_back(a.data());
  sargv.push_back(nullptr);
  gchar** senv = g_get_environ();
  senv = g_environ_unsetenv(senv, "GST_PLUGIN_PATH");
  senv = g_environ_setenv(senv, "GST_REGISTRY", (out / "server-registry.bin").c_str(), TRUE);
  senv = g_environ_unsetenv(senv, "LD_PRELOAD");
  const fs::path slog = out / "server.log";
  const int sfd = open(slog.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  Child server;
  server.log = slog;
  server.pid = fork();
  if (server.pid == 0) {
    dup2(sfd, STDOUT_FILENO);
    dup2(sfd, STDERR_FILENO);
    execve(sargv[0], sargv.data(), senv);
    _exit(127);
  }
  close(sfd);
  g_strfreev(senv);
  ASSERT_GT(server.pid, 0);
  struct Stop {
    Child& c;
    ~Stop() {
      if (c.pid > 0) {
        kill(c.pid, SIGTERM);
        waitChild(c, 10);
      }
    }
  } stop_server{server};
  int code = 0;
  const gint64 ready_by = g_get_monotonic_time() + 60 * G_USEC_PER_SEC;
  while (readFile(slog).find("ready") == std::string::npos && g_get_monotonic_time() < ready_by) {
    ASSERT_FALSE(exited(server, &code)) << "the RTSP server ended:\n" << readFile(slog);
    g_usleep(100000);
  }
  ASSERT_NE(readFile(slog).find("ready"), std::string::npos) << readFile(slog);

  const std::string url = "rtsp://127.0.0.1:" + std::to_string(port) + "/drive";
  const fs::path db = out / "diary.db";
  Child c = startRecord({"--diary", db.string(), "--fx", "554.256", "--fy", "554.256", "--detector", "hog", url},
                        out / "record.log");
  ASSERT_GT(c.pid, 0);
  bool ready = false;
  const gint64 deadline = g_get_monotonic_time() + kStartTimeoutS * G_USEC_PER_SEC;
  while (!ready && g_get_monotonic_time() < deadline) {
    ASSERT_FALSE(exited(c, &code)) << "ppd-record ended (status " << code << "):\n" << readFile(c.log);
    g_usleep(200000);
    try {
      diary::Diary reader(db.string(), diary::Diary::Mode::ReadOnly);
      for (const diary::Drive& dr : reader.drives()) ready = reader.trajectory(dr.id).size() >= 4;
    } catch (const diary::DiaryError&) {
    }
  }
  ASSERT_TRUE(ready) << readFile(c.log);
  kill(c.pid, SIGINT);
  code = waitChild(c, kStopTimeoutS);
  const std::string log = readFile(c.log);
  ASSERT_EQ(code, 0) << log;
  // Live: the progress line carries drops and latency.
  EXPECT_NE(log.find("latency "), std::string::npos) << log;
  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  ASSERT_EQ(d.drives().size(), 1u);
  EXPECT_EQ(d.drives()[0].info.source_uri, url);
  EXPECT_FALSE(d.trajectory(d.drives()[0].id).empty());
}

TEST_F(PpdRecord, AMissingSourceExitsOneAndSaysSo) {
  const fs::path out = dir_ / "missing";
  fs::create_directories(out);
  const fs::path missing = out / "no-such-drive.mp4";
  Child c = startRecord({"--diary", (out / "diary.db").string(), missing.string()}, out / "record.log");
  ASSERT_GT(c.pid, 0);
  EXPECT_EQ(waitChild(c, 60), 1);
  const std::string log = readFile(c.log);
  EXPECT_NE(log.find("no such file"), std::string::npos) << log;
  EXPECT_NE(log.find(missing.string()), std::string::npos) << log;

  // The same through a URI.
  Child u = startRecord({"--diary", (out / "diary.db").string(), "file://" + missing.string()}, out / "uri.log");
  EXPECT_EQ(waitChild(u, 60), 1);
  EXPECT_NE(readFile(u.log).find("no such file"), std::string::npos) << readFile(u.log);
}

TEST_F(PpdRecord, ASourceThatIsNotVideoExitsOne) {
  const fs::path out = dir_ / "text";
  fs::create_directories(out);
  const fs::path text = out / "notes.txt";
  std::ofstream(text) << "This is not a video.\nIt is a shopping list: bread, milk, a dashcam.\n";
  Child c = startRecord({"--diary", (out / "diary.db").string(), text.string()}, out / "record.log");
  ASSERT_GT(c.pid, 0);
  EXPECT_EQ(waitChild(c, 120), 1);
  const std::string log = readFile(c.log);
  EXPECT_NE(log.find("error"), std::string::npos) << log;
  EXPECT_NE(log.find("no video stream"), std::string::npos) << log;
}

// A KITTI-style sequence folder (calib.txt, image_0/NNNNNN.png at 10 Hz),
// made from the simulator so that no shared data is needed: the camera
// comes from calib.txt, the drive plays to its end, exit 0.
TEST_F(PpdRecord, AKittiFolderRecordsToItsEnd) {
  const fs::path seq = dir_ / "kitti" / "07";
  fs::create_directories(seq / "image_0");
  // 60 frames from index 5: the range is read from the names.
  const std::string err = runToEos(
      "ppdsimsrc scenario=sudden-acceleration seed=2 num-buffers=60 ! video/x-raw,width=640,height=360,framerate=10/1 "
      "! videoconvert ! video/x-raw,format=GRAY8 ! pngenc ! multifilesink index=5 location=" +
      (seq / "image_0" / "%06d.png").string());
  ASSERT_EQ(err, "");
  std::ofstream(seq / "calib.txt") << "P0: 554.256 0 320 0 0 554.256 180 0 0 0 1 0\n"
                                      "P1: 554.256 0 320 -300 0 554.256 180 0 0 0 1 0\n";
  const fs::path db = dir_ / "kitti" / "diary.db";
  Child c = startRecord({"--diary", db.string(), "--no-clips", "--detector", "hog", seq.string()},
                        dir_ / "kitti" / "record.log");
  ASSERT_GT(c.pid, 0);
  const int code = waitChild(c, kStartTimeoutS);
  const std::string log = readFile(c.log);
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("recorded 60 frames"), std::string::npos) << log;
  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  ASSERT_EQ(d.drives().size(), 1u);
  // 59 intervals of 0.1 s, less the first frames, before the odometry has a pose.
  EXPECT_GT(d.drives()[0].totals.duration, 4.5);
  EXPECT_LT(d.drives()[0].totals.duration, 6.0);
  EXPECT_FALSE(d.trajectory(d.drives()[0].id).empty());
  EXPECT_NE(d.drives()[0].info.camera_json.find("\"width\":640"), std::string::npos) << d.drives()[0].info.camera_json;
}

// A diary folder that cannot be made: nothing would be saved, so the
// recorder stops before the drive (the sink alone would only warn).
TEST_F(PpdRecord, ADiaryThatCannotBeCreatedExitsOne) {
  const fs::path out = dir_ / "unwritable";
  fs::create_directories(out);
  std::ofstream(out / "a-file") << "x";
  Child c = startRecord({"--diary", (out / "a-file" / "diary.db").string(), video_.string()}, out / "record.log");
  EXPECT_EQ(waitChild(c, 60), 1);
  EXPECT_NE(readFile(c.log).find("cannot create"), std::string::npos) << readFile(c.log);
}

TEST_F(PpdRecord, UsageErrorsExitTwo) {
  const fs::path out = dir_ / "usage";
  fs::create_directories(out);
  Child none = startRecord({}, out / "none.log");
  EXPECT_EQ(waitChild(none, 60), 2);
  Child dnn = startRecord({"--detector", "dnn", video_.string()}, out / "dnn.log");
  EXPECT_EQ(waitChild(dnn, 60), 2);
  EXPECT_NE(readFile(dnn.log).find("--model"), std::string::npos) << readFile(dnn.log);
}

}  // namespace
