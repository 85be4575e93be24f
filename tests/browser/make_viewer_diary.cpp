// The diary the browser test opens: three drives on two days written with
// lib/diary (a drive of two minutes that turns, stops hard for a
// pedestrian, waits and pulls away; a short second one; the next day's, of
// three minutes), the recogniser's event types, names a user taught that are
// markup, and real VP8/WebM clips made with GStreamer for three events,
// registered with their stream times as the clip recorder would, and one
// registered clip whose file is missing. Prints the diary's path.
//
//   ppd-test-viewer-diary DIR     -> DIR/diary.db, DIR/clips/*.webm
#include "ppd/diary/diary.hpp"

#include <gst/gst.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using namespace ppd::diary;
namespace fs = std::filesystem;

namespace {

constexpr int64_t kSecond = 1000000000;
// 2025-12-06 08:13:20 UTC at running time 0.
constexpr int64_t kWallStart = 1765008800LL * kSecond;

// Speed of drive 1 (m/s) at running time t: away, cruise, a hard stop for a
// pedestrian at 47-52 s (4.8 m/s² from 49 s: hard enough for the
// recogniser's hard-braking, so that a false alarm there teaches it),
// standing until 70 s, a sharp pull-away, cruise.
double speedAt(double t) {
  if (t < 10) return 1.2 * t;
  if (t < 49) return 12;
  if (t < 51.5) return 12 * (51.5 - t) / 2.5;
  if (t < 52) return 0;
  if (t < 70) return 0;
  if (t < 76) return 14 * (t - 70) / 6;
  return 14;
}

// Heading (rad, positive turns right): a right turn at 30-45 s and back
// left at 90-100 s, so the map has a shape.
double yawAt(double t) {
  if (t < 30) return 0;
  if (t < 45) return (t - 30) / 15 * M_PI / 2;
  if (t < 90) return M_PI / 2;
  if (t < 100) return M_PI / 2 - (t - 90) / 10 * M_PI / 2;
  return 0;
}

struct Pose {
  double t, x, z, yaw, speed, odometer, stopped;
};

std::vector<Pose> integrate(double duration, double (*speed)(double), double (*yaw)(double)) {
  std::vector<Pose> out;
  Pose p{0, 0, 0, 0, 0, 0, 0};
  const double dt = 0.1;
  for (int i = 0; p.t <= duration + 1e-9; i++) {
    p.speed = speed(p.t);
    p.yaw = yaw(p.t);
    if (i % 5 == 0) out.push_back(p);  // a sample every 0.5 s, as the sink keeps
    p.x += p.speed * std::sin(p.yaw) * dt;
    p.z += p.speed * std::cos(p.yaw) * dt;
    p.odometer += p.speed * dt;
    if (p.speed < 0.5) p.stopped += dt;
    p.t += dt;
  }
  return out;
}

const Pose& at(const std::vector<Pose>& poses, double t) {
  std::size_t i = 0;
  while (i + 1 < poses.size() && poses[i + 1].t <= t + 1e-9) i++;
  return poses[i];
}

Event event(int64_t drive, uint64_t id, const std::string& type, double start, double end,
            const std::vector<Pose>& poses) {
  const Pose& a = at(poses, start);
  const Pose& b = at(poses, end);
  Event e;
  e.drive_id = drive;
  e.event_id = id;
  e.type = type;
  e.complete = true;
  e.start_running_ns = e.start_stream_ns = int64_t(start * kSecond);
  e.end_running_ns = e.end_stream_ns = int64_t(end * kSecond);
  e.confidence = 0.86;
  e.cause = "none";
  e.distance = b.odometer - a.odometer;
  e.mean_speed = e.distance / (end - start);
  e.start_x = a.x;
  e.start_z = a.z;
  e.end_x = b.x;
  e.end_z = b.z;
  return e;
}

int64_t writeDrive(Diary& d, int64_t wall_start, const std::vector<Pose>& poses, const std::string& uri) {
  DriveInfo info;
  info.source_uri = uri;
  info.start_wall_ns = wall_start;
  info.wall_clock = "reference";
  info.camera_json = "{\"width\":1280,\"height\":720}";
  const int64_t id = d.beginDrive(info);
  for (const Pose& p : poses) d.addSample(id, {p.t, p.x, p.z, p.yaw, p.speed, p.odometer, p.stopped});
  d.setTotals(id, {poses.back().t, poses.back().odometer, poses.back().stopped});
  d.commit();
  return id;
}

// `seconds` of test video with a moving pattern (videotestsrc properties) and a
// keyframe every second.
bool makeClip(const fs::path& file, int seconds, const char* pattern = "ball") {
  const int fps = 15;
  const std::string launch = "videotestsrc pattern=" + std::string(pattern) + " num-buffers=" + std::to_string(seconds * fps) +
                             " ! video/x-raw,width=320,height=180,framerate=" + std::to_string(fps) +
                             "/1 ! videoconvert ! vp8enc deadline=1 keyframe-max-dist=" + std::to_string(fps) +
                             " ! webmmux ! filesink location=\"" + file.string() + "\"";
  GError* error = nullptr;
  GstElement* pipeline = gst_parse_launch(launch.c_str(), &error);
  if (!pipeline) {
    std::fprintf(stderr, "ppd-test-viewer-diary: %s\n", error ? error->message : "cannot make the clip pipeline");
    g_clear_error(&error);
    return false;
  }
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(pipeline);
  GstMessage* msg = gst_bus_timed_pop_filtered(bus, 60 * GST_SECOND,
                                               GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  bool ok = msg && GST_MESSAGE_TYPE(msg) == GST_MESSAGE_EOS;
  if (msg && !ok) {
    gst_message_parse_error(msg, &error, nullptr);
    std::fprintf(stderr, "ppd-test-viewer-diary: %s: %s\n", file.c_str(), error->message);
    g_clear_error(&error);
  }
  if (!msg) std::fprintf(stderr, "ppd-test-viewer-diary: %s timed out\n", file.c_str());
  if (msg) gst_message_unref(msg);
  gst_object_unref(bus);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(pipeline);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  if (argc != 2) {
    std::fprintf(stderr, "usage: ppd-test-viewer-diary DIR\n");
    return 2;
  }
  const fs::path dir = argv[1];
  fs::create_directories(dir / "clips");
  const fs::path db = dir / "diary.db";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);

  Diary d(db.string());
  const std::vector<Pose> one = integrate(120, speedAt, yawAt);
  const int64_t first = writeDrive(d, kWallStart, one, "file:///home/driver/dashcam/2025-12-06-0813.mp4");

  Event overtake = event(first, 1, "overtake", 20, 26, one);
  overtake.actors = {7};
  Track car;
  car.track_id = 7;
  car.object_class = "vehicle";
  car.vehicle_type = "car";
  for (double t = 18; t <= 27; t += 0.5) {
    const Pose& p = at(one, t);
    car.samples.push_back({t, p.x + 3.5, p.z + (t - 22) * 2.5});
  }
  d.putEvent(overtake, {car});

  Event stop = event(first, 2, "sudden-stop-pedestrian", 47, 52, one);
  stop.cause = "pedestrian";
  stop.stop_distance = stop.distance;
  stop.peak_deceleration = 4.8;
  stop.actors = {8};
  Track walker;
  walker.track_id = 8;
  walker.object_class = "pedestrian";
  walker.vehicle_type = "none";
  const Pose& stand = at(one, 52);
  for (double t = 44; t <= 56; t += 0.5)
    walker.samples.push_back({t, stand.x + 6 - (t - 44) * 0.8, stand.z + 9});
  d.putEvent(stop, {walker});

  d.putEvent(event(first, 3, "long-stopping", 52, 70, one));
  d.putEvent(event(first, 4, "sudden-acceleration", 70, 76, one));
  // Names a user taught (ppd-diary teach): markup, which must show as text.
  d.putEvent(event(first, 5, "<script>window.__ppdInjected=1</script>", 100, 104, one));
  d.putEvent(event(first, 6, "<img src=x onerror=\"window.__ppdInjected=2\">", 108, 112, one));

  const std::vector<Pose> two = integrate(
      60, [](double t) { return t < 5 ? 3.0 * t : 15.0; }, [](double t) { return t < 20 ? 0.0 : -0.3; });
  const int64_t second = writeDrive(d, kWallStart + 2 * 3600 * kSecond, two, "rtsp://dashcam.local/stream");
  d.putEvent(event(second, 1, "overtake", 25, 31, two));
  Event braking = event(second, 2, "sudden-stop-vehicle", 40, 44, two);
  braking.cause = "vehicle";
  d.putEvent(braking);

  // The next day's drive, the newest: a cut-in with a clip, and a hard stop
  // whose clip was deleted (the viewer must say so).
  const std::vector<Pose> three = integrate(
      180, [](double t) { return t < 8 ? 2.0 * t : t < 90 ? 16.0 : t < 93 ? 16.0 - 5.0 * (t - 90) : 1.0; },
      [](double t) { return t < 60 ? 0.0 : 0.2; });
  const int64_t third = writeDrive(d, kWallStart + 25 * 3600 * kSecond, three, "rtsp://dashcam.local/stream");
  Event cut = event(third, 1, "cut-in", 40, 44, three);
  cut.cause = "vehicle";
  d.putEvent(cut);
  Event hard = event(third, 2, "sudden-stop-vehicle", 89, 93, three);
  hard.cause = "vehicle";
  hard.peak_deceleration = 5;
  d.putEvent(hard);

  // Clips with 5 s of pre-roll: the event starts 5 s into each.
  if (!makeClip(dir / "clips" / "drive1-event-1.webm", 16) || !makeClip(dir / "clips" / "drive1-event-2.webm", 15) ||
      !makeClip(dir / "clips" / "drive3-event-1.webm", 14, "ball background-color=0xff2d5f8a"))
    return 1;
  d.addClip(first, 1, {"clips/drive1-event-1.webm", 15 * kSecond, 31 * kSecond});
  d.addClip(first, 2, {"clips/drive1-event-2.webm", 42 * kSecond, 57 * kSecond});
  d.addClip(third, 1, {"clips/drive3-event-1.webm", 35 * kSecond, 49 * kSecond});
  d.addClip(third, 2, {"clips/drive3-event-2.webm", 84 * kSecond, 98 * kSecond});  // never written: missing
  std::printf("%s\n", db.c_str());
  return 0;
}
