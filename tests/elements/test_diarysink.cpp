// ppddiarysink: the drive, trajectory, events, actor tracks and clips of
// buffers in the diary; a real simulated drive's events, and the clips the
// sink records of them, end up in it (each clip decoded); a kill -9 mid-drive keeps every event committed before it; read-only,
// corrupt and full locations are warnings and the pipeline reaches EOS; the
// summary agrees with the simulator's ground truth; an hour's size.
#include "meta_samples.hpp"
#include "observed_frames.hpp"
#include "pipeline.hpp"
#include "test_paths.hpp"

#include "ppd/diary/diary.hpp"
#include "ppd/eval/sim_input.hpp"
#include "ppd/json.hpp"
#include "ppd/sim/drive.hpp"
#include "ppd/sim/scenario.hpp"

#include <ppd/ppdmeta.h>

#include <gst/check/gstharness.h>
#include <sqlite3.h>

#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <sys/wait.h>
#include <vector>

using namespace ppd;
using namespace ppd::test;
namespace fs = std::filesystem;

namespace {

constexpr GstClockTime kWall = 1765000000ULL * GST_SECOND;  // reference clock at the first frame

std::string scenario(const std::string& name) { return sourceRoot() + "/scenarios/" + name + ".json"; }



// Collects the ppd-event messages a pipeline posts, from its streaming threads.
GstBusSyncReply collectEvents(GstBus*, GstMessage* m, gpointer data) {
  const GstStructure* s = gst_message_get_structure(m);
  if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT && s && gst_structure_has_name(s, "ppd-event")) {
    guint64 id = 0;
    gst_structure_get_uint64(s, "id", &id);
    static_cast<std::map<guint64, std::string>*>(data)->emplace(id, gst_structure_get_string(s, "type"));
  }
  return GST_BUS_PASS;
}

// Feeds observed frames as the metas ppdodometry and ppdtrack attach into
// `launch` (ending in ppddiarysink), then EOS; the ppd-event messages posted.
std::map<guint64, std::string> feed(const std::string& launch, const std::vector<ev::FrameObs>& frames) {
  GstHarness* h = gst_harness_new_parse(launch.c_str());
  GstBus* bus = gst_bus_new();
  std::map<guint64, std::string> posted;
  gst_bus_set_sync_handler(bus, collectEvents, &posted, nullptr);
  gst_element_set_bus(h->element, bus);
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
  for (const ev::FrameObs& f : frames) {
    GstBuffer* b = test::observedBuffer(f);
    EXPECT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
  }
  gst_harness_push_event(h, gst_event_new_eos());
  gst_harness_teardown(h);  // stops the sink: its last commit
  gst_object_unref(bus);
  return posted;
}

// Feeds observed frames into `launch` (ending in ppddiarysink) with the
// given events in PpdEventMetas, each complete on the first frame at or
// after its end, as ppdevents would report them; then EOS.
void feedWithEvents(const std::string& launch, const std::vector<ev::FrameObs>& frames,
                    const std::vector<sim::LabelledEvent>& events) {
  GstHarness* h = gst_harness_new_parse(launch.c_str());
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
  std::size_t next = 0;
  for (const ev::FrameObs& f : frames) {
    GstBuffer* b = test::observedBuffer(f);
    for (; next < events.size() && events[next].t_end <= f.t + 1e-9; next++) {
      PpdEvent e = ppdEvent(next + 1, events[next].type.c_str(), events[next].t_start, events[next].t_end, TRUE);
      ppd_event_meta_add_event(ppd_buffer_add_event_meta(b), &e);
    }
    EXPECT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
  }
  EXPECT_EQ(next, events.size()) << "an event ends after the last frame";
  gst_harness_push_event(h, gst_event_new_eos());
  gst_harness_teardown(h);
}

struct Watched {
  PipelineResult result;
  std::map<guint64, std::string> events;
};

Watched play(const std::string& desc, double timeout) {
  Watched w;
  GstElement* p = parseLaunch(desc);
  EXPECT_NE(p, nullptr);
  if (!p) return w;
  GstBus* bus = gst_element_get_bus(p);
  gst_bus_set_sync_handler(bus, collectEvents, &w.events, nullptr);
  gst_object_unref(bus);
  w.result = runToEos(p, timeout);
  gst_object_unref(p);
  return w;
}

}  // namespace

TEST(PpdDiarySink, StoresTheDriveTrajectoryEventsActorsAndClips) {
  const std::string path = tempPath("diary.db");
  GstHarness* h = gst_harness_new_parse(("ppddiarysink name=diary location=" + path).c_str());
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
  GstElement* sink = gst_bin_get_by_name(GST_BIN(h->element), "diary");
  ASSERT_NE(sink, nullptr);
  gboolean accepted = FALSE;
  // 20 s straight up z at 10 m/s, then 10 s standing: 200 m, 10 s stopped.
  for (int i = 0; i <= 300; i++) {
    const double t = i / 10.0;
    const double z = std::min(t, 20.0) * 10;
    GstBuffer* b = egoBuffer(t, 0, z, t < 20 ? 10 : 0);
    if (i == 0) {
      GstCaps* unix = gst_caps_new_empty_simple("timestamp/x-unix");
      gst_buffer_add_reference_timestamp_meta(b, unix, kWall, GST_CLOCK_TIME_NONE);
      gst_caps_unref(unix);
    }
    if (i >= 50 && i <= 100) {  // a car alongside from 5 s to 10 s
      PpdTracksMeta* tm = ppd_buffer_add_tracks_meta(b);
      PpdTrack tr = confirmedTrack(42, PPD_OBJECT_CLASS_VEHICLE);
      tr.vehicle_type = PPD_VEHICLE_TYPE_BUS;
      tr.first_seen = 5 * GST_SECOND;
      tr.last_seen = GstClockTime(t * GST_SECOND);
      tr.world_x = -3.5;
      tr.world_z = z + 10 - (t - 5) * 4;
      ppd_tracks_meta_add_track(tm, &tr);
    }
    if (i == 80 || i == 120) {  // an overtake, growing, then complete
      PpdEvent e = ppdEvent(1, "overtake", 5, i == 80 ? 8 : 10, i == 120);
      ppd_event_add_actor(&e, 42);
      ppd_event_meta_add_event(ppd_buffer_add_event_meta(b), &e);
    }
    if (i == 110)  // a clip announced before the event is complete
      g_signal_emit_by_name(sink, "add-clip", G_GUINT64_CONSTANT(1), "clips/1.webm",
                            G_GUINT64_CONSTANT(0), guint64(15 * GST_SECOND), &accepted);
    ASSERT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
  }
  EXPECT_TRUE(accepted);
  // What ppdevents sends at EOS for an event that ended with the stream.
  GstStructure* s = gst_structure_new("ppd-event", "id", G_TYPE_UINT64, G_GUINT64_CONSTANT(2), "type", G_TYPE_STRING,
                                      "long-stopping", "start", G_TYPE_UINT64, guint64(20 * GST_SECOND), "end",
                                      G_TYPE_UINT64, guint64(30 * GST_SECOND), "cause", G_TYPE_STRING, "none",
                                      "mean-speed", G_TYPE_DOUBLE, 0.0, "start-z", G_TYPE_DOUBLE, 200.0, NULL);
  gst_harness_push_event(h, gst_event_new_custom(GST_EVENT_CUSTOM_DOWNSTREAM, s));
  // EOS returns once the diary has the drive: its id is known by then.
  gst_harness_push_event(h, gst_event_new_eos());
  gint64 drive_id = 0;
  g_object_get(sink, "drive-id", &drive_id, NULL);
  gst_object_unref(sink);
  EXPECT_GT(drive_id, 0);
  gst_harness_teardown(h);

  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  ASSERT_EQ(d.drives().size(), 1u);
  const diary::Drive drive = d.drives()[0];
  EXPECT_EQ(drive.id, drive_id);
  EXPECT_EQ(drive.info.wall_clock, "reference");
  EXPECT_EQ(drive.info.start_wall_ns, int64_t(kWall));
  EXPECT_NE(drive.info.camera_json.find("\"width\":16"), std::string::npos) << drive.info.camera_json;
  EXPECT_NEAR(drive.totals.duration, 30.0, 1e-6);
  EXPECT_NEAR(drive.totals.distance, 200.0, 1e-6);
  EXPECT_NEAR(drive.totals.stopped, 10.0, 1e-6);

  // Every 0.5 s (5 m at 10 m/s comes at the same time): 61 samples.
  const std::vector<diary::TrajectorySample> traj = d.trajectory(drive.id);
  EXPECT_EQ(traj.size(), 61u);
  EXPECT_NEAR(traj.back().odometer, 200.0, 0.01);
  EXPECT_NEAR(traj.back().stopped, 10.0, 0.01);

  const std::vector<diary::Event> events = d.events();
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].type, "overtake");
  EXPECT_TRUE(events[0].complete);
  // Written growing, then complete; or once, complete, when the update
  // came while the first version still waited for the diary's thread.
  EXPECT_GE(events[0].updates, 1);
  EXPECT_LE(events[0].updates, 2);
  EXPECT_EQ(events[0].end_running_ns, int64_t(10 * GST_SECOND));
  EXPECT_EQ(events[0].start_wall_ns, int64_t(kWall + 5 * GST_SECOND));
  EXPECT_EQ(events[0].actors, std::vector<uint64_t>{42});
  ASSERT_EQ(events[0].clips.size(), 1u);
  EXPECT_EQ(events[0].clips[0].path, "clips/1.webm");
  EXPECT_EQ(events[0].clips[0].end_stream_ns, int64_t(15 * GST_SECOND));
  EXPECT_EQ(events[1].type, "long-stopping");
  EXPECT_EQ(events[1].event_id, 2u);
  EXPECT_DOUBLE_EQ(events[1].start_z, 200.0);

  const std::vector<diary::Track> tracks = d.tracks(drive.id);
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracks[0].track_id, 42u);
  EXPECT_EQ(tracks[0].object_class, "vehicle");
  EXPECT_EQ(tracks[0].vehicle_type, "bus");
  EXPECT_GE(tracks[0].samples.size(), 6u);  // its path from 5 s, every 0.5 s
  EXPECT_EQ(d.check(), "ok");
}

TEST(PpdDiarySink, TheTotalsCountEveryFrameToTheLastAndTheFirstIsNoStop) {
  // 2.2 s at 10 m/s, 10 frames a second: the last trajectory sample is at
  // 2.0 s, the drive ends 2 m later; the first frame has no measurement yet
  // (speed 0, not valid), as ppdodometry's first frame: no time stopped.
  const std::string path = tempPath("totals.db");
  GstHarness* h = gst_harness_new_parse(("ppddiarysink location=" + path).c_str());
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
  for (int i = 0; i <= 22; i++) {
    GstBuffer* b = egoBuffer(i / 10.0, 0, i, i == 0 ? 0 : 10);
    if (i == 0) ppd_buffer_get_ego_motion_meta(b)->valid = FALSE;
    ASSERT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
  }
  gst_harness_push_event(h, gst_event_new_eos());
  gst_harness_teardown(h);
  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  ASSERT_EQ(d.drives().size(), 1u);
  const diary::Drive drive = d.drives()[0];
  EXPECT_NEAR(drive.totals.distance, 22.0, 1e-6);
  EXPECT_NEAR(drive.totals.duration, 2.2, 1e-6);
  EXPECT_NEAR(drive.totals.stopped, 0.0, 1e-9);
}

TEST(PpdDiarySink, EachRunIsANewDriveAndTheSystemClockStandsInForAReference) {
  const std::string path = tempPath("diary.db");
  const gint64 before = g_get_real_time() * 1000;
  for (int run = 0; run < 2; run++) {
    GstHarness* h = gst_harness_new_parse(("ppddiarysink location=" + path).c_str());
    gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
    for (int i = 0; i < 10; i++) ASSERT_EQ(gst_harness_push(h, egoBuffer(i / 10.0, 0, i, 10)), GST_FLOW_OK);
    gst_harness_push_event(h, gst_event_new_eos());
    gst_harness_teardown(h);
  }
  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  ASSERT_EQ(d.drives().size(), 2u);
  EXPECT_EQ(d.drives()[1].info.wall_clock, "system");
  EXPECT_GE(d.drives()[1].info.start_wall_ns, before);
  EXPECT_LE(d.drives()[1].info.start_wall_ns, g_get_real_time() * 1000);
}

TEST(PpdDiarySink, TheDriveCarriesItsVehicleAndDriverAndTheCarDefaultsToTheHostName) {
  const std::string path = tempPath("fleet.db");
  for (const std::string& props : {std::string(" vehicle=van-7 driver=Ann"), std::string()}) {
    GstHarness* h = gst_harness_new_parse(("ppddiarysink location=" + path + props).c_str());
    gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
    for (int i = 0; i < 10; i++) ASSERT_EQ(gst_harness_push(h, egoBuffer(i / 10.0, 0, i, 10)), GST_FLOW_OK);
    gst_harness_push_event(h, gst_event_new_eos());
    gst_harness_teardown(h);
  }
  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  const std::vector<diary::Drive> drives = d.drives();
  ASSERT_EQ(drives.size(), 2u);
  EXPECT_EQ(drives[0].info.vehicle, std::optional<std::string>("van-7"));
  EXPECT_EQ(drives[0].info.driver, std::optional<std::string>("Ann"));
  // Neither set: the car is the host's, as ppdmqtt names it; no driver.
  EXPECT_EQ(drives[1].info.vehicle, std::optional<std::string>(g_get_host_name()));
  EXPECT_EQ(drives[1].info.driver, std::nullopt);
}

TEST(PpdDiarySink, TheSourceUriComesFromUpstream) {
  const std::string video = tempPath("in.raw");
  std::ofstream(video) << std::string(16 * 16 * 10, '\x40');
  const std::string path = video.substr(0, video.rfind('/')) + "/diary.db";
  Watched w = play("filesrc location=" + video + " blocksize=256 ! ppddiarysink location=" + path, 30);
  ASSERT_TRUE(w.result.eos) << w.result.error;
  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  ASSERT_EQ(d.drives().size(), 1u);
  EXPECT_EQ(d.drives()[0].info.source_uri, "file://" + video);
}

TEST(PpdDiarySink, StorageFailuresAreWarningsAndThePipelinePlaysToEos) {
  // A location nobody may create (root included), a full diary.
  const std::string full = tempPath("full.db");
  const std::string src = "videotestsrc num-buffers=3000 ! video/x-raw,width=32,height=24,framerate=30/1 ! ";
  for (const std::string& sink : {std::string("ppddiarysink location=/proc/ppd-diary/diary.db"),
                                  "ppddiarysink sample-interval=0.01 commit-interval=0.1 max-size=100000 location=" +
                                      full}) {
    // Ego motion on every buffer, so that the trajectory has to grow.
    GstElement* p = parseLaunch(src + "identity name=ego ! " + sink);
    ASSERT_NE(p, nullptr);
    GstElement* ego = gst_bin_get_by_name(GST_BIN(p), "ego");
    GstPad* pad = gst_element_get_static_pad(ego, "src");
    gst_pad_add_probe(
        pad, GST_PAD_PROBE_TYPE_BUFFER,
        [](GstPad*, GstPadProbeInfo* info, gpointer) -> GstPadProbeReturn {
          GstBuffer* b = gst_buffer_make_writable(GST_PAD_PROBE_INFO_BUFFER(info));
          GST_PAD_PROBE_INFO_DATA(info) = b;
          PpdEgoMotionMeta* m = ppd_buffer_add_ego_motion_meta(b);
          m->z = GST_BUFFER_PTS(b) / 1e8;
          m->speed = 10;
          return GST_PAD_PROBE_OK;
        },
        nullptr, nullptr);
    gst_object_unref(pad);
    gst_object_unref(ego);
    PipelineResult r = runToEos(p, 60);
    gst_object_unref(p);
    EXPECT_TRUE(r.eos) << sink << ": " << r.error;
    EXPECT_TRUE(r.error.empty()) << sink << ": " << r.error;
    EXPECT_FALSE(r.warning.empty()) << sink;
  }
  // The full diary holds what fitted, consistently.
  diary::Diary d(full, diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  EXPECT_EQ(d.drives().size(), 1u);
  EXPECT_LE(fs::file_size(full), 100000u);
}

// Another program holds a new diary file locked past the busy timeout as the
// drive starts (say, ppd-diary creating it): a warning, the drive goes on,
// and the diary is opened at a later commit with the drive and the event that
// came meanwhile. Only the trajectory before that commit is missing.
TEST(PpdDiarySink, ADiaryLockedAtStartIsOpenedLaterWithTheDriveAndItsEvents) {
  const std::string path = tempPath("diary.db");
  sqlite3* locker = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &locker), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(locker, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);

  GstElement* sink = gst_element_factory_make("ppddiarysink", nullptr);
  ASSERT_NE(sink, nullptr);
  g_object_set(sink, "commit-interval", 0.5, "location", path.c_str(), nullptr);
  GstBus* bus = gst_bus_new();
  gst_element_set_bus(sink, bus);
  GstHarness* h = gst_harness_new_with_element(sink, "sink", nullptr);
  gst_object_unref(sink);
  // start() waited out the busy timeout under the lock: now it goes.
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
  ASSERT_EQ(sqlite3_exec(locker, "ROLLBACK", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(locker);
  for (int i = 0; i <= 100; i++) {  // 10 s at 10 m/s
    GstBuffer* b = egoBuffer(i / 10.0, 0, i, 10);
    if (i == 3) {  // before the first commit
      PpdEvent e = ppdEvent(1, "sudden-acceleration", 0.1, 0.3, TRUE);
      ppd_event_meta_add_event(ppd_buffer_add_event_meta(b), &e);
    }
    ASSERT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
  }
  gst_harness_push_event(h, gst_event_new_eos());
  gst_harness_teardown(h);
  std::string warning;
  while (GstMessage* m = gst_bus_pop_filtered(bus, GST_MESSAGE_WARNING)) {
    GError* err = nullptr;
    gst_message_parse_warning(m, &err, nullptr);
    if (warning.empty()) warning = err->message;
    g_error_free(err);
    gst_message_unref(m);
  }
  gst_object_unref(bus);
  EXPECT_NE(warning.find("locked by another program"), std::string::npos) << warning;

  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  ASSERT_EQ(d.drives().size(), 1u);
  const std::vector<diary::Event> events = d.events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].type, "sudden-acceleration");
  EXPECT_EQ(events[0].end_running_ns, int64_t(GST_SECOND * 3 / 10));
  const std::vector<diary::TrajectorySample> traj = d.trajectory(d.drives()[0].id);
  ASSERT_FALSE(traj.empty());
  EXPECT_LE(traj.front().t, 1.0);
  EXPECT_NEAR(traj.back().t, 10.0, 1e-6);
}

// A file that is not a diary this program may write (random bytes, someone
// else's SQLite database, a newer diary) is an error at start naming the
// file and why, and the file is left byte for byte as it was.
TEST(PpdDiarySink, ABadDiaryFileIsAnErrorAtStartAndIsLeftAsItWas) {
  const std::string garbage = tempPath("garbage.db");
  std::ofstream(garbage) << std::string(8192, 'x');
  const std::string foreign = tempPath("foreign.db");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE songs (title TEXT)", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  const std::string newer = tempPath("newer.db");
  { diary::Diary d(newer); }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(newer.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "PRAGMA journal_mode = DELETE; PRAGMA user_version = 99", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  for (const auto& [file, reason] : std::vector<std::pair<std::string, std::string>>{
           {garbage, "not a database"}, {foreign, "not a ppd diary"}, {newer, "newer"}}) {
    std::ifstream in(file, std::ios::binary);
    const std::string before((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    GstElement* p = parseLaunch("videotestsrc num-buffers=30 ! ppddiarysink location=" + file);
    ASSERT_NE(p, nullptr);
    const PipelineResult r = runToEos(p, 20);
    gst_object_unref(p);
    EXPECT_FALSE(r.eos) << file;
    EXPECT_NE(r.error.find("\"" + file + "\""), std::string::npos) << r.error;
    EXPECT_NE(r.error.find(reason), std::string::npos) << r.error;
    std::ifstream again(file, std::ios::binary);
    const std::string after((std::istreambuf_iterator<char>(again)), std::istreambuf_iterator<char>());
    EXPECT_TRUE(after == before) << file << " was changed";
  }
}


namespace {

// Runs a command; its standard output and exit status.
std::string run(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = pclose(p);
  status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

}  // namespace

TEST(PpdDiarySink, ARenderedDrivesEventsAndTheirClipsEndUpInTheDiary) {
  const std::string path = tempPath("diary.db");
  const std::string folder = fs::path(path).parent_path().string();
  const std::string truth = folder + "/drive.json";
  Watched w = play("ppdsimsrc scenario=sudden-acceleration seed=2 ground-truth=" + truth +
                       " ! video/x-raw,format=I420,width=640,height=360,framerate=30/1 "
                   "! ppdodometry fx=554.256 fy=554.256 camera-height=1.4 ! ppdevents ! ppddiarysink location=" +
                       path + " clip-folder=" + folder + "/clips",
                   280);
  ASSERT_TRUE(w.result.eos) << w.result.error;
  EXPECT_TRUE(w.result.warning.empty()) << w.result.warning;
  ASSERT_FALSE(w.events.empty()) << "ppdevents found nothing in the drive";
  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  std::map<guint64, std::string> stored;
  for (const diary::Event& e : d.events()) stored.emplace(e.event_id, e.type);
  EXPECT_EQ(stored, w.events);
  const diary::Drive drive = d.drives().at(0);
  EXPECT_GT(drive.totals.distance, 50);
  EXPECT_GT(d.trajectory(drive.id).size(), 10u);

  // Every event has one clip (a rewritten clip updates its row), stored
  // relative to the diary's folder, that plays from the pre-roll before
  // the event to the post-roll after it, cut only by the drive's start or
  // end. The drive starts at stream time 0; its last frame starts at
  // `duration` (the frame intervals summed).
  constexpr double kRoll = 5.0, kFrame = 1.0 / 30;
  for (const diary::Event& e : d.events()) {
    ASSERT_EQ(e.clips.size(), 1u) << "event " << e.event_id;
    const diary::Clip& c = e.clips[0];
    EXPECT_EQ(c.path.rfind("clips/", 0), 0u) << c.path;
    const std::string file = folder + "/" + c.path;
    ASSERT_TRUE(fs::exists(file)) << file;
    const double want_start = std::max(0.0, e.start_stream_ns / 1e9 - kRoll);
    const double want_end = std::min(drive.totals.duration, e.end_stream_ns / 1e9 + kRoll);
    const double clip_start = c.start_stream_ns / 1e9, clip_end = c.end_stream_ns / 1e9;
    EXPECT_LE(clip_start, want_start + 1e-3) << c.path;
    EXPECT_GE(clip_end, want_end) << c.path;
    const DecodedClip dec = decodeClip(file);
    ASSERT_TRUE(dec.eos) << file << ": " << dec.error;
    const double decoded = (dec.end - dec.first) / 1e9;
    std::printf("event %ju %s %.2f-%.2f s: clip %s %.2f-%.2f s, decoded %ju frames, %.2f s\n",
                std::uintmax_t(e.event_id), e.type.c_str(), e.start_stream_ns / 1e9, e.end_stream_ns / 1e9,
                c.path.c_str(), clip_start, clip_end, std::uintmax_t(dec.frames), decoded);
    EXPECT_GE(decoded, want_end - want_start) << file;
    EXPECT_NEAR(decoded, clip_end - clip_start, 2 * kFrame) << file;
    EXPECT_NEAR(double(dec.frames), decoded / kFrame, 2) << file;
  }

  // ppd-eval-diary (the main job's check) agrees: the ground-truth event is
  // recognised with a clip that covers it. The summary is held to 5 % here:
  // on this 14 s drive the odometry's stop ends 4 frames late, 3.6 % of the
  // 3.7 s stopped.
  const char* eval = std::getenv("PPD_EVAL_DIARY");
  ASSERT_NE(eval, nullptr) << "PPD_EVAL_DIARY (the ppd-eval-diary tool) is not set";
  int status = -1;
  const std::string check = std::string(eval) + " " + path + " " + truth + " --tolerance 0.05";
  std::string out = run(check, status);
  std::printf("%s", out.c_str());
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("1 of 1 ground-truth events recognised, 1 with a clip that covers them"), std::string::npos) << out;
  // A clip gone from the folder, or a tighter summary tolerance than the
  // drive meets, fails the check.
  out = run(std::string(eval) + " " + path + " " + truth + " --tolerance 0.001", status);
  EXPECT_EQ(status, 1) << out;
  EXPECT_NE(out.find("FAIL"), std::string::npos) << out;
  fs::remove(folder + "/" + d.events().at(0).clips.at(0).path);
  out = run(check, status);
  EXPECT_EQ(status, 1) << out;
}

TEST(PpdDiarySink, KillNineMidDriveKeepsEveryCommittedEvent) {
  const std::string path = tempPath("diary.db");
  // Three sudden accelerations one after the other: the first is found long
  // before the drive ends.
  const std::string pipeline =
      "ppdsimsrc scenario=sudden-acceleration,sudden-acceleration,sudden-acceleration,cruise seed=3 "
      "! video/x-raw,format=I420,width=640,height=360 ! ppdodometry fx=554.256 fy=554.256 camera-height=1.4 "
      "! ppdevents ! ppddiarysink commit-interval=0.5 location=" + path;
  gchar** argv = nullptr;
  ASSERT_TRUE(g_shell_parse_argv(("gst-launch-1.0 -q " + pipeline).c_str(), nullptr, &argv, nullptr));
  GPid pid = 0;
  GError* err = nullptr;
  // gst-launch-1.0 is not instrumented; under the sanitizers it loads our
  // instrumented plugin only with their runtimes preloaded (its own leaks
  // are not ours).
  gchar** envp = g_get_environ();
  if (const char* preload = g_getenv("PPD_SANITIZER_PRELOAD")) {
    envp = g_environ_setenv(envp, "LD_PRELOAD", preload, TRUE);
    envp = g_environ_setenv(envp, "ASAN_OPTIONS", "detect_leaks=0:abort_on_error=1", TRUE);
  }
  const gboolean spawned = g_spawn_async(nullptr, argv, envp,
                                         GSpawnFlags(G_SPAWN_SEARCH_PATH | G_SPAWN_DO_NOT_REAP_CHILD |
                                                     G_SPAWN_STDOUT_TO_DEV_NULL),
                                         nullptr, nullptr, &pid, &err);
  g_strfreev(argv);
  g_strfreev(envp);
  ASSERT_TRUE(spawned) << (err ? err->message : "");

  // Poll the diary read-only, as a viewer would, until an event is in.
  std::set<uint64_t> seen;
  double trajectory_end = 0;
  bool exited = false;
  const gint64 deadline = g_get_monotonic_time() + 240 * G_USEC_PER_SEC;
  while (seen.empty() && g_get_monotonic_time() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    g_usleep(100000);
    try {
      diary::Diary reader(path, diary::Diary::Mode::ReadOnly);
      for (const diary::Event& e : reader.events()) seen.insert(e.event_id);
      for (const diary::Drive& dr : reader.drives()) {
        const auto t = reader.trajectory(dr.id);
        if (!t.empty()) trajectory_end = t.back().t;
      }
    } catch (const diary::DiaryError&) {
      // Not created yet.
    }
  }
  ASSERT_FALSE(exited) << "the pipeline ended before its first event was committed";
  kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  g_spawn_close_pid(pid);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_FALSE(seen.empty()) << "no event committed within the deadline";

  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  std::set<uint64_t> kept;
  for (const diary::Event& e : d.events()) kept.insert(e.event_id);
  for (uint64_t id : seen) EXPECT_TRUE(kept.count(id)) << "event " << id << " lost";
  ASSERT_EQ(d.drives().size(), 1u);
  const auto traj = d.trajectory(d.drives()[0].id);
  ASSERT_FALSE(traj.empty());
  EXPECT_GE(traj.back().t, trajectory_end);
}

namespace {

struct Truth {
  double duration = 0, distance = 0, stopped = 0;
  std::map<std::string, int> events;
};

// The figures of a drive straight from the simulator, by the definitions of
// docs/diary.md: each frame's interval to the next is stopped when its speed
// is below 0.5 m/s; the distance is the length travelled.
Truth groundTruth(sim::Drive& drive) {
  Truth t;
  const sim::FrameState first = drive.frame(0);
  double last_t = first.t, last_speed = first.ego.speed;
  for (long long n = 1; n < drive.frameCount(); n++) {
    const sim::FrameState& f = drive.frame(n);
    const double dt = f.t - last_t;
    t.duration += dt;
    if (last_speed < 0.5) t.stopped += dt;
    last_t = f.t;
    last_speed = f.ego.speed;
    t.distance = f.ego.distance - first.ego.distance;
  }
  for (const sim::LabelledEvent& e : drive.events()) t.events[e.type]++;
  return t;
}

}  // namespace

TEST(PpdDiarySink, SummaryMatchesTheSimulatorsGroundTruth) {
  // A drive of the scenario library's chapters with stops, passes and a
  // sudden stop, its ego motion and tracks as the simulator knows them.
  const std::vector<std::string> chapters = {scenario("sudden-stop-vehicle"), scenario("overtake"),
                                             scenario("long-stopping"), scenario("sudden-acceleration"),
                                             scenario("overtaken"), scenario("cruise")};
  // The events are the ground truth's, fed as ppdevents would report
  // them: the diary's figures do not depend on the recogniser's accuracy.
  const uint64_t seed = 1;
  sim::Drive observed = sim::Drive::sequence(chapters, seed);
  observed.setFps(10);
  ev::NoiseModel exact;
  exact.enabled = false;
  const ev::ObservedClip clip = ev::observe(observed, exact, seed, "summary");
  sim::Drive truth_drive = sim::Drive::sequence(chapters, seed);
  truth_drive.setFps(10);
  const Truth truth = groundTruth(truth_drive);

  const std::string path = tempPath("diary.db");
  std::vector<sim::LabelledEvent> events = truth_drive.events();
  std::sort(events.begin(), events.end(), [](const auto& a, const auto& b) { return a.t_end < b.t_end; });
  feedWithEvents("ppddiarysink location=" + path, clip.frames, events);
  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  const diary::Summary s = d.summary();
  std::printf("ground truth: %.1f s, %.1f m, %.1f s stopped, %zu events; diary: %.1f s, %.1f m, %.1f s stopped, "
              "%d events\n",
              truth.duration, truth.distance, truth.stopped, truth_drive.events().size(), s.duration, s.distance,
              s.stopped, s.events);
  EXPECT_NEAR(s.duration, truth.duration, 0.02 * truth.duration);
  EXPECT_NEAR(s.distance, truth.distance, 0.02 * truth.distance);
  EXPECT_NEAR(s.stopped, truth.stopped, 0.02 * truth.stopped);
  EXPECT_NEAR(s.driving(), truth.duration - truth.stopped, 0.02 * (truth.duration - truth.stopped));
  ASSERT_GT(truth.stopped, 10);  // the drive does stop
  // Every event is in the diary, once, with its type.
  EXPECT_EQ(std::size_t(s.events), events.size());
  for (const diary::Event& e : d.events()) {
    ASSERT_LE(e.event_id, events.size());
    const sim::LabelledEvent& want = events[e.event_id - 1];
    EXPECT_EQ(e.type, want.type);
    EXPECT_EQ(e.start_running_ns, int64_t(want.t_start * GST_SECOND)) << e.type;
    EXPECT_EQ(e.end_running_ns, int64_t(want.t_end * GST_SECOND)) << e.type;
  }
  for (const auto& [type, n] : truth.events) {
    const auto it = s.by_type.find(type);
    EXPECT_EQ(it == s.by_type.end() ? 0 : it->second, n) << type;
  }
  EXPECT_NEAR(s.perHour(), truth_drive.events().size() / (truth.duration / 3600), 0.02 * s.perHour());
}

TEST(PpdDiarySink, AnHourOfSimulatedDrivingStaysUnderTwoMegabytes) {
  // An hour of the library's scenarios at random, ego motion from the
  // simulator at 30 frames a second (the sink samples by time and distance,
  // so the frame rate does not change the size; the default sampling).
  const std::vector<std::string> library = sim::libraryScenarios({sourceRoot() + "/scenarios"});
  sim::Drive drive = sim::Drive::random(library, 11, 3600);
  const std::string path = tempPath("hour.db");
  GstHarness* h = gst_harness_new_parse(("ppddiarysink location=" + path).c_str());
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=30/1");
  double max_speed = 0;
  for (long long n = 0; n < drive.frameCount(); n++) {
    const sim::FrameState& f = drive.frame(n);
    GstBuffer* b = egoBuffer(f.t, f.ego.pose.x, f.ego.pose.z, f.ego.speed);
    ppd_buffer_get_ego_motion_meta(b)->yaw = f.ego.pose.heading;
    max_speed = std::max(max_speed, f.ego.speed);
    ASSERT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
  }
  gst_harness_push_event(h, gst_event_new_eos());
  gst_harness_teardown(h);
  { diary::Diary checkpoint(path); }  // the last close folds the WAL into the file
  diary::Diary d(path, diary::Diary::Mode::ReadOnly);
  const diary::Drive dr = d.drives().at(0);
  const auto bytes = fs::file_size(path);
  std::printf("one simulated hour: %.0f s, %.1f km (top speed %.1f m/s), %zu samples, %ju bytes\n",
              dr.totals.duration, dr.totals.distance / 1000, max_speed, d.trajectory(dr.id).size(),
              std::uintmax_t(bytes));
  EXPECT_NEAR(dr.totals.duration, drive.duration(), 0.5);  // frame intervals: chapter joins may skip a few
  EXPECT_GE(dr.totals.duration, 3600);
  EXPECT_LT(bytes, 2u * 1024 * 1024);
}


namespace {

// What the command tests start from: the two tools, and a diary of one
// drive with a stop for a vehicle (the stop's clip, its events posted).
struct CommandSetUp {
  std::string tool, train, path;
  ev::ObservedClip clip;
  std::map<guint64, std::string> posted;
};

CommandSetUp commandSetUp() {
  CommandSetUp c;
  const char* tool = std::getenv("PPD_DIARY");
  const char* train = std::getenv("PPD_TRAIN");
  if (!tool || !train) {
    ADD_FAILURE() << "PPD_DIARY and PPD_TRAIN (the ppd-diary and ppd-train tools) are not set";
    return c;
  }
  c.tool = tool;
  c.train = train;
  c.clip = ev::observeScenario(scenario("sudden-stop-vehicle"), 7, ev::NoiseModel(), 10);
  c.path = tempPath("diary.db");
  c.posted = feed("ppdevents ! ppddiarysink location=" + c.path, c.clip.frames);
  return c;
}

}  // namespace

TEST(PpdDiaryCommand, ListsSearchesSummarisesExportsAndTeaches) {
  const CommandSetUp c = commandSetUp();
  ASSERT_FALSE(c.posted.empty());
  const std::string& path = c.path;
  const std::map<guint64, std::string>& posted = c.posted;
  const ev::ObservedClip& clip = c.clip;
  const std::string diary = c.tool + " ";
  const std::string train = c.train;
  int rc = -1;

  std::string out = run(diary + "list " + path, rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(out.find("sudden-stop-vehicle"), std::string::npos) << out;
  EXPECT_NE(out.find("cause vehicle"), std::string::npos) << out;

  out = run(diary + "search " + path + " --type sudden-stop-vehicle --min-speed 1", rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(out.find("sudden-stop-vehicle"), std::string::npos) << out;
  out = run(diary + "search " + path + " --type overtake", rc);
  EXPECT_NE(out.find("no events"), std::string::npos) << out;
  out = run(diary + "search " + path + " --near 5000,5000 --radius 10", rc);
  EXPECT_NE(out.find("no events"), std::string::npos) << out;
  out = run(diary + "search " + path + " --from 2000-01-01 --to 2100-01-01Z", rc);
  EXPECT_NE(out.find("sudden-stop-vehicle"), std::string::npos) << out;
  out = run(diary + "search " + path + " --to 2000-01-01", rc);
  EXPECT_NE(out.find("no events"), std::string::npos) << out;

  out = run(diary + "summary " + path, rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(out.find("overall: 1 drive"), std::string::npos) << out;
  EXPECT_NE(out.find("per 100 km"), std::string::npos) << out;

  out = run(diary + "export " + path + " --format json", rc);
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(Json::parse(out).size(), posted.size());
  out = run(diary + "export " + path + " --format csv", rc);
  EXPECT_EQ(out.rfind("drive,id,type,", 0), 0u) << out;
  out = run(diary + "export " + path + " --format geojson", rc);
  EXPECT_EQ(Json::parse(out).find("type")->asString(), "FeatureCollection");
  run(diary + "export " + path + " --format xml 2>/dev/null", rc);
  EXPECT_EQ(rc, 1);
  run(diary + "frobnicate " + path + " 2>/dev/null", rc);
  EXPECT_EQ(rc, 2);
  run(diary + "list /nonexistent/diary.db 2>/dev/null", rc);
  EXPECT_EQ(rc, 1);

  // teach: a marked interval of the drive becomes a label ppd-train takes.
  const ev::LabelledInterval& l = clip.labels.at(0);
  const std::string labels = path.substr(0, path.rfind('/')) + "/labels.json";
  char interval[128];
  std::snprintf(interval, sizeof interval, " --from %.2f --to %.2f", l.start, l.end);
  out = run(diary + "teach " + path + " --drive 1 --event hard-braking --output " + labels + interval, rc);
  ASSERT_EQ(rc, 0) << out;
  const Json label = Json::parse([&] {
    std::ifstream in(labels);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }());
  ASSERT_EQ(label.size(), 1u);
  EXPECT_EQ(label.asArray()[0].find("event")->asString(), "hard-braking");
  const std::string model = path.substr(0, path.rfind('/')) + "/taught.json";
  out = run(train + " --model " + sourceRoot() + "/models/events-default.json --output " + model + " " +
                labels,
            rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("hard-braking"), std::string::npos) << out;
}

namespace {

std::string bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::vector<std::string> filesIn(const std::string& folder) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(folder)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

// Issue 27's command-line faults: numbers and dates read strictly with an
// error naming the option, no export or label written over a database, a
// refused command leaving no file behind, and the trainer never writing
// over the bundled model unasked. `timeout` turns the old spin of
// `--fps -1` into a failure instead of a hang.
TEST(PpdDiaryCommand, RefusesWhatItCannotMeanAndNeverWritesOverADiary) {
  const CommandSetUp c = commandSetUp();
  ASSERT_FALSE(c.posted.empty());
  const std::string& path = c.path;
  const std::string& train = c.train;
  const std::string folder = fs::path(path).parent_path().string();
  { diary::Diary fold(path); }  // the WAL folded in: the file alone is the diary
  const std::string diary = "timeout 20 " + c.tool + " ";
  const std::string before = bytesOf(path);
  int rc = -1;

  // An export never replaces the diary, nor any other SQLite database.
  std::string out = run(diary + "export " + path + " --format json --output " + path + " 2>&1", rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("will not write over the diary"), std::string::npos) << out;
  const std::string other = folder + "/other.db";
  { diary::Diary make(other); }
  const std::string other_before = bytesOf(other);
  out = run(diary + "export " + path + " --format csv --output " + other + " 2>&1", rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_TRUE(bytesOf(other) == other_before);
  out = run(diary + "export " + path + " --format json --output " + folder + "/events.json 2>&1", rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_EQ(Json::parse(bytesOf(folder + "/events.json")).isArray(), true);

  // Every number and date strictly, the option named.
  struct Refusal {
    std::string args, says;
  };
  const std::string teach = "teach " + path + " --event x --output " + folder + "/l.json --from 1 --to 2 ";
  for (const Refusal& r : std::vector<Refusal>{
           {teach + "--drive 1 --fps -1", "--fps"},
           {teach + "--drive 1 --fps 0", "--fps"},
           {teach + "--drive 1.7", "--drive"},
           {teach + "--drive 1e30", "--drive"},
           {teach + "--drive 1 --margin -3", "--margin"},
           {"search " + path + " --from 2026-02-30", "no such date"},
           {"search " + path + " --from 2026-04-31T10:00", "no such date"},
           {"search " + path + " --from @1e300", "--from"},
           {"search " + path + " --to @nan", "--to"},
           {"search " + path + " --near 0,0 --radius -5", "--radius takes a distance"},
           {"search " + path + " --min-speed -1", "--min-speed"},
           {"serve " + path + " --port 80.5", "--port"},
       }) {
    out = run(diary + r.args + " 2>&1", rc);
    EXPECT_EQ(rc, 1) << r.args << ": " << out;
    EXPECT_NE(out.find(r.says), std::string::npos) << r.args << ": " << out;
  }
  EXPECT_FALSE(fs::exists(folder + "/l.json"));

  // A folder for the diary says so.
  out = run(diary + "list " + folder + " 2>&1", rc);
  EXPECT_EQ(rc, 1);
  EXPECT_NE(out.find("is a folder"), std::string::npos) << out;

  // teach twice into one labels file: two trajectory files, the first one
  // left as the first label wrote it; a refused teach leaves no file.
  const std::string labels = folder + "/marks.json";
  out = run(diary + "teach " + path + " --drive 1 --event a --from 1 --to 3 --output " + labels + " 2>&1", rc);
  ASSERT_EQ(rc, 0) << out;
  const Json first = Json::parse(bytesOf(labels));
  const std::string first_traj = folder + "/" + first.asArray()[0].find("trajectories")->asString();
  const std::string first_bytes = bytesOf(first_traj);
  ASSERT_FALSE(first_bytes.empty());
  out = run(diary + "teach " + path + " --drive 1 --event b --from 4 --to 6 --output " + labels + " 2>&1", rc);
  ASSERT_EQ(rc, 0) << out;
  const Json both = Json::parse(bytesOf(labels));
  ASSERT_EQ(both.size(), 2u);
  EXPECT_NE(both.asArray()[1].find("trajectories")->asString(), both.asArray()[0].find("trajectories")->asString());
  EXPECT_TRUE(bytesOf(first_traj) == first_bytes) << "the first label's trajectory was rewritten";
  const std::vector<std::string> files = filesIn(folder);
  out = run(diary + "teach " + path + " --drive 1 --event c --from 1 --to 3 --output " + path + " 2>&1", rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_EQ(filesIn(folder), files) << "a refused teach left a file";
  EXPECT_TRUE(bytesOf(path) == before) << "the diary changed";

  // The trainer: no model and no output is refused (it would have written
  // over the bundled model); a --model that does not exist yet starts from
  // the bundled one, as teach's hint says.
  const std::string bundled = sourceRoot() + "/models/events-default.json";
  const std::string bundled_before = bytesOf(bundled);
  out = run(train + " " + labels + " 2>&1", rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("--output"), std::string::npos) << out;
  EXPECT_TRUE(bytesOf(bundled) == bundled_before) << "the bundled model was written over";
  const std::string mine = folder + "/my-events.json";
  out = run(train + " --model " + mine + " " + labels + " 2>&1", rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(fs::exists(mine)) << out;
  EXPECT_TRUE(bytesOf(bundled) == bundled_before);
}
