// ppd-eval-visual: the visual trackers on their own, on rendered sequences,
// with the paper's single-object measures (section 8.2.3).
//
//   ppd-eval-visual [--scenarios overtake,pedestrian-crossing] [--seed 2] [--textures DIR]
//                   [--width 1280] [--height 720] [--min-height 25] [--max-frames 150]
//
// Renders the scenarios (ppd's scenario library) and makes one sequence of
// every road user: from the first frame where it is at least --min-height
// pixels tall and less than 20 % hidden, for up to --max-frames frames
// while it stays in view. Each tracker starts from the ground-truth box of
// that first frame and is then on its own (each frame's prediction is its
// last find); it is scored against the ground-truth visible boxes of the
// following frames: mean VOC overlap (accuracy) and the share of frames
// above 0.5 (success rate), averaged over the sequences of each class, as
// the paper's tables are. Trackers: partition histograms with equation 5
// (P-ML), the HSV template (TM) and plain mean-shift (MS), on every class.
#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"
#include "ppd/sim/scenario.hpp"
#include "ppd/track/mot_metrics.hpp"
#include "ppd/track/visual_trackers.hpp"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace ppd;

namespace {

struct Sequence {
  int object = 0;
  bool pedestrian = false;
  long long first = 0;
  std::vector<cv::Rect> truth;  // visible boxes, frame first + k
};

struct Score {
  double accuracy = 0, success = 0;
  int sequences = 0;
  double ms = 0;
  long calls = 0;
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenarios = "overtake,pedestrian-crossing", textures;
  int width = 1280, height = 720, min_height = 25, max_frames = 150;
  uint64_t seed = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const char* v = argv[i + 1];
    if (a == "--scenarios") scenarios = v;
    else if (a == "--seed") seed = std::strtoull(v, nullptr, 10);
    else if (a == "--textures") textures = v;
    else if (a == "--width") width = std::atoi(v);
    else if (a == "--height") height = std::atoi(v);
    else if (a == "--min-height") min_height = std::atoi(v);
    else if (a == "--max-frames") max_frames = std::atoi(v);
    else {
      std::fprintf(stderr, "usage: ppd-eval-visual [--scenarios a,b] [--seed N] [--textures DIR] [--width W] "
                           "[--height H] [--min-height PX] [--max-frames N]\n");
      return 2;
    }
  }
  cv::setNumThreads(1);
  try {
    std::vector<sim::Scenario> chapters;
    for (const std::string& name : split(scenarios)) {
      const std::string path = std::filesystem::exists(name) ? name : std::string(PPD_SCENARIO_SOURCE_DIR) + "/" + name + ".json";
      chapters.push_back(sim::Scenario::load(path, seed));
    }
    sim::Drive drive(chapters);
    sim::RenderOptions opts;
    opts.noise_sigma = 1.0;
    opts.texture_folder = textures;
    sim::Renderer renderer(drive.camera(), width, height, seed, opts);

    // Pass 1: the sequences, from the ground truth.
    std::map<int, Sequence> open;
    std::vector<Sequence> done;
    std::vector<sim::ObjectView> views;
    std::vector<cv::Mat> frames;
    cv::Mat img;
    for (long long f = 0; f < drive.frameCount(); f++) {
      const sim::FrameState& state = drive.frame(f);
      renderer.render(state, drive.road(), img, &views);
      frames.push_back(img.clone());
      std::map<int, const sim::ObjectView*> seen;
      for (const sim::ObjectView& v : views) seen[v.index] = &v;
      for (auto it = open.begin(); it != open.end();) {
        const auto s = seen.find(it->first);
        const bool full = int(it->second.truth.size()) >= max_frames;
        if (s == seen.end() || s->second->visible_box.area() == 0 || full) {
          if (it->second.truth.size() >= 10) done.push_back(it->second);
          it = open.erase(it);
        } else {
          it->second.truth.push_back(s->second->visible_box);
          ++it;
        }
      }
      std::map<int, bool> started;
      for (const Sequence& s : done) started[s.object] = true;
      for (const sim::ObjectState& o : state.objects) {
        const auto s = seen.find(o.index);
        if (s == seen.end() || open.count(o.index) || started.count(o.index)) continue;
        const sim::ObjectView& v = *s->second;
        if (v.visible_box.height < min_height || v.occlusion > 0.2) continue;
        // Not cut by the frame's edge.
        if (v.box.x <= 0 || v.box.y <= 0 || v.box.x + v.box.width >= width || v.box.y + v.box.height >= height) continue;
        Sequence q;
        q.object = o.index;
        q.pedestrian = o.kind == sim::ActorKind::Pedestrian;
        q.first = f;
        q.truth.push_back(v.visible_box);
        open[o.index] = q;
      }
    }
    for (auto& [id, s] : open)
      if (s.truth.size() >= 10) done.push_back(s);

    // Pass 2: each tracker over each sequence.
    const std::pair<const char*, track::VisualTrackerKind> kinds[] = {
        {"P-ML", track::VisualTrackerKind::PartitionHistogram},
        {"TM", track::VisualTrackerKind::HsvTemplate},
        {"MS", track::VisualTrackerKind::MeanShift}};
    std::map<std::string, Score> scores;
    std::printf("%zu frames %dx%d, %zu sequences\n%-10s %-6s %6s %6s %8s %8s\n", frames.size(), width, height,
                done.size(), "class", "tracker", "object", "frames", "accuracy", "success");
    for (const Sequence& s : done) {
      const char* cls = s.pedestrian ? "pedestrian" : "vehicle";
      std::vector<track::MotBox> truth;
      for (std::size_t k = 1; k < s.truth.size(); k++)
        truth.push_back({int(s.first + k), 1, cv::Rect2d(s.truth[k]), 1, -1, -1});
      for (const auto& [name, kind] : kinds) {
        track::VisualTrackerParams p;
        p.min_confidence = 0;  // on its own: always take the best place
        auto tracker = track::makeVisualTracker(kind, p);
        cv::Rect2f box(s.truth[0]);
        std::vector<track::MotBox> result;
        Score& sc = scores[std::string(cls) + " " + name];
        if (tracker->init(frames[s.first], {0, 0}, box)) {
          for (std::size_t k = 1; k < s.truth.size(); k++) {
            const cv::Mat& frame = frames[s.first + k];
            const cv::Rect r = tracker->region(box, frame.size());
            if (r.empty()) break;
            cv::Rect2f found;
            double confidence = 0;
            const auto t0 = std::chrono::steady_clock::now();
            const bool ok = tracker->track(frame(r), r.tl(), box, found, confidence);
            sc.ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
            sc.calls++;
            if (!ok) break;
            box = found;
            result.push_back({int(s.first + k), 1, cv::Rect2d(box), 1, -1, -1});
          }
        }
        const track::SingleObjectScore one = track::scoreSingleObject(truth, result);
        std::printf("%-10s %-6s %6d %6d %8.3f %8.3f\n", cls, name, s.object, one.frames, one.accuracy,
                    one.success_rate);
        sc.accuracy += one.accuracy;
        sc.success += one.success_rate;
        sc.sequences++;
      }
    }
    std::printf("\nmean over sequences\n%-10s %-6s %9s %8s %8s %10s\n", "class", "tracker", "sequences", "accuracy",
                "success", "ms/frame");
    for (const auto& [key, sc] : scores) {
      const std::string cls = key.substr(0, key.find(' ')), name = key.substr(key.find(' ') + 1);
      std::printf("%-10s %-6s %9d %8.3f %8.3f %10.3f\n", cls.c_str(), name.c_str(), sc.sequences,
                  sc.accuracy / sc.sequences, sc.success / sc.sequences, sc.calls ? sc.ms / sc.calls : 0.0);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-eval-visual: %s\n", e.what());
    return 1;
  }
  return 0;
}
