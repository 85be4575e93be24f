// ppd-eval-detection: average precision (PASCAL VOC, IoU 0.5) of detections.
//
//   ppd-eval-detection --sim DRIVE.json OBJECTS.jsonl [--min-height 25] [--max-occlusion 0.5]
//       a simulated drive's ground truth (ppdsimsrc ground-truth=) against the
//       objects lines ppdmetadump wrote (frames without a PpdObjectsMeta, not
//       searched, are left out).
//   ppd-eval-detection --kitti DIR [DETECTOR OPTIONS] [--min-height 25]
//       runs the detector over DIR/image_2 against DIR/label_2 (KITTI object
//       format), the road from DIR/calib (P2) and a 1.65 m camera.
//   ppd-eval-detection --render SCENARIOS [--seed 2] [--textures LIST] [--every 5]
//                      [--size 1280x720] [DETECTOR OPTIONS] [--min-height 25] [--max-occlusion 0.5]
//       renders the drive (SCENARIOS as ppdsimsrc scenario=, comma-separated)
//       and runs the detector in-process on every N-th frame with the true
//       road: the quick way to compare detector settings; also prints the
//       detector's CPU ms per frame. LIST: vehicle textures (a folder or the
//       list ppd-train-detector --write-split writes).
//   DETECTOR OPTIONS: [--detector hog|hog-daimler|dnn] [--model FILE]
//       [--zoom 2.5] [--input-size 0] [--scale-step 1.05] [--min-object-height 0] [--no-geometry]
//       [--inpainting | --no-inpainting] [--inpainting-threshold T]
//       --input-size: the DNN's square side (ppddetect's model-input-size;
//       0: the model's own).
//       --inpainting verifies pedestrian candidates by inpainting (paper
//       equation 4; by default as ppddetect: with HOG, not with the DNN) and
//       says how many it removed.
#include "ppd/detect/evaluation.hpp"
#include "ppd/detect/road_user_detector.hpp"
#include "ppd/json.hpp"
#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"
#include "ppd/vocabulary.hpp"
#include "cpu_clock.hpp"
#include "tool_text.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace ppd::det;

namespace {

using ppd::tools::readWholeFile;

ObjectClass classOf(const std::string& name) {
  ObjectClass c = ObjectClass::None;
  ppd::objectClassFromName(name, c);
  return c;
}

cv::Rect2f boxOf(const ppd::Json& a) {
  if (!a.isArray() || a.size() != 4) throw std::runtime_error("a box is not [x, y, w, h]");
  const auto& v = a.asArray();
  return {float(v[0].asNumber()), float(v[1].asNumber()), float(v[2].asNumber()), float(v[3].asNumber())};
}

double num(const ppd::Json& o, const char* key, double fallback = 0) {
  const ppd::Json* v = o.find(key);
  return v && v->isNumber() ? v->asNumber() : fallback;
}

void report(const std::vector<std::vector<Detection>>& dets, const std::vector<std::vector<TruthBox>>& truth) {
  std::printf("%zu frames\n%-12s %7s %7s %7s %8s %8s %8s\n", dets.size(), "class", "AP", "truths", "dets",
              "TP", "precision", "recall");
  for (ObjectClass c : {ObjectClass::Pedestrian, ObjectClass::Vehicle, ObjectClass::Cyclist}) {
    const char* name = ppd::objectClassName(c);
    const ApResult r = averagePrecision(dets, truth, c);
    if (r.truths == 0 && r.detections == 0) continue;
    std::printf("%-12s %7.3f %7d %7d %8d %8.3f %8.3f\n", name, r.ap, r.truths, r.detections, r.true_positives,
                r.precision, r.recall);
  }
}

int usage() {
  std::fprintf(stderr,
               "usage: ppd-eval-detection --sim DRIVE.json OBJECTS.jsonl [--min-height 25] [--max-occlusion 0.5]\n"
               "       ppd-eval-detection --kitti DIR [DETECTOR OPTIONS] [--min-height 25]\n"
               "       ppd-eval-detection --render SCENARIOS [--seed 2] [--textures LIST] [--every 5] [--size 1280x720]\n"
               "                          [DETECTOR OPTIONS] [--min-height 25] [--max-occlusion 0.5]\n"
               "DETECTOR OPTIONS: [--detector hog|hog-daimler|dnn] [--model FILE] [--zoom 2.5] [--input-size 0]\n"
               "                  [--scale-step 1.05] [--min-object-height 0] [--no-geometry]\n"
               "                  [--inpainting | --no-inpainting] [--inpainting-threshold T]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  const std::string mode = argv[1];
  float min_height = 25;
  double max_occlusion = 0.5;
  std::string detector = "hog", model, textures;
  RoadUserParams p;
  uint64_t seed = 2;
  int every = 5;
  cv::Size size(1280, 720);
  int inpainting = -1;  // -1: as ppddetect (on for HOG)
  float inpainting_threshold = InpaintingParams().threshold;
  std::vector<std::string> positional;
  for (int i = 2; i < argc; i++) {
    if (i + 1 < argc && !std::strcmp(argv[i], "--min-height")) min_height = float(std::atof(argv[++i]));
    else if (i + 1 < argc && !std::strcmp(argv[i], "--max-occlusion")) max_occlusion = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--detector")) detector = argv[++i];
    else if (i + 1 < argc && !std::strcmp(argv[i], "--model")) model = argv[++i];
    else if (i + 1 < argc && !std::strcmp(argv[i], "--zoom")) p.dnn.zoom = float(std::atof(argv[++i]));
    else if (i + 1 < argc && !std::strcmp(argv[i], "--input-size")) p.dnn.input_size = std::atoi(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--scale-step")) p.hog.scale_step = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--min-object-height")) p.hog.min_object_height = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-geometry")) p.geometry = false;
    else if (i + 1 < argc && !std::strcmp(argv[i], "--seed")) seed = std::strtoull(argv[++i], nullptr, 10);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--textures")) textures = argv[++i];
    else if (i + 1 < argc && !std::strcmp(argv[i], "--every")) every = std::max(1, std::atoi(argv[++i]));
    else if (i + 1 < argc && !std::strcmp(argv[i], "--size") &&
             std::sscanf(argv[i + 1], "%dx%d", &size.width, &size.height) == 2) i++;
    else if (!std::strcmp(argv[i], "--inpainting")) inpainting = 1;
    else if (!std::strcmp(argv[i], "--no-inpainting")) inpainting = 0;
    else if (i + 1 < argc && !std::strcmp(argv[i], "--inpainting-threshold"))
      inpainting = 1, inpainting_threshold = float(std::atof(argv[++i]));
    else positional.push_back(argv[i]);
  }
  if (detector == "dnn") {
    p.backend = Backend::Dnn;
    p.dnn.model = model;
  } else {
    p.backend = detector == "hog-daimler" ? Backend::HogDaimler : Backend::HogDalalTriggs;
    p.vehicle_model = model.empty() ? std::string(PPD_SOURCE_ROOT) + "/models/vehicle-hog-svm.yaml" : model;
  }
  p.verify_pedestrians = inpainting < 0 ? p.backend != Backend::Dnn : inpainting == 1;
  p.inpainting.threshold = inpainting_threshold;
  try {
    std::vector<std::vector<Detection>> dets;
    std::vector<std::vector<TruthBox>> truth;
    if (mode == "--sim" && positional.size() == 2) {
      const ppd::Json gt = ppd::Json::parse(readWholeFile(positional[0]));
      const ppd::Json* frames = gt.find("frames");
      if (!frames || !frames->isArray()) throw std::runtime_error(positional[0] + ": no frames");
      std::ifstream in(positional[1]);
      if (!in) throw std::runtime_error("cannot read " + positional[1]);
      std::size_t f = 0;
      for (std::string line; std::getline(in, line); f++) {
        if (f >= frames->size()) break;
        const ppd::Json meta = ppd::Json::parse(line);
        const ppd::Json* objects = meta.find("objects");
        if (!objects) continue;  // not searched
        dets.emplace_back();
        for (const ppd::Json& o : objects->asArray()) {
          Detection d;
          d.box = cv::Rect2f(float(num(o, "x")), float(num(o, "y")), float(num(o, "w")), float(num(o, "h")));
          d.score = float(num(o, "score"));
          const ppd::Json* c = o.find("class");
          d.object_class = c && c->isString() ? classOf(c->asString()) : ObjectClass::None;
          dets.back().push_back(d);
        }
        truth.emplace_back();
        if (const ppd::Json* gobjs = frames->asArray()[f].find("objects"))
          for (const ppd::Json& o : gobjs->asArray()) {
            TruthBox t;
            const ppd::Json* c = o.find("class");
            t.object_class = c && c->isString() ? classOf(c->asString()) : ObjectClass::None;
            // The tight box of its pixels that others do not hide: what a
            // detector can see (as KITTI's labels), not the whole projection.
            const ppd::Json* box = o.find("visible_box");
            if (!box) box = o.find("box");
            if (!box) continue;
            t.box = boxOf(*box);
            t.ignore = t.box.height < min_height || num(o, "occlusion") > max_occlusion;
            truth.back().push_back(t);
          }
      }
    } else if (mode == "--render" && positional.size() == 1) {
      std::vector<std::string> files;
      std::stringstream names(positional[0]);
      for (std::string name; std::getline(names, name, ',');) {
        const std::string path = ppd::sim::findScenario(name, {std::string(PPD_SOURCE_ROOT) + "/scenarios"});
        if (path.empty()) throw std::runtime_error("no scenario " + name);
        files.push_back(path);
      }
      ppd::sim::Drive drive = ppd::sim::Drive::sequence(files, seed);
      ppd::sim::RenderOptions ro;
      ro.noise_sigma = 1.0;  // as ppdsimsrc's default
      ro.texture_folder = textures;
      ppd::sim::Renderer renderer(drive.camera(), size.width, size.height, seed, ro);
      const ppd::GroundPlane road(renderer.intrinsics(), renderer.mount());
      RoadUserDetector det(p);
      cv::Mat bgr, gray;
      std::vector<ppd::sim::ObjectView> views;
      double cpu_ms = 0;
      for (long long n = 0; n < drive.frameCount(); n += every) {
        const ppd::sim::FrameState& frame = drive.frame(n);
        renderer.render(frame, drive.road(), bgr, &views);
        cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
        dets.emplace_back();
        const double t0 = ppd::bench::threadCpuMs();
        det.detect(bgr, gray, &road, dets.back());
        cpu_ms += ppd::bench::threadCpuMs() - t0;
        truth.emplace_back();
        for (const ppd::sim::ObjectView& v : views) {
          TruthBox t;
          for (const ppd::sim::ObjectState& o : frame.objects)
            if (o.index == v.index)
              t.object_class = o.kind == ppd::sim::ActorKind::Pedestrian ? ObjectClass::Pedestrian : ObjectClass::Vehicle;
          t.box = cv::Rect2f(v.visible_box);
          t.ignore = float(v.visible_box.height) < min_height || v.occlusion > max_occlusion;
          truth.back().push_back(t);
        }
      }
      std::printf("%s, %.1f ms per frame (CPU, %s)\n", det.name(), cpu_ms / double(std::max<std::size_t>(1, dets.size())),
                  positional[0].c_str());
    } else if (mode == "--kitti" && positional.size() == 1) {
      const std::string dir = positional[0];
      RoadUserDetector det(p);
      int verified = 0, removed = 0;
      for (const std::string& id : kittiFrameIds(dir)) {
        const cv::Mat bgr = cv::imread(dir + "/image_2/" + id + ".png");
        cv::Mat gray;
        cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
        const ppd::Intrinsics k = readKittiColourCamera(dir + "/calib/" + id + ".txt", bgr.size());
        const ppd::GroundPlane road(k, {1.65, 0.0});
        dets.emplace_back();
        det.detect(bgr, gray, &road, dets.back());
        verified += det.verified();
        removed += det.rejectedByInpainting();
        truth.push_back(readKittiLabels(dir + "/label_2/" + id + ".txt", min_height));
      }
      if (p.verify_pedestrians)
        std::printf("inpainting verification (threshold %.2f): %d of %d pedestrian candidates removed\n",
                    double(inpainting_threshold), removed, verified);
    } else {
      return usage();
    }
    report(dets, truth);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-eval-detection: %s\n", e.what());
    return 1;
  }
  return 0;
}
