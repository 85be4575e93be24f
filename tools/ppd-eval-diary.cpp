// Checks a diary against the simulator's ground truth of the drive it
// recorded: every ground-truth event that was recognised is in the diary
// with a clip covering the event plus the pre- and post-roll (the clip is
// decoded, as a player would show it), and the summary's duration, distance,
// time stopped and time driving are within a tolerance of the ground truth's.
//
//   ppd-eval-diary DIARY.db DRIVE.json [--drive ID] [--pre-roll S] [--post-roll S] [--tolerance F]
//
// DRIVE.json is ppdsimsrc's `ground-truth` file (or ppd-sim's). The drive is
// the diary's last one unless --drive says which. Exit status 0 when every
// check holds, 1 when one fails, 2 on bad usage or unreadable input.
#include "ppd/diary/diary.hpp"
#include "ppd/events/interval.hpp"
#include "ppd/events/trajectories.hpp"
#include "ppd/json.hpp"
#include "tool_text.hpp"

#include <gst/gst.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace ppd;

namespace {

void usage() {
  std::fprintf(stderr,
               "usage: ppd-eval-diary DIARY.db DRIVE.json [--drive ID] [--pre-roll S] [--post-roll S] "
               "[--tolerance F]\n"
               "  --pre-roll, --post-roll  the clips' rolls the diary was recorded with (default 5 s each)\n"
               "  --tolerance              relative error allowed on the summary (default 0.02)\n");
}

constexpr double kStoppedSpeed = 0.5;  // m/s, docs/diary.md

struct Truth {
  double duration = 0, distance = 0, stopped = 0;
  double fps = 30;
  std::vector<ev::LabelledInterval> events;  // stream time, s
};

double number(const Json& j, const char* key) {
  const Json* v = j.find(key);
  return v && v->isNumber() ? v->asNumber() : 0.0;
}

// The figures of the drive by the diary's definitions (docs/diary.md): each
// frame's interval to the next is stopped when its speed is below 0.5 m/s.
Truth readTruth(const std::string& path) {
  const Json j = Json::parse(ppd::tools::readWholeFile(path));
  Truth t;
  if (const Json* cam = j.find("camera")) t.fps = std::max(1.0, number(*cam, "fps"));
  const Json* frames = j.find("frames");
  if (!frames || !frames->isArray() || frames->asArray().empty()) throw std::runtime_error(path + ": no frames");
  bool first = true;
  double last_t = 0, last_speed = 0, first_distance = 0;
  for (const Json& f : frames->asArray()) {
    const Json* ego = f.find("ego");
    if (!ego) throw std::runtime_error(path + ": a frame without \"ego\"");
    const double ft = number(f, "t"), speed = number(*ego, "speed"), distance = number(*ego, "distance");
    if (first) {
      first_distance = distance;
      first = false;
    } else {
      const double dt = ft - last_t;
      t.duration += dt;
      if (last_speed < kStoppedSpeed) t.stopped += dt;
    }
    t.distance = distance - first_distance;
    last_t = ft;
    last_speed = speed;
  }
  t.events = ev::readGroundTruthEvents(path);
  return t;
}

struct Decoded {
  bool ok = false;
  std::string error;
  guint64 frames = 0;
  GstClockTime first = GST_CLOCK_TIME_NONE, end = 0;  // first frame's PTS, last frame's end
};

// Plays a clip to its end through a decoder, as a player would.
Decoded decode(const std::string& file) {
  Decoded d;
  gchar* uri = gst_filename_to_uri(file.c_str(), nullptr);
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(
      (std::string("uridecodebin uri=\"") + uri + "\" ! videoconvert ! fakesink name=out sync=false").c_str(), &err);
  g_free(uri);
  if (!p) {
    d.error = err ? err->message : "cannot build the decoder";
    g_clear_error(&err);
    return d;
  }
  GstElement* out = gst_bin_get_by_name(GST_BIN(p), "out");
  GstPad* pad = gst_element_get_static_pad(out, "sink");
  gst_pad_add_probe(
      pad, GST_PAD_PROBE_TYPE_BUFFER,
      [](GstPad*, GstPadProbeInfo* info, gpointer data) -> GstPadProbeReturn {
        Decoded* dec = static_cast<Decoded*>(data);
        GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
        if (!GST_BUFFER_PTS_IS_VALID(b)) return GST_PAD_PROBE_OK;
        dec->frames++;
        if (!GST_CLOCK_TIME_IS_VALID(dec->first)) dec->first = GST_BUFFER_PTS(b);
        const GstClockTime dur = GST_BUFFER_DURATION_IS_VALID(b) ? GST_BUFFER_DURATION(b) : 0;
        dec->end = std::max(dec->end, GST_BUFFER_PTS(b) + dur);
        return GST_PAD_PROBE_OK;
      },
      &d, nullptr);
  gst_object_unref(pad);
  gst_object_unref(out);
  gst_element_set_state(p, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(p);
  GstMessage* m = gst_bus_timed_pop_filtered(bus, 120 * GST_SECOND,
                                             GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  if (!m) d.error = "no end of stream within 120 s";
  else if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) {
    gst_message_parse_error(m, &err, nullptr);
    d.error = err->message;
    g_clear_error(&err);
  } else d.ok = true;
  if (m) gst_message_unref(m);
  gst_object_unref(bus);
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(p);
  return d;
}

// A figure of the summary against the truth's; true when within tolerance.
bool compare(const char* name, const char* unit, double diary, double truth, double tolerance) {
  const double rel = truth != 0 ? (diary - truth) / truth : (diary == 0 ? 0 : 1);
  const bool ok = std::fabs(rel) <= tolerance;
  std::printf("  %-14s diary %10.1f %-2s  truth %10.1f %-2s  %+6.2f %%  %s\n", name, diary, unit, truth, unit,
              100 * rel, ok ? "ok" : "FAIL");
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  std::vector<std::string> files;
  double pre = 5, post = 5, tolerance = 0.02;
  long long drive_id = -1;
  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--pre-roll") pre = std::atof(value());
    else if (a == "--post-roll") post = std::atof(value());
    else if (a == "--tolerance") tolerance = std::atof(value());
    else if (a == "--drive") drive_id = std::atoll(value());
    else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      usage();
      return 2;
    } else files.push_back(a);
  }
  if (files.size() != 2) {
    usage();
    return 2;
  }

  Truth truth;
  std::vector<diary::Event> events;
  diary::Drive drive;
  diary::Summary summary;
  try {
    truth = readTruth(files[1]);
    const diary::Diary d(files[0], diary::Diary::Mode::ReadOnly);
    const std::vector<diary::Drive> drives = d.drives();
    if (drives.empty()) throw std::runtime_error(files[0] + " holds no drive");
    auto it = drive_id < 0 ? drives.end() - 1
                           : std::find_if(drives.begin(), drives.end(), [&](const diary::Drive& x) { return x.id == drive_id; });
    if (it == drives.end()) throw std::runtime_error(files[0] + " has no drive " + std::to_string(drive_id));
    drive = *it;
    diary::EventFilter f;
    f.drive_id = drive.id;
    events = d.events(f);
    summary = d.summary(drive.id);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-eval-diary: %s\n", e.what());
    return 2;
  }
  const fs::path folder = fs::absolute(files[0]).parent_path();
  const double frame = 1.0 / truth.fps;
  bool all_ok = true;

  // Each ground-truth event to the diary event of its type overlapping it
  // most (IoU >= 0.5, one to one): what ppdevents found.
  std::vector<bool> used(events.size(), false);
  int found = 0, clips_ok = 0;
  std::map<std::string, int> truth_found;
  std::printf("events (ground truth -> diary, IoU >= 0.5; clips decoded, %.0f s pre-roll, %.0f s post-roll):\n", pre,
              post);
  for (const ev::LabelledInterval& g : truth.events) {
    int best = -1;
    double best_iou = 0.5;
    for (std::size_t k = 0; k < events.size(); k++) {
      const diary::Event& e = events[k];
      if (used[k] || e.type != g.event) continue;
      const double v = ev::iou({g.start, g.end}, {e.start_stream_ns / 1e9, e.end_stream_ns / 1e9});
      if (v >= best_iou) {
        best_iou = v;
        best = int(k);
      }
    }
    if (best < 0) {
      std::printf("  %-24s %7.2f-%7.2f s  not recognised\n", g.event.c_str(), g.start, g.end);
      continue;
    }
    used[std::size_t(best)] = true;
    found++;
    truth_found[g.event]++;
    const diary::Event& e = events[std::size_t(best)];
    const double es = e.start_stream_ns / 1e9, ee = e.end_stream_ns / 1e9;
    std::printf("  %-24s %7.2f-%7.2f s  event %ju %7.2f-%7.2f s (IoU %.2f)", g.event.c_str(), g.start, g.end,
                std::uintmax_t(e.event_id), es, ee, best_iou);
    if (e.clips.empty()) {
      std::printf("  no clip  FAIL\n");
      all_ok = false;
      continue;
    }
    // The clip must hold the rolls, cut only by the drive's start or end
    // (its last frame starts at `duration`).
    const double want_start = std::max(0.0, es - pre), want_end = std::min(drive.totals.duration, ee + post);
    const diary::Clip& c = e.clips.front();
    const std::string file = (folder / c.path).string();
    const Decoded dec = decode(file);
    const double decoded = dec.frames ? (dec.end - dec.first) / 1e9 : 0;
    const bool ok = dec.ok && c.start_stream_ns / 1e9 <= want_start + 1e-3 && c.end_stream_ns / 1e9 >= want_end &&
                    decoded + frame >= want_end - want_start;
    std::printf("\n  %24s clip %s: %.2f-%.2f s, decoded %ju frames, %.2f s (needs %.2f)  %s%s%s\n", "",
                c.path.c_str(), c.start_stream_ns / 1e9, c.end_stream_ns / 1e9, std::uintmax_t(dec.frames), decoded,
                want_end - want_start, ok ? "ok" : "FAIL", dec.error.empty() ? "" : ": ", dec.error.c_str());
    clips_ok += ok;
    all_ok = all_ok && ok;
  }
  for (std::size_t k = 0; k < events.size(); k++)
    if (!used[k])
      std::printf("  %-24s %17s  event %ju %7.2f-%7.2f s  not in the ground truth\n", events[k].type.c_str(), "",
                  std::uintmax_t(events[k].event_id), events[k].start_stream_ns / 1e9, events[k].end_stream_ns / 1e9);
  std::printf("  %d of %zu ground-truth events recognised, %d with a clip that covers them; %zu diary events\n",
              found, truth.events.size(), clips_ok, events.size());

  std::printf("summary (diary drive %lld against the ground truth, tolerance %.1f %%):\n", (long long)drive.id,
              100 * tolerance);
  all_ok &= compare("duration", "s", summary.duration, truth.duration, tolerance);
  all_ok &= compare("distance", "m", summary.distance, truth.distance, tolerance);
  all_ok &= compare("stopped", "s", summary.stopped, truth.stopped, tolerance);
  all_ok &= compare("driving", "s", summary.driving(), truth.duration - truth.stopped, tolerance);
  // The event figures of the recognised ground truth: the diary's counts by
  // type must be those (an extra event is a recogniser's error, shown above).
  for (const auto& [type, n] : summary.by_type) {
    const int want = truth_found.count(type) ? truth_found[type] : 0;
    std::printf("  %-14s diary %4d  recognised ground truth %4d%s\n", type.c_str(), n, want,
                n == want ? "" : "  (extra events)");
  }
  const double truth_hours = truth.duration / 3600, truth_100km = truth.distance / 1e5;
  std::printf("  events/hour    diary %6.1f  ground truth %6.1f (all its events)\n", summary.perHour(),
              truth_hours > 0 ? truth.events.size() / truth_hours : 0.0);
  std::printf("  events/100 km  diary %6.1f  ground truth %6.1f\n", summary.per100km(),
              truth_100km > 0 ? truth.events.size() / truth_100km : 0.0);
  std::printf("%s\n", all_ok ? "ppd-eval-diary: every check holds" : "ppd-eval-diary: a check FAILED");
  return all_ok ? 0 : 1;
}
