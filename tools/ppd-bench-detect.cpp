// ppd-bench-detect: per-frame cost of ppddetect's backends at 1280x720 on one
// core, side by side in one run on the same frames of a real dashcam clip:
// plain multi-scale HOG, HOG confined to the road, the default (people and
// vehicles on the road), and each DNN family found under MODELS_DIR.
//
//   ppd-bench-detect CLIP.mp4 [MODELS_DIR] [--frames 30] [--hfov 70] [--height 1.3] [--only TEXT] [--stages]
//                    [--input-size 320,416] [--threads 1]
//
// --only runs just the configurations whose name contains TEXT (profiling);
// --stages also prints where each configuration's time goes, stage by stage
// (thread CPU ms a frame, and the process's, which counts OpenCV's workers).
// --input-size runs every DNN configuration at each of these square sides
// (ppddetect's model-input-size; 0, the default: the model's own); a model
// that cannot run at one prints why in its row. --threads gives OpenCV that
// many threads (0: its default for the machine); with more than one, the
// thread's CPU time leaves out the workers': compare the process's CPU and
// the wall time, also printed.
//
// Each configuration's first frame is timed apart ("first ms") and left out
// of the mean and max: it pays the one-time setup (buffers first touched,
// the road's row table), which a stream pays once, not per frame.
#include "cpu_clock.hpp"
#include "ppd/detect/road_user_detector.hpp"
#include "ppd/profile.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: ppd-bench-detect CLIP.mp4 [MODELS_DIR] [--frames 30] [--hfov 70] [--height 1.3] [--only TEXT] [--stages]\n"
                         "                        [--input-size 320,416] [--threads 1]\n");
    return 2;
  }
  std::string models;
  int max_frames = 30;
  double hfov = 70, height = 1.3;
  std::string only;
  bool stages = false;
  std::vector<int> input_sizes;
  int threads = 1;
  for (int i = 2; i < argc; i++) {
    if (!std::strcmp(argv[i], "--stages")) {
      stages = true;
      continue;
    }
    if (i + 1 < argc && !std::strcmp(argv[i], "--frames")) max_frames = std::atoi(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--hfov")) hfov = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--height")) height = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--only")) only = argv[++i];
    else if (i + 1 < argc && !std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--input-size")) {
      std::stringstream list(argv[++i]);
      for (std::string n; std::getline(list, n, ',');) input_sizes.push_back(std::atoi(n.c_str()));
    }
    else models = argv[i];
  }
  if (input_sizes.empty()) input_sizes.push_back(0);
  if (threads > 0) cv::setNumThreads(threads);
  const int opencv_threads = cv::getNumThreads();
  try {
    using namespace ppd::det;
    cv::VideoCapture cap(argv[1]);
    if (!cap.isOpened()) throw std::runtime_error(std::string("cannot open ") + argv[1]);
    std::vector<cv::Mat> bgr, gray;
    for (cv::Mat f; int(bgr.size()) < max_frames && cap.read(f);) {
      cv::Mat s;
      cv::resize(f, s, cv::Size(1280, 720), 0, 0, cv::INTER_LINEAR);
      bgr.push_back(s);
      gray.emplace_back();
      cv::cvtColor(s, gray.back(), cv::COLOR_BGR2GRAY);
    }
    if (bgr.empty()) throw std::runtime_error("no frames");
    const ppd::GroundPlane road(ppd::Intrinsics::fromHorizontalFov(1280, 720, hfov), {height, 0.0});
    const std::string root = PPD_SOURCE_ROOT;
    struct Config {
      std::string name;
      RoadUserParams params;
      bool use_road;
    };
    std::vector<Config> configs;
    RoadUserParams people;
    people.hog.scale_step = 1.05;  // as Dalal and Triggs search
    people.verify_pedestrians = false;
    people.geometry = false;
    people.hog.opencv_features = true;  // plain: OpenCV's HOGDescriptor::detect at every scale
    configs.push_back({"HOG Dalal-Triggs, whole frame (plain, 1.05)", people, false});
    people.hog.opencv_features = false;
    configs.push_back({"  same, own HOG features", people, false});
    people.geometry = true;
    configs.push_back({"HOG Dalal-Triggs, road, step 1.05", people, true});
    people.hog.scale_step = 1.15;
    configs.push_back({"HOG Dalal-Triggs, road, step 1.15", people, true});
    RoadUserParams both;  // the element's default
    both.verify_pedestrians = true;
    both.vehicle_model = root + "/models/vehicle-hog-svm.yaml";
    configs.push_back({"HOG people + vehicles, road (default)", both, true});
    both.hog.opencv_features = true;
    configs.push_back({"  same, OpenCV HOG features", both, true});
    both.hog.opencv_features = false;
    both.hog.scale_step = 1.05;
    configs.push_back({"HOG people + vehicles, road, step 1.05", both, true});
    both.geometry = false;
    configs.push_back({"HOG people + vehicles, whole frame, 1.05", both, false});
    const std::pair<const char*, const char*> dnns[] = {{"Yolo-Fastest 1.1 (darknet)", "yolo-fastest/yolo-fastest-1.1.weights"},
                                                        {"Yolo-Fastest 1.1-xl (darknet)", "yolo-fastest/yolo-fastest-1.1-xl.weights"},
                                                        {"Yolo-FastestV2 (onnx)", "yolo-fastestv2/model.onnx"},
                                                        {"NanoDet (onnx)", "nanodet/nanodet.onnx"},
                                                        {"YOLOX-nano (onnx)", "yolox-nano/yolox_nano.onnx"}};
    for (int size : input_sizes)
      for (const auto& [model_name, file] : dnns)
        if (!models.empty() && std::filesystem::exists(models + "/" + file)) {
          // "@own" only beside other sizes: a plain run keeps its rows' names.
          const std::string name = std::string(model_name) + (size > 0              ? " @" + std::to_string(size)
                                                               : input_sizes.size() > 1 ? " @own"
                                                                                        : "");
          RoadUserParams d;
          d.backend = Backend::Dnn;
          d.dnn.model = models + "/" + file;
          d.dnn.input_size = size;
          d.dnn.zoom = 1;
          configs.push_back({name, d, true});
          d.dnn.zoom = 2.5;  // the default: a second look at the horizon
          configs.push_back({name + ", zoom 2.5", d, true});
          if (std::string(file).find("yolox") != std::string::npos) {
            d.dnn.fit_input = false;  // as before issue 26: the 16:9 frame padded to the square
            configs.push_back({name + ", zoom 2.5, square input", d, true});
          }
        }
    std::printf("%zu frames of %s at 1280x720, %d OpenCV thread(s), after one warm-up frame;\n"
                "mean and max: this thread's CPU ms, process: all threads' CPU ms, wall: elapsed ms (mean)\n",
                bgr.size(), argv[1], opencv_threads);
    std::printf("%-46s %9s %9s %9s %9s %9s %8s\n", "configuration", "mean ms", "max ms", "first ms", "process", "wall",
                "objects");
    double plain = 0;
    for (const Config& c : configs) {
      if (!only.empty() && c.name.find(only) == std::string::npos) continue;
      std::unique_ptr<RoadUserDetector> loaded;
      try {
        loaded = std::make_unique<RoadUserDetector>(c.params);
      } catch (const std::exception& e) {
        std::printf("%-46s cannot run: %s\n", c.name.c_str(), e.what());
        continue;
      }
      RoadUserDetector& det = *loaded;
      ppd::StageProfile profile;
      std::vector<Detection> out;
      double sum = 0, worst = 0, first = 0, process = 0, wall = 0;
      std::size_t objects = 0;
      // Frame 0 is the warm-up, then every frame is timed, frame 0 again last.
      for (std::size_t n = 0; n <= bgr.size(); n++) {
        const std::size_t i = n % bgr.size();
        const double t0 = ppd::bench::threadCpuMs(), p0 = ppd::cpuMs(CLOCK_PROCESS_CPUTIME_ID);
        const auto w0 = std::chrono::steady_clock::now();
        det.detect(bgr[i], gray[i], c.use_road ? &road : nullptr, out);
        const double ms = ppd::bench::threadCpuMs() - t0;
        const double process_ms = ppd::cpuMs(CLOCK_PROCESS_CPUTIME_ID) - p0;
        const double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
        if (n == 0) {
          first = ms;
          if (stages) det.setProfile(&profile);
          continue;
        }
        sum += ms;
        process += process_ms;
        wall += wall_ms;
        worst = std::max(worst, ms);
        objects += out.size();
      }
      const double mean = sum / double(bgr.size());
      if (&c == &configs.front()) plain = mean;  // --only may leave it out: then no ratio
      const double n = double(bgr.size());
      std::printf("%-46s %9.1f %9.1f %9.1f %9.1f %9.1f %8.1f", c.name.c_str(), mean, worst, first, process / n,
                  wall / n, double(objects) / n);
      if (plain > 0) std::printf("   (%.1fx faster than plain HOG)", plain / mean);
      std::printf("\n");
      for (const ppd::StageProfile::Stage& st : profile.stages())
        std::printf("    %-38s %10.2f ms a frame (process %.2f), %.1f calls a frame\n", st.name.c_str(),
                    st.thread_ms / double(bgr.size()), st.process_ms / double(bgr.size()),
                    double(st.calls) / double(bgr.size()));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-bench-detect: %s\n", e.what());
    return 1;
  }
  return 0;
}
