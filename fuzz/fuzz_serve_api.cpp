// tools/serve/api.cpp: the viewer's HTTP API as `ppd-diary serve` calls it.
// The input is a request target after "/api" ("/events?type=overtake&from=1"):
// the query is decoded by libsoup's soup_form_decode, as SoupServer does
// before it calls the handler, and turned into QueryParams the way
// server.cpp's handler does; then DiaryApi::get answers it from a small
// diary made once per process. A bad request must be refused with ApiError
// 400 or 404; an answer must be JSON.
#include "fuzz_common.hpp"

#include "serve/api.hpp"
#include "serve/clip_files.hpp"

#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"

#include <libsoup/soup.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

namespace {

namespace fs = std::filesystem;
using namespace ppd::diary;

constexpr int64_t kSecond = 1000000000;

struct Fixture {
  fs::path dir;
  std::unique_ptr<Diary> diary;
  std::unique_ptr<ppd::serve::ClipFolder> clips;
  std::unique_ptr<ppd::serve::DiaryApi> api;
};

Fixture* fixture = nullptr;

void removeFixture() {
  if (!fixture) return;
  fixture->api.reset();
  fixture->diary.reset();
  std::error_code ec;
  fs::remove_all(fixture->dir, ec);
}

Event event(int64_t drive, uint64_t id, const char* type, double start, double end, double speed, double z) {
  Event e;
  e.drive_id = drive;
  e.event_id = id;
  e.type = type;
  e.complete = true;
  e.start_running_ns = e.start_stream_ns = int64_t(start * kSecond);
  e.end_running_ns = e.end_stream_ns = int64_t(end * kSecond);
  e.confidence = 0.8;
  e.cause = id % 2 ? "vehicle" : "";
  e.mean_speed = speed;
  e.distance = speed * (end - start);
  e.start_z = z;
  e.end_z = z + e.distance;
  e.end_x = 1.5;
  e.actors = {uint64_t(id + 10)};
  return e;
}

// Two drives with a trajectory, events of three types, a track per event and
// clips inside and outside the clip folder: every route has rows to answer.
void makeFixture() {
  const char* tmp = std::getenv("TMPDIR");
  std::string templ = std::string(tmp && *tmp ? tmp : "/tmp") + "/ppd-fuzz-serve-XXXXXX";
  if (!mkdtemp(templ.data())) {
    std::perror("ppd fuzz: mkdtemp");
    std::abort();
  }
  fixture = new Fixture;
  fixture->dir = templ;
  std::atexit(removeFixture);
  fs::create_directories(fixture->dir / "clips");
  std::ofstream(fixture->dir / "clips" / "drive1-event1.webm") << "not really video";
  const std::string db = (fixture->dir / "diary.db").string();
  {
    Diary d(db);
    for (int n = 0; n < 2; n++) {
      DriveInfo info;
      info.source_uri = "file:///drive" + std::to_string(n + 1) + ".mp4";
      info.start_wall_ns = (1700000000 + n * 86400) * kSecond;
      const int64_t drive = d.beginDrive(info);
      for (int i = 0; i < 50; i++) {
        TrajectorySample s;
        s.t = i * 0.5;
        s.z = i * 5.0;
        s.speed = 10;
        s.odometer = s.z;
        d.addSample(drive, s);
      }
      DriveTotals totals;
      totals.duration = 25;
      totals.distance = 250;
      d.setTotals(drive, totals);
      const char* types[] = {"overtake", "sudden-stop", "long-stopping"};
      for (uint64_t id = 1; id <= 3; id++) {
        const Event e = event(drive, id, types[id - 1], id * 5.0, id * 5.0 + 3, 10 - 3.0 * double(id), id * 50.0);
        Track t;
        t.track_id = id + 10;
        t.object_class = "vehicle";
        t.vehicle_type = "car";
        t.first_seen_ns = e.start_running_ns;
        t.last_seen_ns = e.end_running_ns;
        t.samples = {{id * 5.0, 3.0, id * 50.0 + 10}, {id * 5.0 + 3, 2.0, id * 50.0 + 20}};
        d.putEvent(e, {t});
        Clip c;
        c.path = id == 1 ? "clips/drive1-event1.webm" : "/elsewhere/clip.webm";
        c.start_stream_ns = e.start_stream_ns - kSecond;
        c.end_stream_ns = e.end_stream_ns + kSecond;
        d.addClip(drive, id, c);
      }
      d.commit();
    }
  }
  fixture->diary = std::make_unique<Diary>(db, Diary::Mode::ReadOnly);
  fixture->clips = std::make_unique<ppd::serve::ClipFolder>((fixture->dir / "clips").string());
  fixture->api = std::make_unique<ppd::serve::DiaryApi>(*fixture->diary, *fixture->clips, fixture->dir.string());
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  makeFixture();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (!fixture) makeFixture();
  // A request line holds no NUL; libsoup would refuse it before any handler.
  const std::string target(reinterpret_cast<const char*>(data), size);
  if (target.find('\0') != std::string::npos) return 0;
  const std::size_t question = target.find('?');
  const std::string path = target.substr(0, question);
  ppd::serve::QueryParams query;
  if (question != std::string::npos) {
    GHashTable* form = soup_form_decode(target.c_str() + question + 1);
    GHashTableIter it;
    gpointer key, value;
    g_hash_table_iter_init(&it, form);
    while (g_hash_table_iter_next(&it, &key, &value))
      query[static_cast<const char*>(key)] = value ? static_cast<const char*>(value) : "";
    g_hash_table_unref(form);
  }
  std::string body;
  try {
    body = fixture->api->get(path, query);
  } catch (const ppd::serve::ApiError& e) {
    FUZZ_CHECK(e.status() == 400 || e.status() == 404, "status %d: %s", e.status(), e.what());
    return 0;
  }
  try {
    (void)ppd::Json::parse(body);
  } catch (const ppd::JsonError& e) {
    FUZZ_CHECK(false, "the answer is not JSON: %s\n%.2000s", e.what(), body.c_str());
  }
  return 0;
}
