// ppd-eval-mot: multi-object tracking scores (MOTChallenge rules, IoU 0.5).
//
//   ppd-eval-mot GT.csv RESULT.csv [--iou 0.5]
//       CLEAR MOT and identity scores of a MOTChallenge result.
//   ppd-eval-mot --track DET.csv GT.csv [--hungarian] [--min-score S] [--birth-score S]
//                [--min-hits N] [--max-age N] [--min-iou X] [--report-lost N] [--fps F]
//                [--accel-noise A] [--measurement-noise M] [--initial-rate R] [--out RESULT.csv]
//       runs the tracker on the detections alone (no images), then scores it;
//       unset options keep the TrackerParams defaults.
//   ppd-eval-mot --single GT.csv RESULT.csv [--gt-id N] [--result-id N]
//       the paper's single-object measures (mean VOC overlap, success rate
//       at 0.5) of one ground-truth track (the only one, or --gt-id) against
//       one result track (--result-id, or the one overlapping it most).
//
// One line per metric, `NAME VALUE`, then a one-line `summary`.
#include "ppd/track/mot_metrics.hpp"
#include "ppd/track/mot_sequence.hpp"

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

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  try {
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
