// ppd-eval-mot: multi-object tracking scores (MOTChallenge rules, IoU 0.5).
//
//   ppd-eval-mot GT.csv RESULT.csv [--iou 0.5]
//       CLEAR MOT and identity scores of a MOTChallenge result.
//   ppd-eval-mot --track DET.csv GT.csv [--hungarian] [--min-score S] [--birth-score S]
//                [--min-hits N] [--max-age N] [--min-iou X] [--report-lost N] [--fps F]
//                [--accel-noise A] [--measurement-noise M] [--initial-rate R] [--out RESULT.csv]
//       runs the tracker on the detections alone (no images), then scores it;
//       unset options keep the TrackerParams defaults.
//   ppd-eval-mot --sim DRIVE.json TRACKS.jsonl [--min-height 25] [--max-occlusion 0.5] [--max-range 40]
//       a simulated drive's ground truth (ppdsimsrc ground-truth=) against
//       the tracks ppdmetadump wrote (one line per frame): CLEAR MOT and
//       IDF1 per class on the ground-truth boxes (objects whose visible box
//       is under --min-height px or more hidden than --max-occlusion are
//       neither scored nor held against a track on them), identity switches
//       per 100 m driven, and for vehicles matched at IoU 0.5 within
//       --max-range metres the RMS error of the ego-relative and the
//       world-frame position as a share of the range, and of the velocity
//       over the ground. The drive frame is the ground truth's ego pose at
//       the first frame. With --replay the tracks are not read but made again
//       from the recorded detections and ego motion of TRACKS.jsonl by the
//       tracker without pixels (no visual tracking), with --birth-score S,
//       --min-hits N, --accel-noise A, --measurement-noise M (box filter) and
//       --ground-accel-noise G, --ground-pixel-noise P, --ground-pixel-noise-height K,
//       --ground-initial-speed S (ground filter), --ground-sigmas K (association),
//       --reacquire-sigmas K (re-acquisition on the road; 0: off) if given: for trying tracker
//       settings without rendering and detecting again.
//   ppd-eval-mot --single GT.csv RESULT.csv [--gt-id N] [--result-id N]
//       the paper's single-object measures (mean VOC overlap, success rate
//       at 0.5) of one ground-truth track (the only one, or --gt-id) against
//       one result track (--result-id, or the one overlapping it most).
//
// One line per metric, `NAME VALUE`, then a one-line `summary`.
#include "ppd/json.hpp"
#include "ppd/track/ground_ekf.hpp"
#include "ppd/track/mot_metrics.hpp"
#include "ppd/track/mot_sequence.hpp"
#include "ppd/track/road_user_tracker.hpp"
#include "ppd/vocabulary.hpp"
#include "tool_text.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

using namespace ppd::track;

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: ppd-eval-mot GT.csv RESULT.csv [--iou 0.5]\n"
               "       ppd-eval-mot --track DET.csv GT.csv [--hungarian] [--min-score S] [--birth-score S]\n"
               "                    [--min-hits N] [--max-age N] [--min-iou X] [--report-lost N] [--fps F]\n"
               "                    [--accel-noise A] [--measurement-noise M] [--initial-rate R] [--out RESULT.csv]\n"
               "                    [--birth-overlap X] [--duplicate-overlap X] [--min-hit-ratio X] (0: off)\n"
               "       ppd-eval-mot --sim DRIVE.json TRACKS.jsonl [--min-height 25] [--max-occlusion 0.5] [--max-range 40]\n"
               "                    [--replay [--birth-score S] [--min-hits N] [--accel-noise A] [--measurement-noise M]\n"
               "                     [--ground-accel-noise G] [--ground-pixel-noise P] [--ground-pixel-noise-height K]\n"
               "                     [--ground-initial-speed S] [--ground-sigmas K] [--reacquire-sigmas K]]\n"
               "       ppd-eval-mot --single GT.csv RESULT.csv [--gt-id N] [--result-id N]\n");
  return 2;
}

void printMetrics(const MotMetrics& m) {
  std::printf("IDF1 %.6f\nIDP %.6f\nIDR %.6f\n", m.idf1, m.idp, m.idr);
  std::printf("recall %.6f\nprecision %.6f\n", m.recall, m.precision);
  std::printf("GT %d\nMT %d\nPT %d\nML %d\n", m.gt_tracks, m.mostly_tracked, m.partially_tracked, m.mostly_lost);
  std::printf("FP %d\nFN %d\nIDSW %d\nFrag %d\n", m.false_positives, m.misses, m.id_switches, m.fragmentations);
  std::printf("MOTA %.6f\nMOTP %.6f\n", m.mota, m.motp);
  std::printf("IDTP %d\nIDFP %d\nIDFN %d\n", m.idtp, m.idfp, m.idfn);
  std::printf("frames %d\ngt_boxes %d\nresult_boxes %d\nresult_tracks %d\n", m.frames, m.gt_boxes, m.result_boxes,
              m.result_tracks);
  if (m.dropped_gt || m.dropped_results)
    std::printf("dropped_gt %d\ndropped_results %d\n", m.dropped_gt, m.dropped_results);
  std::printf("summary MOTA %.1f %% MOTP %.3f IDF1 %.1f %% FP %d FN %d IDSW %d Frag %d MT %d PT %d ML %d\n",
              100 * m.mota, m.motp, 100 * m.idf1, m.false_positives, m.misses, m.id_switches, m.fragmentations,
              m.mostly_tracked, m.partially_tracked, m.mostly_lost);
}

double number(const char* option, const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end) throw std::runtime_error(std::string("bad value for ") + option + ": '" + text + "'");
  return v;
}

std::vector<MotBox> ofId(const std::vector<MotBox>& boxes, int id) {
  std::vector<MotBox> out;
  for (const MotBox& b : boxes)
    if (b.id == id) out.push_back(b);
  return out;
}

int single(const std::vector<MotBox>& gt, const std::vector<MotBox>& res, const char* gt_id, const char* res_id) {
  std::set<int> gt_ids;
  for (const MotBox& b : gt) gt_ids.insert(b.id);
  int g = 0;
  if (gt_id) {
    g = int(number("--gt-id", gt_id));
  } else if (gt_ids.size() == 1) {
    g = *gt_ids.begin();
  } else {
    std::fprintf(stderr, "ppd-eval-mot: the ground truth has %zu tracks; choose one with --gt-id\n", gt_ids.size());
    return 2;
  }
  const std::vector<MotBox> truth = ofId(gt, g);
  if (truth.empty()) throw std::runtime_error("no ground-truth track " + std::to_string(g));
  int r = 0;
  if (res_id) {
    r = int(number("--result-id", res_id));
  } else {
    std::map<int, cv::Rect2d> truth_at;
    for (const MotBox& b : truth) truth_at[b.frame] = b.box;
    std::map<int, double> overlap;
    for (const MotBox& b : res) {
      const auto t = truth_at.find(b.frame);
      overlap[b.id] += t == truth_at.end() ? 0 : boxOverlap(t->second, b.box);
    }
    double best = -1;
    for (const auto& [id, o] : overlap)
      if (o > best) best = o, r = id;
  }
  const SingleObjectScore s = scoreSingleObject(truth, ofId(res, r));
  std::printf("gt_id %d\nresult_id %d\nframes %d\naccuracy %.6f\nsuccess_rate %.6f\nsuccesses %d\n", g, r, s.frames,
              s.accuracy, s.success_rate, s.successes);
  std::printf("summary track %d vs %d: accuracy %.3f success rate %.3f over %d frames\n", g, r, s.accuracy,
              s.success_rate, s.frames);
  return 0;
}

// ---- --sim ---------------------------------------------------------------------

double field(const ppd::Json& o, const char* key, double fallback = std::nan("")) {
  const ppd::Json* v = o.find(key);
  return v && v->isNumber() ? v->asNumber() : fallback;
}

std::string text(const ppd::Json& o, const char* key) {
  const ppd::Json* v = o.find(key);
  return v && v->isString() ? v->asString() : std::string();
}

cv::Rect2d boxOf(const ppd::Json& o, const char* key) {
  const ppd::Json* a = o.find(key);
  if (!a || !a->isArray() || a->size() != 4) return {};
  const auto& v = a->asArray();
  return {v[0].asNumber(), v[1].asNumber(), v[2].asNumber(), v[3].asNumber()};
}

// Root mean square of a list, 0 for none.
double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0 : std::sqrt(s / double(v.size()));
}

ppd::det::ObjectClass classNamed(const std::string& c) {
  ppd::ObjectClass k = ppd::ObjectClass::None;
  ppd::objectClassFromName(c, k);
  return k;
}

// The tracks of one recorded frame made again: its detections (if it has
// them) and ego motion through `tracker`, as ppdmetadump would write them.
ppd::Json replayFrame(ppd::track::RoadUserTracker& tracker, const ppd::Json& meta) {
  using namespace ppd;
  std::vector<det::Detection> dets;
  const Json* objects = meta.find("objects");
  if (objects)
    for (const Json& o : objects->asArray()) {
      det::Detection d;
      d.box = cv::Rect2f(float(field(o, "x", 0)), float(field(o, "y", 0)), float(field(o, "w", 0)), float(field(o, "h", 0)));
      d.object_class = classNamed(text(o, "class"));
      const std::string type = text(o, "vehicle_type");
      d.vehicle_type = type == "car" ? det::VehicleType::Car : type == "bus" ? det::VehicleType::Bus
                       : type == "truck" ? det::VehicleType::Truck : det::VehicleType::None;
      d.score = float(field(o, "score", 0));
      const Json* g = o.find("has_ground");
      d.has_ground = g && g->isBool() && g->asBool();
      d.ground = {field(o, "ground_x", 0), field(o, "ground_z", 0)};
      dets.push_back(d);
    }
  track::EgoPose ego;
  GroundPlane road;
  bool have_ego = false, have_road = false;
  if (const Json* e = meta.find("ego_motion")) {
    have_ego = true;
    ego = {field(*e, "x", 0), field(*e, "z", 0), field(*e, "yaw", 0), field(*e, "speed", 0), field(*e, "yaw_rate", 0)};
    const Json* h = e->find("homography");
    if (h && h->isArray() && h->size() == 9 && field(*e, "homography_width", 0) > 0) {
      cv::Matx33d H;
      for (int i = 0; i < 9; i++) H.val[i] = h->asArray()[i].asNumber();
      road = GroundPlane(H);
      have_road = true;
      tracker.setFrameSize({int(field(*e, "homography_width", 0)), int(field(*e, "homography_height", 0))});
    }
  }
  const auto& report = tracker.update(field(meta, "pts", 0) / 1e9, objects ? &dets : nullptr, nullptr,
                                      have_ego ? &ego : nullptr, have_road ? &road : nullptr);
  Json tracks = Json::array();
  const char* names[] = {"none", "pedestrian", "vehicle", "cyclist"};
  for (const track::TrackedObject& o : report) {
    Json t = Json::object();
    t["id"] = o.id;
    t["class"] = names[int(o.object_class)];
    t["x"] = double(o.box.x);
    t["y"] = double(o.box.y);
    t["w"] = double(o.box.width);
    t["h"] = double(o.box.height);
    if (o.has_motion) {
      t["ego_x"] = o.motion.ego[0];
      t["ego_z"] = o.motion.ego[1];
      t["world_x"] = o.motion.world[0];
      t["world_z"] = o.motion.world[1];
      t["world_vx"] = o.motion.world_velocity[0];
      t["world_vz"] = o.motion.world_velocity[1];
    }
    tracks.push(std::move(t));
  }
  return tracks;
}

int simulated(const std::string& drive_path, const std::string& tracks_path, double min_height, double max_occlusion,
              double max_range, ppd::track::RoadUserTracker* replay) {
  const ppd::Json gt = ppd::Json::parse(ppd::tools::readWholeFile(drive_path));
  const ppd::Json* frames = gt.find("frames");
  if (!frames || !frames->isArray() || frames->size() == 0) throw std::runtime_error(drive_path + ": no frames");
  std::ifstream tin(tracks_path);
  if (!tin) throw std::runtime_error("cannot read " + tracks_path);

  ppd::track::EgoPose origin;  // ground truth's first ego pose: the drive frame
  if (const ppd::Json* e = frames->asArray()[0].find("ego")) origin = {field(*e, "x", 0), field(*e, "z", 0), field(*e, "yaw", 0), 0, 0};
  const char* classes[] = {"vehicle", "pedestrian"};
  std::map<std::string, int> ids;
  std::vector<MotBox> truth[2], result[2];
  std::vector<double> ego_err, world_err, speed_err, near_err, far_err;
  double first_distance = 0, last_distance = 0;
  int scored_frames = 0, dropped = 0;
  std::string line;
  for (std::size_t f = 0; f < frames->size() && std::getline(tin, line); f++) {
    const ppd::Json& fr = frames->asArray()[f];
    if (const ppd::Json* e = fr.find("ego")) {
      if (f == 0) first_distance = field(*e, "distance", 0);
      last_distance = field(*e, "distance", last_distance);
    }
    const ppd::Json meta = ppd::Json::parse(line);
    ppd::Json replayed;
    if (replay) replayed = replayFrame(*replay, meta);
    const ppd::Json* tracks = replay ? &replayed : meta.find("tracks");
    if (!tracks || !tracks->isArray()) continue;
    scored_frames++;
    struct Gt {
      int cls;
      cv::Rect2d box;
      bool ignore;
      const ppd::Json* o;
    };
    std::vector<Gt> g;
    if (const ppd::Json* objs = fr.find("objects"))
      for (const ppd::Json& o : objs->asArray()) {
        const std::string c = text(o, "class");
        const int k = c == "vehicle" ? 0 : c == "pedestrian" ? 1 : -1;
        if (k < 0) continue;
        const cv::Rect2d vis = boxOf(o, "visible_box");
        const bool ignore = vis.height < min_height || field(o, "occlusion", 0) > max_occlusion;
        g.push_back({k, boxOf(o, "box"), ignore, &o});
        if (!ignore) {
          const auto id = ids.emplace(text(o, "id") + "/" + std::to_string(int(field(o, "index", 0))), int(ids.size()) + 1);
          truth[k].push_back({int(f), id.first->second, g.back().box, 1, -1, -1});
        }
      }
    for (const ppd::Json& t : tracks->asArray()) {
      const std::string c = text(t, "class");
      const int k = c == "vehicle" ? 0 : c == "pedestrian" ? 1 : -1;
      if (k < 0) continue;
      const cv::Rect2d box(field(t, "x", 0), field(t, "y", 0), field(t, "w", 0), field(t, "h", 0));
      if (box.empty()) continue;  // out of the picture: a road position only
      // The best ground-truth object of the class under it.
      double best = 0;
      const Gt* on = nullptr;
      for (const Gt& q : g)
        if (q.cls == k && boxOverlap(q.box, box) > best) best = boxOverlap(q.box, box), on = &q;
      if (on && best >= 0.5 && on->ignore) {
        dropped++;
        continue;
      }
      result[k].push_back({int(f), int(field(t, "id", 0)), box, 1, -1, -1});
      if (k != 0 || !on || best < 0.5) continue;
      // Metric accuracy of a matched vehicle.
      const double range = field(*on->o, "range", 0);
      const double ex = field(t, "ego_x"), ez = field(t, "ego_z");
      if (!(range > 0) || range > max_range || !std::isfinite(ex) || !std::isfinite(ez)) continue;
      const double e = std::hypot(ex - field(*on->o, "ego_x", 0), ez - field(*on->o, "ego_z", 0)) / range;
      ego_err.push_back(e);
      (range <= 20 ? near_err : far_err).push_back(e);
      const cv::Vec2d w = origin.toEgo({field(*on->o, "world_x", 0), field(*on->o, "world_z", 0)});
      const double wx = field(t, "world_x"), wz = field(t, "world_z");
      if (std::isfinite(wx) && std::isfinite(wz)) world_err.push_back(std::hypot(wx - w[0], wz - w[1]) / range);
      const double heading = field(*on->o, "heading", 0) - origin.yaw, speed = field(*on->o, "speed", 0);
      const double vx = field(t, "world_vx"), vz = field(t, "world_vz");
      if (std::isfinite(vx) && std::isfinite(vz))
        speed_err.push_back(std::hypot(vx - speed * std::sin(heading), vz - speed * std::cos(heading)));
    }
  }
  const double km = (last_distance - first_distance) / 1000;
  std::printf("frames %d\ndistance_m %.1f\ndropped_on_ignored %d\n", scored_frames, 1000 * km, dropped);
  for (int k = 0; k < 2; k++) {
    const MotMetrics m = evaluateMot(truth[k], result[k]);
    std::printf("%s MOTA %.4f IDF1 %.4f MOTP %.3f recall %.3f precision %.3f GT %d boxes %d FP %d FN %d IDSW %d "
                "IDSW/100m %.2f MT %d ML %d\n",
                classes[k], m.mota, m.idf1, m.motp, m.recall, m.precision, m.gt_tracks, m.gt_boxes, m.false_positives,
                m.misses, m.id_switches, km > 0 ? m.id_switches / (10 * km) : 0.0, m.mostly_tracked,
                m.mostly_lost);
  }
  const auto percent = [](const std::vector<double>& v) {
    char text[32] = "none";
    if (!v.empty()) std::snprintf(text, sizeof text, "%.2f %%", 100 * rms(v));
    return std::string(text);
  };
  std::printf("vehicle position (<= %.0f m, %zu matches): ego-relative RMS %s of range (<= 20 m %s, "
              "20-%.0f m %s), world-frame RMS %s; velocity RMS %.2f m/s (%zu)\n",
              max_range, ego_err.size(), percent(ego_err).c_str(), percent(near_err).c_str(), max_range,
              percent(far_err).c_str(), percent(world_err).c_str(), rms(speed_err), speed_err.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  try {
    if (!std::strcmp(argv[1], "--sim")) {
      if (argc < 4) return usage();
      double min_height = 25, max_occlusion = 0.5, max_range = 40;
      bool replay = false;
      ppd::track::RoadUserTrackerParams rp;
      rp.tracker.birth_score = 0.5f;  // ppdtrack's default
      for (int i = 4; i < argc; i++) {
        const std::string a = argv[i];
        if (a == "--replay") {
          replay = true;
          continue;
        }
        if (i + 1 >= argc) return usage();
        const double v = number(argv[i], argv[i + 1]);
        i++;
        if (a == "--min-height") min_height = v;
        else if (a == "--max-occlusion") max_occlusion = v;
        else if (a == "--max-range") max_range = v;
        else if (a == "--birth-score") rp.tracker.birth_score = float(v);
        else if (a == "--min-hits") rp.tracker.min_hits = int(v);
        else if (a == "--accel-noise") rp.tracker.filter.accel_noise = v;
        else if (a == "--measurement-noise") rp.tracker.filter.measurement_noise = v;
        else if (a == "--ground-accel-noise") rp.tracker.ground.accel_noise = v;
        else if (a == "--ground-pixel-noise") rp.tracker.ground.pixel_noise = v;
        else if (a == "--ground-pixel-noise-height") rp.tracker.ground.pixel_noise_height = v;
        else if (a == "--ground-initial-speed") rp.tracker.ground.initial_speed = v;
        else if (a == "--ground-sigmas") rp.tracker.ground_sigmas = v;
        else if (a == "--reacquire-sigmas") rp.tracker.reacquire_sigmas = v;
        else if (a == "--birth-overlap") rp.tracker.birth_overlap = float(v);
        else if (a == "--duplicate-overlap") rp.tracker.duplicate_overlap = float(v);
        else if (a == "--min-hit-ratio") rp.tracker.min_hit_ratio = float(v);
        else return usage();
      }
      ppd::track::RoadUserTracker tracker(rp);
      return simulated(argv[2], argv[3], min_height, max_occlusion, max_range, replay ? &tracker : nullptr);
    }
    const bool track = !std::strcmp(argv[1], "--track"), one = !std::strcmp(argv[1], "--single");
    const int first = track || one ? 2 : 1;
    if (argc < first + 2) return usage();
    TrackerParams p;
    double fps = 25, iou = 0.5;
    const char *out = nullptr, *gt_id = nullptr, *res_id = nullptr;
    for (int i = first + 2; i < argc; i++) {
      const std::string a = argv[i];
      if (a == "--hungarian" && track) {
        p.method = AssignmentMethod::Hungarian;
        continue;
      }
      if (i + 1 >= argc) return usage();
      const char* v = argv[++i];
      const auto num = [&] { return number(a.c_str(), v); };
      if (a == "--min-score" && track) p.min_score = float(num());
      else if (a == "--birth-score" && track) p.birth_score = float(num());
      else if (a == "--min-hits" && track) p.min_hits = int(num());
      else if (a == "--max-age" && track) p.max_age = int(num());
      else if (a == "--min-iou" && track) p.min_iou = float(num());
      else if (a == "--report-lost" && track) p.report_lost = int(num());
      else if (a == "--accel-noise" && track) p.filter.accel_noise = num();
      else if (a == "--measurement-noise" && track) p.filter.measurement_noise = num();
      else if (a == "--initial-rate" && track) p.filter.initial_rate = num();
      else if (a == "--birth-overlap" && track) p.birth_overlap = float(num());
      else if (a == "--duplicate-overlap" && track) p.duplicate_overlap = float(num());
      else if (a == "--min-hit-ratio" && track) p.min_hit_ratio = float(num());
      else if (a == "--fps" && track) fps = num();
      else if (a == "--out" && track) out = v;
      else if (a == "--iou" && !one) iou = num();
      else if (a == "--gt-id" && one) gt_id = v;
      else if (a == "--result-id" && one) res_id = v;
      else return usage();
    }
    if (track && !(fps > 0)) throw std::runtime_error("--fps must be positive");
    if (one) return single(readMotCsv(argv[2]), readMotCsv(argv[3]), gt_id, res_id);
    std::vector<MotBox> result;
    std::vector<MotBox> gt;
    if (track) {
      result = trackMotDetections(readMotCsv(argv[2]), p, fps);
      gt = readMotCsv(argv[3]);
      if (out) writeMotCsv(out, result);
    } else {
      gt = readMotCsv(argv[1]);
      result = readMotCsv(argv[2]);
    }
    printMetrics(evaluateMot(gt, result, iou));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-eval-mot: %s\n", e.what());
    return 1;
  }
  return 0;
}
