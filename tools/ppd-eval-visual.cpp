// ppd-eval-visual: the visual trackers on their own, on rendered sequences,
// with the paper's single-object measures (section 8.2.3).
//
//   ppd-eval-visual [--scenarios overtake,pedestrian-crossing] [--seed 2] [--textures DIR]
//                   [--width 1280] [--height 720] [--min-height 25] [--max-frames 150] [--motion 0.7]
//
// Renders the scenarios (ppd's scenario library, or JSON files) and makes one sequence of
// every road user: from the first frame where it is at least --min-height
// pixels tall and less than 20 % hidden, for up to --max-frames frames
// while it stays in view. Each tracker starts from the ground-truth box of
// that first frame and is then on its own: each frame it searches near its
// last find moved on by --motion times the change between its last two
// finds (position and size; 0: the last find itself), the same for every
// tracker. It is scored against the ground-truth visible boxes of the
// following frames: mean VOC overlap (accuracy) and the share of frames
// above 0.5 (success rate), averaged over the sequences of each class, as
// the paper's tables are. Trackers: partition histograms with equation 5
// (P-ML), the HSV template (TM) and plain mean-shift (MS), on every class.
#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"
#include "ppd/sim/scenario.hpp"
#include "ppd/track/mot_metrics.hpp"
#include "ppd/track/visual_trackers.hpp"
#include "tool_text.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

using namespace ppd;

namespace {

using ppd::tools::splitList;

struct Sequence {
  int object = 0;
  bool pedestrian = false;
  long long first = 0;
};

struct Score {
  double accuracy = 0, success = 0;
  int sequences = 0;
  double ms = 0;
  long calls = 0;
};

// Where the next find is expected: the last one moved and scaled on by
// `motion` times the change between the last two (0: where it was).
cv::Rect2f predict(const cv::Rect2f& previous, const cv::Rect2f& last, double motion) {
  const double grow = std::pow(double(last.height) / std::max(1.0f, previous.height), motion);
  const double cx = last.x + last.width / 2.0 + motion * ((last.x + last.width / 2.0) - (previous.x + previous.width / 2.0));
  const double cy = last.y + last.height / 2.0 + motion * ((last.y + last.height / 2.0) - (previous.y + previous.height / 2.0));
  const double w = last.width * grow, h = last.height * grow;
  return cv::Rect2f(float(cx - w / 2), float(cy - h / 2), float(w), float(h));
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenarios = "overtake,pedestrian-crossing", textures;
  int width = 1280, height = 720, min_height = 25, max_frames = 150;
  double motion = 0.7;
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
    else if (a == "--motion") motion = std::atof(v);
    else {
      std::fprintf(stderr, "usage: ppd-eval-visual [--scenarios a,b] [--seed N] [--textures DIR] [--width W] "
                           "[--height H] [--min-height PX] [--max-frames N] [--motion 0.7]\n");
      return 2;
    }
  }
  cv::setNumThreads(1);
  try {
    std::vector<sim::Scenario> chapters;
    for (const std::string& name : splitList(scenarios)) {
      const std::string path = std::filesystem::exists(name) ? name : std::string(PPD_SCENARIO_SOURCE_DIR) + "/" + name + ".json";
      chapters.push_back(sim::Scenario::load(path, seed));
    }
    sim::Drive drive(chapters);
    sim::RenderOptions opts;
    opts.noise_sigma = 1.0;
    opts.texture_folder = textures;
    sim::Renderer renderer(drive.camera(), width, height, seed, opts);

    // One pass: a sequence opens when an object first qualifies; its
    // trackers start from that frame's ground truth and step on every frame
    // it stays in view.
    const std::pair<const char*, track::VisualTrackerKind> kinds[] = {
        {"P-ML", track::VisualTrackerKind::PartitionHistogram},
        {"TM", track::VisualTrackerKind::HsvTemplate},
        {"MS", track::VisualTrackerKind::MeanShift}};
    struct Run {
      std::unique_ptr<track::VisualTracker> tracker;
      cv::Rect2f box, previous;  // the last two finds (the first frame's truth before that)
      bool lost = false;
      std::vector<track::MotBox> result;
    };
    struct Open {
      Sequence seq;
      std::vector<track::MotBox> truth;
      std::vector<Run> runs;
    };
    std::map<int, Open> open;
    std::map<int, bool> started;
    std::map<std::string, Score> scores;
    int sequences = 0;
    const auto close = [&](Open& o) {
      if (o.truth.size() < 10) return;
      sequences++;
      const char* cls = o.seq.pedestrian ? "pedestrian" : "vehicle";
      for (std::size_t k = 0; k < o.runs.size(); k++) {
        const track::SingleObjectScore one = track::scoreSingleObject(o.truth, o.runs[k].result);
        std::printf("%-10s %-6s %6d %6d %8.3f %8.3f\n", cls, kinds[k].first, o.seq.object, one.frames, one.accuracy,
                    one.success_rate);
        Score& sc = scores[std::string(cls) + " " + kinds[k].first];
        sc.accuracy += one.accuracy;
        sc.success += one.success_rate;
        sc.sequences++;
      }
    };
    std::printf("%-10s %-6s %6s %6s %8s %8s\n", "class", "tracker", "object", "frames", "accuracy", "success");
    std::vector<sim::ObjectView> views;
    cv::Mat img;
    long long frames = 0;
    for (long long f = 0; f < drive.frameCount(); f++, frames++) {
      const sim::FrameState& state = drive.frame(f);
      renderer.render(state, drive.road(), img, &views);
      std::map<int, const sim::ObjectView*> seen;
      for (const sim::ObjectView& v : views) seen[v.index] = &v;
      for (auto it = open.begin(); it != open.end();) {
        Open& o = it->second;
        const auto s = seen.find(it->first);
        if (s == seen.end() || s->second->visible_box.area() == 0 || int(o.truth.size()) >= max_frames) {
          close(o);
          it = open.erase(it);
          continue;
        }
        o.truth.push_back({int(f), 1, cv::Rect2d(s->second->visible_box), 1, -1, -1});
        for (std::size_t k = 0; k < o.runs.size(); k++) {
          Run& run = o.runs[k];
          if (run.lost) continue;
          const cv::Rect2f predicted = predict(run.previous, run.box, motion);
          const cv::Rect r = run.tracker->region(predicted, img.size());
          cv::Rect2f found;
          double confidence = 0;
          const auto t0 = std::chrono::steady_clock::now();
          const bool ok = !r.empty() && run.tracker->track(img(r), r.tl(), predicted, found, confidence);
          Score& sc = scores[std::string(o.seq.pedestrian ? "pedestrian" : "vehicle") + " " + kinds[k].first];
          sc.ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
          sc.calls++;
          if (!ok) {
            run.lost = true;
            continue;
          }
          run.previous = run.box;
          run.box = found;
          run.result.push_back({int(f), 1, cv::Rect2d(found), 1, -1, -1});
        }
        ++it;
      }
      for (const sim::ObjectState& obj : state.objects) {
        const auto s = seen.find(obj.index);
        if (s == seen.end() || open.count(obj.index) || started.count(obj.index)) continue;
        const sim::ObjectView& v = *s->second;
        if (v.visible_box.height < min_height || v.occlusion > 0.2) continue;
        // Not cut by the frame's edge.
        if (v.box.x <= 0 || v.box.y <= 0 || v.box.x + v.box.width >= width || v.box.y + v.box.height >= height) continue;
        started[obj.index] = true;
        Open o;
        o.seq.object = obj.index;
        o.seq.pedestrian = obj.kind == sim::ActorKind::Pedestrian;
        o.seq.first = f;
        for (const auto& kind : kinds) {
          track::VisualTrackerParams p;
          p.min_confidence = 0;  // on its own: always take the best place
          Run run;
          run.tracker = track::makeVisualTracker(kind.second, p);
          run.box = run.previous = cv::Rect2f(v.visible_box);
          run.lost = !run.tracker->init(img, {0, 0}, run.box);
          o.runs.push_back(std::move(run));
        }
        open[obj.index] = std::move(o);
      }
    }
    for (auto& [id, o] : open) close(o);
    std::printf("%lld frames %dx%d, %d sequences\n", frames, width, height, sequences);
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
