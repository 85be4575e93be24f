// ppd-eval-inpainting: what the inpainting verification of pedestrian
// candidates (paper section 5, equation 4) removes and what it costs, at the
// same detector threshold with and without it (times in CPU ms of one
// thread), on three kinds of frames:
//   - rendered drives (the simulator in-process: the same frames and ground
//     truth as ppdsimsrc scenario=NAME seed=N, the road from the camera),
//   - the labelled KITTI object frames (the road from P2, 1.65 m up),
//   - dashcam clips with no pedestrian in them: every pedestrian found there
//     is a false positive (1280x720, 70° field of view, 1.3 m up).
//
//   ppd-eval-inpainting [--data DIR] [--scenarios a,b] [--seeds 1,2] [--every 5]
//       [--clip-every 10] [--detector hog-dalal-triggs|hog-daimler|dnn] [--model FILE]
//       [--hog-threshold M]
//       [--method exemplar|telea|navier-stokes|shift-map[,...]] [--threshold 0.35]
//       [--working-height 48] [--shift 2] [--tolerance 24] [--margin 0.25]
//       [--no-shape] [--gray] [--sweep] [--timing]
//
// --method, --working-height, --shift and --tolerance take comma-separated
// lists: every combination is verified and reported. --timing only times
// each on boxes 40 to 320 px tall in a KITTI frame.
//
// The detector runs once per frame without verification; every pedestrian
// candidate it returns is then verified exactly as RoadUserDetector does
// with verify_pedestrians (after the road's cut, on the colour frame unless
// --gray), so one run gives the figures for every threshold (--sweep) and
// for each inpainting method listed.
#include "ppd/detect/evaluation.hpp"
#include "ppd/detect/inpainting_verifier.hpp"
#include "ppd/detect/road_user_detector.hpp"
#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"
#include "tool_text.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

using namespace ppd::det;

namespace {

using ppd::tools::splitList;

// CPU time of this thread, ms: the machine is shared, and wall-clock time
// would count the other jobs' share of it.
struct Clock {
  using time_point = double;
  static double now() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
  }
};
double msSince(double t0) { return Clock::now() - t0; }

// One data set's frames: the candidates, their dissimilarities and the cost.
struct Tally {
  std::string name;
  std::vector<std::vector<Detection>> dets;  // pedestrian candidates only
  std::vector<std::vector<TruthBox>> truth;
  // Per verifier: the dissimilarity of each candidate, and the time taken.
  std::vector<std::vector<std::vector<float>>> scores;
  std::vector<double> verify_ms;
  double detect_ms = 0;
  long long candidates = 0;
};

struct Counts {
  int tp = 0, fp = 0;
  double ap = 0;
  int near = 0;  // kept boxes on a real pedestrian but misplaced (IoU 0.1 to 0.5)
};

// `verifier` < 0: no verification.
Counts count(const Tally& t, float threshold, int verifier) {
  std::vector<std::vector<Detection>> kept(t.dets.size());
  for (std::size_t f = 0; f < t.dets.size(); f++)
    for (std::size_t i = 0; i < t.dets[f].size(); i++)
      if (verifier < 0 || t.scores[std::size_t(verifier)][f][i] > threshold) kept[f].push_back(t.dets[f][i]);
  const ApResult r = averagePrecision(kept, t.truth, ObjectClass::Pedestrian);
  Counts c{r.true_positives, r.false_positives, r.ap, 0};
  for (std::size_t f = 0; f < kept.size(); f++)
    for (const Detection& d : kept[f]) {
      float best = 0;
      for (const TruthBox& g : t.truth[f])
        if (g.object_class == ObjectClass::Pedestrian) best = std::max(best, intersectionOverUnion(d.box, g.box));
      c.near += best > 0.1f && best < 0.5f;
    }
  return c;
}

double percentDrop(int before, int after) { return before ? 100.0 * (before - after) / before : 0.0; }

void report(const Tally& t, const std::vector<InpaintingVerifier>& verifiers, float threshold, bool sweep) {
  const std::size_t frames = t.dets.size();
  if (frames == 0) return;
  const Counts off = count(t, threshold, -1);
  std::printf("\n%s: %zu frames, %lld pedestrian candidates\n", t.name.c_str(), frames, t.candidates);
  std::printf("  without       TP %d  FP %d (%d on a pedestrian, misplaced)  AP %.3f; detection %.1f CPU ms per frame\n",
              off.tp, off.fp, off.near, off.ap, t.detect_ms / frames);
  for (std::size_t v = 0; v < verifiers.size(); v++) {
    const Counts on = count(t, threshold, int(v));
    const InpaintingParams& vp = verifiers[v].params();
    std::printf("  %s, working height %d, shift %d, tolerance %d:\n", inpaintMethodName(vp.method), vp.working_height,
                vp.shift_radius, vp.pixel_tolerance);
    std::printf("  %-13s TP %d  FP %d (%d misplaced)  AP %.3f (threshold %.2f): FP removed %.1f %%, TP lost %.1f %%\n",
                "", on.tp, on.fp, on.near, on.ap, double(threshold), percentDrop(off.fp, on.fp),
                percentDrop(off.tp, on.tp));
    std::printf("  %-13s verification %.2f CPU ms per frame (+%.1f %%), %.3f ms per candidate\n", "",
                t.verify_ms[v] / frames, t.detect_ms > 0 ? 100.0 * t.verify_ms[v] / t.detect_ms : 0.0,
                t.candidates ? t.verify_ms[v] / t.candidates : 0.0);
    if (!sweep) continue;
    std::printf("  %9s %6s %6s %10s %10s %6s\n", "threshold", "TP", "FP", "FP removed", "TP lost", "AP");
    for (float th = 0.05f; th < 0.801f; th += 0.05f) {
      const Counts c = count(t, th, int(v));
      std::printf("  %9.2f %6d %6d %9.1f%% %9.1f%% %6.3f\n", double(th), c.tp, c.fp, percentDrop(off.fp, c.fp),
                  percentDrop(off.tp, c.tp), c.ap);
    }
  }
}

struct Runner {
  RoadUserDetector detector;
  std::vector<InpaintingVerifier> verifiers;
  bool gray_only = false;
  std::vector<Detection> found;
  cv::Mat gray;

  void frame(const cv::Mat& bgr, const ppd::GroundPlane& road, std::vector<TruthBox> truth, Tally& t) {
    cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
    auto t0 = Clock::now();
    detector.detect(bgr, gray, &road, found);
    t.detect_ms += msSince(t0);
    t.dets.emplace_back();
    for (const Detection& d : found)
      if (d.object_class == ObjectClass::Pedestrian) t.dets.back().push_back(d);
    const cv::Mat& image = gray_only ? gray : bgr;
    t.scores.resize(verifiers.size());
    t.verify_ms.resize(verifiers.size());
    for (std::size_t v = 0; v < verifiers.size(); v++) {
      t.scores[v].emplace_back();
      t0 = Clock::now();
      for (const Detection& d : t.dets.back())
        t.scores[v].back().push_back(verifiers[v].dissimilarity(image, cv::Rect(d.box)));
      t.verify_ms[v] += msSince(t0);
    }
    t.candidates += (long long)t.dets.back().size();
    t.truth.push_back(std::move(truth));
  }
};

void renderedDrive(Runner& run, const std::string& file, uint64_t seed, int every, Tally& t) {
  ppd::sim::Drive drive({ppd::sim::Scenario::load(file, seed)});
  ppd::sim::RenderOptions opts;
  opts.noise_sigma = 1.0;  // as ppd-sim renders
  const ppd::sim::CameraSpec& cam = drive.camera();
  ppd::sim::Renderer renderer(cam, cam.width, cam.height, seed, opts);
  const ppd::GroundPlane road(renderer.intrinsics(), renderer.mount());
  cv::Mat bgr;
  std::vector<ppd::sim::ObjectView> views;
  for (long long f = 0; f < drive.frameCount(); f++) {
    const ppd::sim::FrameState& state = drive.frame(f);
    if (f % every) continue;
    renderer.render(state, drive.road(), bgr, &views);
    // As ppd-eval-detection --sim scores it: under 25 px visible or more
    // than half hidden neither counts nor counts against.
    std::vector<TruthBox> truth;
    for (const ppd::sim::ObjectView& v : views) {
      TruthBox b;
      b.box = cv::Rect2f(v.box);
      for (const ppd::sim::ObjectState& o : state.objects)
        if (o.index == v.index)
          b.object_class = o.kind == ppd::sim::ActorKind::Pedestrian ? ObjectClass::Pedestrian : ObjectClass::Vehicle;
      b.ignore = v.visible_box.height < 25 || v.occlusion > 0.5;
      truth.push_back(b);
    }
    run.frame(bgr, road, std::move(truth), t);
  }
}

void kitti(Runner& run, const std::string& dir, Tally& t) {
  for (const std::string& id : kittiFrameIds(dir)) {
    const cv::Mat bgr = cv::imread(dir + "/image_2/" + id + ".png");
    if (bgr.empty()) throw std::runtime_error("cannot read " + dir + "/image_2/" + id + ".png");
    const ppd::GroundPlane road(readKittiColourCamera(dir + "/calib/" + id + ".txt", bgr.size()), {1.65, 0.0});
    run.frame(bgr, road, readKittiLabels(dir + "/label_2/" + id + ".txt"), t);
  }
}

void clip(Runner& run, const std::string& path, int every, Tally& t) {
  cv::VideoCapture cap(path);
  if (!cap.isOpened()) throw std::runtime_error("cannot open " + path);
  const ppd::GroundPlane road(ppd::Intrinsics::fromHorizontalFov(1280, 720, 70), {1.3, 0.0});
  cv::Mat f, bgr;
  for (long long n = 0; cap.read(f); n++) {
    if (n % every) continue;
    cv::resize(f, bgr, cv::Size(1280, 720), 0, 0, cv::INTER_LINEAR);
    run.frame(bgr, road, {}, t);
  }
}

// dissimilarity() on boxes of typical pedestrian heights in a KITTI frame.
void timeBySize(InpaintingVerifier& v, const cv::Mat& bgr, bool gray_only) {
  cv::Mat image = bgr;
  if (gray_only) cv::cvtColor(bgr, image, cv::COLOR_BGR2GRAY);
  std::printf("\nCPU ms per candidate by box height (%s, %s, working height %d, shift %d):\n",
              inpaintMethodName(v.params().method), gray_only ? "grey" : "colour", v.params().working_height,
              v.params().shift_radius);
  for (int h : {40, 80, 160, 320}) {
    if (h > image.rows) break;
    // 40 boxes across the frame, or as many as fit in half a second (shift-map).
    int reps = 0;
    const auto t0 = Clock::now();
    for (; reps < 40 && (reps == 0 || msSince(t0) < 500); reps++) {
      const int x = (97 * reps) % std::max(1, image.cols - h / 3);
      v.dissimilarity(image, cv::Rect(x, std::max(0, image.rows / 2 - h / 2), h / 3, h));
    }
    std::printf("  %3d px: %.3f ms\n", h, msSince(t0) / reps);
  }
}

int usage() {
  std::fprintf(stderr,
               "usage: ppd-eval-inpainting [--data DIR] [--scenarios a,b] [--seeds 1,2] [--every 5] [--clip-every 10]\n"
               "         [--detector hog-dalal-triggs|hog-daimler|dnn] [--model FILE] [--hog-threshold M]\n"
               "         [--method exemplar|telea|navier-stokes|shift-map[,...]] [--threshold T] [--working-height H]\n"
               "         [--shift R] [--tolerance T] [--margin M] [--no-shape] [--gray] [--sweep] [--timing]\n"
               "       (--method, --working-height, --shift, --tolerance: comma-separated lists)\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  const char* env = std::getenv("PPD_SHARED_DATA");
  std::string data = env ? env : std::string(PPD_SOURCE_ROOT) + "/../shared/data";
  std::vector<std::string> scenarios = {"pedestrian-crossing", "sudden-stop-pedestrian"};
  std::vector<std::string> seeds = {"1", "2", "3"};
  int every = 5, clip_every = 10;
  bool sweep = false, gray_only = false, timing = false;
  RoadUserParams rp;
  InpaintingParams ip;
  std::vector<InpaintMethod> methods = {ip.method};
  std::vector<std::string> heights = {std::to_string(ip.working_height)}, shifts = {std::to_string(ip.shift_radius)},
                           tolerances = {std::to_string(ip.pixel_tolerance)};
  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--sweep") sweep = true;
    else if (a == "--timing") timing = true;
    else if (a == "--gray") gray_only = true;
    else if (a == "--no-shape") ip.shape_prior = false;
    else if (has && a == "--data") data = argv[++i];
    else if (has && a == "--scenarios") scenarios = splitList(argv[++i]);
    else if (has && a == "--seeds") seeds = splitList(argv[++i]);
    else if (has && a == "--every") every = std::max(1, std::atoi(argv[++i]));
    else if (has && a == "--clip-every") clip_every = std::max(1, std::atoi(argv[++i]));
    else if (has && a == "--model") rp.dnn.model = argv[++i];
    else if (has && a == "--hog-threshold") rp.people_threshold = std::atof(argv[++i]);
    else if (has && a == "--threshold") ip.threshold = float(std::atof(argv[++i]));
    else if (has && a == "--working-height") heights = splitList(argv[++i]);
    else if (has && a == "--shift") shifts = splitList(argv[++i]);
    else if (has && a == "--tolerance") tolerances = splitList(argv[++i]);
    else if (has && a == "--margin") ip.margin = float(std::atof(argv[++i]));
    else if (has && a == "--detector") {
      const std::string d = argv[++i];
      rp.backend = d == "dnn" ? Backend::Dnn : d == "hog-daimler" ? Backend::HogDaimler : Backend::HogDalalTriggs;
    } else if (has && a == "--method") {
      methods.clear();
      for (const std::string& m : splitList(argv[++i]))
        methods.push_back(m == "telea" ? InpaintMethod::Telea
                          : m == "navier-stokes" ? InpaintMethod::NavierStokes
                          : m == "shift-map" ? InpaintMethod::ShiftMap
                                             : InpaintMethod::Exemplar);
    } else {
      return usage();
    }
  }
  cv::setNumThreads(1);  // one core: the figures are per core
  try {
    Runner run{RoadUserDetector(rp), {}, gray_only, {}, {}};
    for (InpaintMethod m : methods)
      for (const std::string& h : heights)
        for (const std::string& r : shifts)
          for (const std::string& tol : tolerances) {
            ip.method = m;
            ip.working_height = std::stoi(h);
            ip.shift_radius = std::stoi(r);
            ip.pixel_tolerance = std::stoi(tol);
            run.verifiers.emplace_back(ip);
          }
    std::printf("ppd-eval-inpainting: %s (HOG people threshold %s), %s, margin %.2f, shape prior %s\n",
                run.detector.name(), std::isnan(rp.people_threshold) ? "the model's" : std::to_string(rp.people_threshold).c_str(),
                gray_only ? "grey" : "colour", double(ip.margin), ip.shape_prior ? "on" : "off");
    const std::string kitti_dir = data + "/detection/kitti-object";
    const std::string frame = kitti_dir + "/image_2/000000.png";
    if (timing) {
      if (!std::filesystem::exists(frame)) throw std::runtime_error("no KITTI frame " + frame);
      for (InpaintingVerifier& v : run.verifiers) timeBySize(v, cv::imread(frame), gray_only);
      return 0;
    }
    std::vector<Tally> sets;
    Tally sim{"rendered drives (" + std::to_string(scenarios.size()) + " scenarios x " + std::to_string(seeds.size()) +
              " seeds, every " + std::to_string(every) + "th frame)"};
    for (const std::string& s : scenarios)
      for (const std::string& seed : seeds)
        renderedDrive(run, std::string(PPD_SOURCE_ROOT) + "/scenarios/" + s + ".json", std::stoull(seed), every, sim);
    sets.push_back(std::move(sim));
    if (std::filesystem::exists(kitti_dir)) {
      Tally k{"KITTI object frames"};
      kitti(run, kitti_dir, k);
      sets.push_back(std::move(k));
    }
    std::vector<std::string> clips;
    if (std::filesystem::exists(data + "/dashcam"))
      for (const auto& e : std::filesystem::directory_iterator(data + "/dashcam"))
        if (e.path().extension() == ".mp4") clips.push_back(e.path().string());
    std::sort(clips.begin(), clips.end());
    if (!clips.empty()) {
      Tally c{"dashcam clips, no pedestrians (" + std::to_string(clips.size()) + ", every " + std::to_string(clip_every) +
              "th frame)"};
      for (const std::string& path : clips) clip(run, path, clip_every, c);
      sets.push_back(std::move(c));
    }
    for (const Tally& t : sets) report(t, run.verifiers, ip.threshold, sweep);
    if (std::filesystem::exists(frame))
      for (InpaintingVerifier& v : run.verifiers) timeBySize(v, cv::imread(frame), gray_only);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-eval-inpainting: %s\n", e.what());
    return 1;
  }
  return 0;
}
