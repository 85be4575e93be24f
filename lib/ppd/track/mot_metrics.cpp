#include "ppd/track/mot_metrics.hpp"

#include "ppd/track/assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace ppd::track {

double boxOverlap(const cv::Rect2d& a, const cv::Rect2d& b) {
  const double inter = (a & b).area();
  if (inter <= 0) return 0;
  return inter / (a.area() + b.area() - inter);
}

namespace {

// Indices of the boxes of each frame, in file order.
using FrameIndex = std::map<int, std::vector<int>>;

FrameIndex indexFrames(const std::vector<MotBox>& boxes, const char* what) {
  FrameIndex frames;
  for (int i = 0; i < static_cast<int>(boxes.size()); i++) frames[boxes[i].frame].push_back(i);
  for (const auto& [frame, rows] : frames)
    for (std::size_t a = 0; a < rows.size(); a++)
      for (std::size_t b = a + 1; b < rows.size(); b++)
        if (boxes[rows[a]].id == boxes[rows[b]].id)
          throw std::invalid_argument(std::string(what) + ": id " + std::to_string(boxes[rows[a]].id) +
                                      " appears twice in frame " + std::to_string(frame));
  return frames;
}

// Distance 1 - IoU of every pair of a frame, infinite where not matchable.
void frameDistances(const std::vector<MotBox>& gt, const std::vector<int>& g, const std::vector<MotBox>& res,
                    const std::vector<int>& r, double max_distance, CostMatrix& d) {
  d.assign(static_cast<int>(g.size()), static_cast<int>(r.size()));
  for (std::size_t i = 0; i < g.size(); i++)
    for (std::size_t j = 0; j < r.size(); j++) {
      const double dist = 1 - boxOverlap(gt[g[i]].box, res[r[j]].box);
      d(i, j) = dist <= max_distance ? dist : std::numeric_limits<double>::infinity();
    }
}

// MOT16 labels whose boxes neither count nor penalise a result on them.
bool isDistractor(const MotBox& b) {
  return b.class_id == 2 || b.class_id == 7 || b.class_id == 8 || b.class_id == 12 || b.visibility < 0;
}

// Dense 0..n-1 numbers for the ids of `boxes`.
std::map<int, int> denseIds(const std::vector<MotBox>& boxes) {
  std::map<int, int> ids;
  for (const MotBox& b : boxes) ids.emplace(b.id, 0);
  int n = 0;
  for (auto& [id, k] : ids) k = n++;
  return ids;
}

double ratio(double a, double b) { return b > 0 ? a / b : std::numeric_limits<double>::quiet_NaN(); }

}  // namespace

MotMetrics evaluateMot(const std::vector<MotBox>& ground_truth, const std::vector<MotBox>& result, double min_iou) {
  const double max_distance = 1 - min_iou;
  MotMetrics m;
  Assigner assigner;
  Assignment a;
  CostMatrix d;

  // The ground-truth rules.
  const bool mot16 = std::any_of(ground_truth.begin(), ground_truth.end(),
                                 [](const MotBox& b) { return b.class_id > 0; });
  std::vector<MotBox> res = result;
  if (mot16) {
    const FrameIndex all_gt = indexFrames(ground_truth, "ground truth");
    const FrameIndex all_res = indexFrames(res, "result");
    std::vector<char> drop(res.size(), 0);
    for (const auto& [frame, g] : all_gt) {
      const auto r = all_res.find(frame);
      if (r == all_res.end()) continue;
      frameDistances(ground_truth, g, res, r->second, max_distance, d);
      assigner.hungarian(d, kNoGate, a);
      for (std::size_t i = 0; i < g.size(); i++)
        if (a.col_of_row[i] >= 0 && isDistractor(ground_truth[g[i]])) drop[r->second[a.col_of_row[i]]] = 1;
    }
    std::size_t kept = 0;
    for (std::size_t j = 0; j < res.size(); j++)
      if (!drop[j]) res[kept++] = res[j];
    m.dropped_results = static_cast<int>(res.size() - kept);
    res.resize(kept);
  }
  std::vector<MotBox> gt;
  for (const MotBox& b : ground_truth)
    if (b.confidence >= 1 && (!mot16 || b.class_id == 1)) gt.push_back(b);
  m.dropped_gt = static_cast<int>(ground_truth.size() - gt.size());

  const FrameIndex gt_frames = indexFrames(gt, "ground truth");
  const FrameIndex res_frames = indexFrames(res, "result");
  const std::map<int, int> gt_ids = denseIds(gt), res_ids = denseIds(res);
  const int no = static_cast<int>(gt_ids.size()), nh = static_cast<int>(res_ids.size());

  // Per object: the hypothesis it was last matched to, its frames, its
  // matched frames, and whether it has been missed since its last match.
  std::vector<int> last_hyp(no, -1), present(no, 0), tracked(no, 0);
  std::vector<char> missed_since_match(no, 0);
  // Frames in which each (object, hypothesis) pair was matchable, for the identity scores.
  std::vector<int> together(static_cast<std::size_t>(no) * nh, 0);

  std::map<int, int> frame_set;
  for (const auto& f : gt_frames) frame_set[f.first];
  for (const auto& f : res_frames) frame_set[f.first];
  static const std::vector<int> kNone;
  double distance_sum = 0;
  std::vector<int> o, h;
  std::vector<char> o_done, h_done;
  for (const auto& [frame, unused] : frame_set) {
    const auto gi = gt_frames.find(frame);
    const auto ri = res_frames.find(frame);
    const std::vector<int>& g = gi == gt_frames.end() ? kNone : gi->second;
    const std::vector<int>& r = ri == res_frames.end() ? kNone : ri->second;
    o.clear();
    h.clear();
    for (int k : g) o.push_back(gt_ids.at(gt[k].id));
    for (int k : r) h.push_back(res_ids.at(res[k].id));
    const int ng = static_cast<int>(o.size()), nr = static_cast<int>(h.size());
    frameDistances(gt, g, res, r, max_distance, d);
    for (int i = 0; i < ng; i++)
      for (int j = 0; j < nr; j++)
        if (std::isfinite(d(i, j))) together[static_cast<std::size_t>(o[i]) * nh + h[j]]++;

    o_done.assign(ng, 0);
    h_done.assign(nr, 0);
    auto match = [&](int i, int j) {
      o_done[i] = h_done[j] = 1;
      last_hyp[o[i]] = h[j];
      tracked[o[i]]++;
      if (missed_since_match[o[i]]) m.fragmentations++;
      missed_since_match[o[i]] = 0;
      distance_sum += d(i, j);
      m.matches++;
    };
    // 1. Correspondences carried over.
    for (int i = 0; i < ng; i++) {
      if (last_hyp[o[i]] < 0) continue;
      for (int j = 0; j < nr; j++)
        if (!h_done[j] && h[j] == last_hyp[o[i]]) {
          if (std::isfinite(d(i, j))) match(i, j);
          break;
        }
    }
    // 2. The rest by minimum cost.
    for (int i = 0; i < ng; i++)
      for (int j = 0; j < nr; j++)
        if (o_done[i] || h_done[j]) d(i, j) = std::numeric_limits<double>::infinity();
    assigner.hungarian(d, kNoGate, a);
    for (int i = 0; i < ng; i++) {
      const int j = a.col_of_row[i];
      if (j < 0 || o_done[i]) continue;
      if (last_hyp[o[i]] >= 0 && last_hyp[o[i]] != h[j]) m.id_switches++;
      match(i, j);
    }
    for (int i = 0; i < ng; i++) {
      present[o[i]]++;
      if (!o_done[i]) {
        m.misses++;
        if (last_hyp[o[i]] >= 0) missed_since_match[o[i]] = 1;
      }
    }
    for (int j = 0; j < nr; j++) m.false_positives += !h_done[j];
  }
  // A miss run counts as a fragmentation only once the object is matched
  // again, which match() did; runs left open at the end do not count.

  m.frames = static_cast<int>(frame_set.size());
  m.gt_tracks = no;
  m.result_tracks = nh;
  m.gt_boxes = static_cast<int>(gt.size());
  m.result_boxes = static_cast<int>(res.size());
  for (int k = 0; k < no; k++) {
    const double share = static_cast<double>(tracked[k]) / present[k];
    if (share >= 0.8) m.mostly_tracked++;
    else if (share >= 0.2) m.partially_tracked++;
    else m.mostly_lost++;
  }
  m.mota = 1 - ratio(m.misses + m.false_positives + m.id_switches, m.gt_boxes);
  m.motp = ratio(distance_sum, m.matches);
  m.recall = ratio(m.matches, m.gt_boxes);
  m.precision = ratio(m.matches, m.matches + m.false_positives);

  // Identity: the one-to-one trajectory matching with the most shared frames.
  CostMatrix shared(no, nh);
  for (int i = 0; i < no; i++)
    for (int j = 0; j < nh; j++) shared(i, j) = -together[static_cast<std::size_t>(i) * nh + j];
  assigner.hungarian(shared, kNoGate, a);
  m.idtp = static_cast<int>(std::lround(-a.cost));
  m.idfp = m.result_boxes - m.idtp;
  m.idfn = m.gt_boxes - m.idtp;
  m.idp = ratio(m.idtp, m.result_boxes);
  m.idr = ratio(m.idtp, m.gt_boxes);
  m.idf1 = ratio(2.0 * m.idtp, m.gt_boxes + m.result_boxes);
  return m;
}

SingleObjectScore scoreSingleObject(const std::vector<MotBox>& truth_track, const std::vector<MotBox>& result_track,
                                    double success_overlap) {
  std::map<int, cv::Rect2d> result_at;
  for (const MotBox& b : result_track) result_at[b.frame] = b.box;
  std::map<int, cv::Rect2d> truth_at;
  for (const MotBox& b : truth_track) truth_at[b.frame] = b.box;
  SingleObjectScore s;
  double sum = 0;
  for (const auto& [frame, box] : truth_at) {
    const auto r = result_at.find(frame);
    const double overlap = r == result_at.end() ? 0 : boxOverlap(box, r->second);
    sum += overlap;
    s.successes += overlap > success_overlap;
    s.frames++;
  }
  s.accuracy = ratio(sum, s.frames);
  s.success_rate = ratio(s.successes, s.frames);
  return s;
}

}  // namespace ppd::track
