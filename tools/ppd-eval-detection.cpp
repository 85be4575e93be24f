// ppd-eval-detection: average precision (PASCAL VOC, IoU 0.5) of detections.
//
//   ppd-eval-detection --sim DRIVE.json OBJECTS.jsonl [--min-height 25] [--max-occlusion 0.5]
//       a simulated drive's ground truth (ppdsimsrc ground-truth=) against the
//       objects lines ppdmetadump wrote (frames without a PpdObjectsMeta, not
//       searched, are left out).
//   ppd-eval-detection --kitti DIR [--detector hog|dnn] [--model FILE] [--min-height 25]
//                      [--inpainting] [--inpainting-threshold T]
//       runs the detector over DIR/image_2 against DIR/label_2 (KITTI object
//       format), the road from DIR/calib (P2) and a 1.65 m camera;
//       --inpainting verifies pedestrian candidates by inpainting (paper
//       equation 4) and says how many it removed.
#include "ppd/detect/evaluation.hpp"
#include "ppd/detect/road_user_detector.hpp"
#include "ppd/json.hpp"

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

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

ObjectClass classOf(const std::string& name) {
  if (name == "pedestrian") return ObjectClass::Pedestrian;
  if (name == "vehicle") return ObjectClass::Vehicle;
  if (name == "cyclist") return ObjectClass::Cyclist;
  return ObjectClass::None;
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
  for (auto [name, c] : {std::pair{"pedestrian", ObjectClass::Pedestrian}, {"vehicle", ObjectClass::Vehicle},
                         {"cyclist", ObjectClass::Cyclist}}) {
    const ApResult r = averagePrecision(dets, truth, c);
    if (r.truths == 0 && r.detections == 0) continue;
    std::printf("%-12s %7.3f %7d %7d %8d %8.3f %8.3f\n", name, r.ap, r.truths, r.detections, r.true_positives,
                r.precision, r.recall);
  }
}

int usage() {
  std::fprintf(stderr,
               "usage: ppd-eval-detection --sim DRIVE.json OBJECTS.jsonl [--min-height 25] [--max-occlusion 0.5]\n"
               "       ppd-eval-detection --kitti DIR [--detector hog|dnn] [--model FILE] [--min-height 25]\n"
               "                          [--inpainting] [--inpainting-threshold T]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  const std::string mode = argv[1];
  float min_height = 25;
  double max_occlusion = 0.5;
  std::string detector = "hog", model;
  bool inpainting = false;
  float inpainting_threshold = InpaintingParams().threshold;
  std::vector<std::string> positional;
  for (int i = 2; i < argc; i++) {
    if (i + 1 < argc && !std::strcmp(argv[i], "--min-height")) min_height = float(std::atof(argv[++i]));
    else if (i + 1 < argc && !std::strcmp(argv[i], "--max-occlusion")) max_occlusion = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--detector")) detector = argv[++i];
    else if (i + 1 < argc && !std::strcmp(argv[i], "--model")) model = argv[++i];
    else if (!std::strcmp(argv[i], "--inpainting")) inpainting = true;
    else if (i + 1 < argc && !std::strcmp(argv[i], "--inpainting-threshold"))
      inpainting = true, inpainting_threshold = float(std::atof(argv[++i]));
    else positional.push_back(argv[i]);
  }
  try {
    std::vector<std::vector<Detection>> dets;
    std::vector<std::vector<TruthBox>> truth;
    if (mode == "--sim" && positional.size() == 2) {
      const ppd::Json gt = ppd::Json::parse(slurp(positional[0]));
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
            const ppd::Json* box = o.find("box");
            if (!box) continue;
            t.box = boxOf(*box);
            const ppd::Json* visible = o.find("visible_box");
            const float visible_h = visible ? boxOf(*visible).height : t.box.height;
            t.ignore = visible_h < min_height || num(o, "occlusion") > max_occlusion;
            truth.back().push_back(t);
          }
      }
    } else if (mode == "--kitti" && positional.size() == 1) {
      const std::string dir = positional[0];
      RoadUserParams p;
      if (detector == "dnn") {
        p.backend = Backend::Dnn;
        p.dnn.model = model;
      } else {
        p.vehicle_model = model.empty() ? std::string(PPD_SOURCE_ROOT) + "/models/vehicle-hog-svm.yaml" : model;
      }
      p.verify_pedestrians = inpainting;
      p.inpainting.threshold = inpainting_threshold;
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
      if (inpainting)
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
