// The scoring of tools/eval-real.sh (ppd-eval-real): one run of ppd-record
// on a real clip against the clip's hand labels (tests/data/real-footage.json,
// docs/real-footage.md). Header-only so that tests/tools/test_eval_real.cpp
// checks the very code the tool runs, on inputs with known answers.
#pragma once

#include "ppd/json.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace ppd::evalreal {

struct LabelEvent {
  std::string type;
  double start = 0, end = 0;  // s, stream time
  bool required = true;       // false: "don't care" (neither missed nor false)
  // The widest interval the event can span given the labels' uncertainty
  // (monocular ranges): overlap is judged on it, IoU on start-end. NaN: start, end.
  double match_start = NAN, match_end = NAN;
  double lo() const { return std::isfinite(match_start) ? std::min(match_start, start) : start; }
  double hi() const { return std::isfinite(match_end) ? std::max(match_end, end) : end; }
};

struct ClipLabel {
  std::string name, kind, set;  // kind "dashcam" | "kitti"; set "development" | "untouched"
  double fps = 25;
  int frames = 0;
  double speed_kmh = NAN;     // dashcam: the constant speed from the lane dashes
  std::string poses;          // kitti: poses file, relative to the data folder
  std::vector<LabelEvent> events;
  int vehicles = -1;          // real vehicles to track; -1: not labelled
  double min_width_px = 32;   // a vehicle (and a track) counts from this box width
};

struct TrackBox {
  uint64_t id = 0;
  int x = 0, y = 0, w = 0, h = 0;
  std::string state;
};

struct Frame {
  long k = 0;                 // frame index, from the pts and the clip's frame rate
  bool has_speed = false;
  double speed = 0;           // m/s
  std::vector<TrackBox> tracks;
};

struct DetEvent {
  std::string type;
  double start = 0, end = 0;  // s, stream time
};

struct RunInput {
  ClipLabel label;
  std::vector<Frame> frames;
  std::vector<double> label_speed;  // m/s per frame index; NaN: unknown
  double label_distance = NAN;      // m, first to last frame
  double diary_distance = NAN, diary_stopped = NAN;
  std::vector<DetEvent> events;
};

struct ClipScore {
  std::string name, set, kind;
  int frames = 0;
  double duration = 0;              // s = frames / fps
  double speed_mean_pct = NAN, speed_rms_pct = NAN;
  int band_seconds = 0, seconds = 0;  // dashcam: seconds whose mean is in 80-125 km/h, of all
  double distance_pct = NAN, stopped = NAN;
  int found = 0, missed = 0, false_events = 0, optional_matched = 0, found_iou03 = 0;
  int vehicles = -1, track_ids = 0, track_ids_sized = 0;
  int duplicate_frames = 0;         // longest run of frames two confirmed tracks overlap (IoU > 0.5)
  int jumps = 0;                    // a confirmed track's box moved more than its width in a frame
  std::vector<std::string> notes;   // what was found, missed, false
};

inline double intervalOverlap(double a0, double a1, double b0, double b1) {
  return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}

inline double intervalIoU(double a0, double a1, double b0, double b1) {
  const double inter = intervalOverlap(a0, a1, b0, b1);
  const double uni = std::max(a1, b1) - std::min(a0, b0);
  return uni > 0 ? inter / uni : 0;
}

inline double boxIoU(const TrackBox& a, const TrackBox& b) {
  const double ix = std::max(0, std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x));
  const double iy = std::max(0, std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y));
  const double inter = ix * iy;
  const double uni = double(a.w) * a.h + double(b.w) * b.h - inter;
  return uni > 0 ? inter / uni : 0;
}

struct EventMatch {
  int found = 0, missed = 0, false_events = 0, optional_matched = 0, found_iou03 = 0;
  std::vector<std::string> notes;
};

// A detected event matches a label of the same type whose interval it
// overlaps (any positive overlap with the label's widest interval, lo()-hi());
// one to one, the pairs of largest IoU (with start-end) first.
// A match with a required label is found (found_iou03 too when the IoU is
// >= 0.3), with an optional one neither found nor false; an unmatched
// detection is false; an unmatched required label is missed.
inline EventMatch matchEvents(const std::vector<LabelEvent>& labels, const std::vector<DetEvent>& det) {
  struct Pair {
    double iou;
    std::size_t l, d;
  };
  std::vector<Pair> pairs;
  for (std::size_t l = 0; l < labels.size(); l++)
    for (std::size_t d = 0; d < det.size(); d++)
      if (labels[l].type == det[d].type &&
          intervalOverlap(labels[l].lo(), labels[l].hi(), det[d].start, det[d].end) > 0)
        pairs.push_back({intervalIoU(labels[l].start, labels[l].end, det[d].start, det[d].end), l, d});
  std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.iou > b.iou; });
  std::vector<int> label_of(det.size(), -1), det_of(labels.size(), -1);
  for (const Pair& p : pairs)
    if (label_of[p.d] < 0 && det_of[p.l] < 0) {
      label_of[p.d] = int(p.l);
      det_of[p.l] = int(p.d);
    }
  EventMatch m;
  auto span = [](double a, double b) {
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s.precision(1);
    s << a << "-" << b << " s";
    return s.str();
  };
  for (std::size_t d = 0; d < det.size(); d++) {
    const DetEvent& e = det[d];
    if (label_of[d] < 0) {
      m.false_events++;
      m.notes.push_back("false " + e.type + " " + span(e.start, e.end));
      continue;
    }
    const LabelEvent& l = labels[std::size_t(label_of[d])];
    if (!l.required) {
      m.optional_matched++;
      m.notes.push_back("optional " + e.type + " " + span(e.start, e.end));
      continue;
    }
    m.found++;
    const double iou = intervalIoU(l.start, l.end, e.start, e.end);
    if (iou >= 0.3) m.found_iou03++;
    std::ostringstream s;
    s.precision(2);
    s << "found " << e.type << " " << span(e.start, e.end) << " (label " << span(l.start, l.end) << ", IoU " << iou
      << ")";
    m.notes.push_back(s.str());
  }
  for (std::size_t l = 0; l < labels.size(); l++)
    if (labels[l].required && det_of[l] < 0) {
      m.missed++;
      m.notes.push_back("missed " + labels[l].type + " " + span(labels[l].start, labels[l].end));
    }
  return m;
}

// The longest run of consecutive frames in which one pair of confirmed
// tracks has boxes overlapping by IoU > 0.5 (two live tracks on one car).
inline int longestDuplicateRun(const std::vector<Frame>& frames) {
  std::map<std::pair<uint64_t, uint64_t>, std::pair<long, int>> run;  // pair -> (last frame, length)
  int best = 0;
  for (const Frame& f : frames) {
    for (std::size_t i = 0; i < f.tracks.size(); i++)
      for (std::size_t j = i + 1; j < f.tracks.size(); j++) {
        const TrackBox &a = f.tracks[i], &b = f.tracks[j];
        if (a.state != "confirmed" || b.state != "confirmed" || boxIoU(a, b) <= 0.5) continue;
        const auto key = std::minmax(a.id, b.id);
        auto it = run.find(key);
        int len = 1;
        if (it != run.end() && it->second.first == f.k - 1) len = it->second.second + 1;
        run[key] = {f.k, len};
        best = std::max(best, len);
      }
  }
  return best;
}

// A box that stays on its car moves by a fraction of its width from one
// frame to the next (a car passing beside the camera at 30 fps: a few per
// cent); one that moves farther has been handed to another object, and the
// overlay draws its trail across the picture (issue 24, point 5). Counted
// for tracks boxed on two frames in a row, confirmed on the second (on the
// first also lost: reported at its predicted box, then found again).
inline int boxJumps(const std::vector<Frame>& frames) {
  std::map<uint64_t, std::pair<long, TrackBox>> last;  // id -> (frame, box)
  int jumps = 0;
  for (const Frame& f : frames)
    for (const TrackBox& b : f.tracks) {
      if (b.state == "tentative" || b.w <= 0 || b.h <= 0) continue;
      auto it = last.find(b.id);
      if (b.state == "confirmed" && it != last.end() && it->second.first == f.k - 1) {
        const TrackBox& a = it->second.second;
        const double dx = (b.x + b.w / 2.0) - (a.x + a.w / 2.0), dy = (b.y + b.h / 2.0) - (a.y + a.h / 2.0);
        if (std::hypot(dx, dy) > std::max(a.w, b.w)) jumps++;
      }
      last[b.id] = {f.k, b};
    }
  return jumps;
}

inline ClipScore scoreClip(const RunInput& in) {
  const ClipLabel& L = in.label;
  ClipScore s;
  s.name = L.name;
  s.set = L.set;
  s.kind = L.kind;
  s.frames = int(in.frames.size());
  s.duration = s.frames / L.fps;

  // Speed against the label, frame by frame: relative errors.
  double sum = 0, sum2 = 0;
  int n = 0;
  std::map<long, std::pair<double, int>> per_second;  // second -> (sum m/s, frames)
  for (const Frame& f : in.frames) {
    if (!f.has_speed) continue;
    if (f.k >= 0 && std::size_t(f.k) < in.label_speed.size() && std::isfinite(in.label_speed[std::size_t(f.k)]) &&
        in.label_speed[std::size_t(f.k)] > 0.5) {
      const double e = (f.speed - in.label_speed[std::size_t(f.k)]) / in.label_speed[std::size_t(f.k)];
      sum += e;
      sum2 += e * e;
      n++;
    }
    auto& ps = per_second[long(std::floor(f.k / L.fps))];
    ps.first += f.speed;
    ps.second++;
  }
  if (n > 0) {
    s.speed_mean_pct = 100 * sum / n;
    s.speed_rms_pct = 100 * std::sqrt(sum2 / n);
  }
  if (L.kind == "dashcam")
    for (const auto& [sec, v] : per_second) {
      if (v.second < L.fps / 2) continue;  // a last part-second shorter than half a second
      s.seconds++;
      const double kmh = v.first / v.second * 3.6;
      if (kmh >= 80 && kmh <= 125) s.band_seconds++;
    }
  if (std::isfinite(in.diary_distance) && std::isfinite(in.label_distance) && in.label_distance > 0)
    s.distance_pct = 100 * (in.diary_distance - in.label_distance) / in.label_distance;
  s.stopped = in.diary_stopped;

  const EventMatch m = matchEvents(L.events, in.events);
  s.found = m.found;
  s.missed = m.missed;
  s.false_events = m.false_events;
  s.optional_matched = m.optional_matched;
  s.found_iou03 = m.found_iou03;
  s.notes = m.notes;

  // Tracks: distinct confirmed ids, and those whose median box width is at
  // least the labels' vehicle size (the same rule the labels count by).
  std::map<uint64_t, std::vector<int>> widths;
  for (const Frame& f : in.frames)
    for (const TrackBox& t : f.tracks)
      if (t.state == "confirmed") widths[t.id].push_back(t.w);
  s.track_ids = int(widths.size());
  for (auto& [id, w] : widths) {
    std::sort(w.begin(), w.end());
    if (w[w.size() / 2] >= L.min_width_px) s.track_ids_sized++;
  }
  s.vehicles = L.vehicles;
  s.duplicate_frames = longestDuplicateRun(in.frames);
  s.jumps = boxJumps(in.frames);
  return s;
}

// ---- reading --------------------------------------------------------------

inline double num(const Json& o, const char* key, double fallback = NAN) {
  const Json* v = o.find(key);
  return v && v->isNumber() ? v->asNumber() : fallback;
}

inline std::string str(const Json& o, const char* key) {
  const Json* v = o.find(key);
  return v && v->isString() ? v->asString() : std::string();
}

inline std::vector<ClipLabel> parseLabels(const Json& root) {
  const Json* clips = root.find("clips");
  if (!clips || !clips->isArray()) throw std::runtime_error("labels: no \"clips\" array");
  std::vector<ClipLabel> out;
  for (const Json& c : clips->asArray()) {
    ClipLabel L;
    L.name = str(c, "name");
    L.kind = str(c, "kind");
    L.set = str(c, "set");
    L.fps = num(c, "fps", 25);
    L.frames = int(num(c, "frames", 0));
    if (L.name.empty() || (L.kind != "dashcam" && L.kind != "kitti") ||
        (L.set != "development" && L.set != "untouched") || !(L.fps > 0))
      throw std::runtime_error("labels: clip \"" + L.name + "\" needs name, kind, set and fps");
    if (const Json* sp = c.find("speed")) L.speed_kmh = num(*sp, "kmh");
    L.poses = str(c, "poses");
    if (L.kind == "dashcam" && !std::isfinite(L.speed_kmh))
      throw std::runtime_error("labels: dashcam clip " + L.name + " needs speed.kmh");
    if (L.kind == "kitti" && L.poses.empty()) throw std::runtime_error("labels: KITTI clip " + L.name + " needs poses");
    if (const Json* ev = c.find("events"); ev && ev->isArray())
      for (const Json& e : ev->asArray()) {
        LabelEvent le;
        le.type = str(e, "type");
        le.start = num(e, "start");
        le.end = num(e, "end");
        le.match_start = num(e, "match_start");
        le.match_end = num(e, "match_end");
        const Json* req = e.find("required");
        le.required = !(req && req->isBool() && !req->asBool());
        if (le.type.empty() || !(le.end > le.start)) throw std::runtime_error("labels: a bad event in " + L.name);
        L.events.push_back(le);
      }
    if (const Json* v = c.find("vehicles"); v && v->isObject()) {
      L.vehicles = int(num(*v, "count", -1));
      L.min_width_px = num(*v, "min_width_px", 32);
    }
    out.push_back(L);
  }
  return out;
}

// One ppdmetadump line (docs/metadata.md).
inline Frame parseMetaLine(const Json& rec, double fps) {
  Frame f;
  const double pts = num(rec, "pts");
  if (!std::isfinite(pts)) throw std::runtime_error("metas: a record without pts");
  f.k = std::lround(pts * fps / 1e9);
  if (const Json* e = rec.find("ego_motion"); e && e->isObject()) {
    f.speed = num(*e, "speed");
    f.has_speed = std::isfinite(f.speed);
  }
  if (const Json* t = rec.find("tracks"); t && t->isArray())
    for (const Json& j : t->asArray()) {
      TrackBox b;
      b.id = uint64_t(int64_t(num(j, "id", 0)));
      b.x = int(num(j, "x", 0));
      b.y = int(num(j, "y", 0));
      b.w = int(num(j, "w", 0));
      b.h = int(num(j, "h", 0));
      b.state = str(j, "state");
      f.tracks.push_back(b);
    }
  return f;
}

// KITTI poses (line k: the 3x4 [R|t] of frame k): speed per frame from the
// step to it from the frame before (frame 0: NaN), and the path length.
inline std::vector<double> posesSpeeds(const std::string& text, double fps, int frames, double& distance) {
  std::vector<std::array<double, 3>> pos;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line) && int(pos.size()) < frames) {
    std::istringstream ls(line);
    double m[12];
    int i = 0;
    while (i < 12 && ls >> m[i]) i++;
    if (i == 0) continue;
    if (i != 12) throw std::runtime_error("poses: a line without 12 numbers");
    pos.push_back({m[3], m[7], m[11]});
  }
  if (int(pos.size()) < frames) throw std::runtime_error("poses: fewer lines than frames");
  std::vector<double> v(std::size_t(frames), NAN);
  distance = 0;
  for (int k = 1; k < frames; k++) {
    const auto &a = pos[std::size_t(k - 1)], &b = pos[std::size_t(k)];
    const double d = std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                               (b[2] - a[2]) * (b[2] - a[2]));
    v[std::size_t(k)] = d * fps;
    distance += d;
  }
  return v;
}

}  // namespace ppd::evalreal
