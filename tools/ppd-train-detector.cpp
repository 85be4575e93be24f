// ppd-train-detector: trains the vehicle-rear HOG + linear SVM window that
// ppddetect's HOG backends use, on folders of 64x64 crops.
//
//   ppd-train-detector CROPS_DIR [--out vehicle-hog-svm.yaml] [--C 0.1] [--seed 1] [--grey] [--flip] [--bins 9]
//                      [--mine-scenarios scenarios/ [--mine-rounds 2] [--mine-frames 300]]
//   ppd-train-detector CROPS_DIR --base MODEL.yaml [--out ...] [--mine-scenarios ...]
//       keeps MODEL's two colour stages as they are and trains only its grey
//       verifier (HogWindowModel::verifier_grey) on the crops made grey, mined
//       on the rendered scenes made grey; writes MODEL with it.
//   ppd-train-detector CROPS_DIR --write-split DIR
//       writes the split, trains nothing: DIR/vehicles-train.txt,
//       vehicles-held-out.txt, non-vehicles-train.txt, non-vehicles-held-out.txt,
//       one image path per line (ppdsimsrc texture-folder= takes such a list, so
//       rendered drives can wear only crops the model never saw).
//
// CROPS_DIR holds vehicles/<source>/ and non-vehicles/<source>/ (the layout of
// shared/data/crops). Each source folder is split by blocks of consecutive
// file numbers (every fifth block of 50 held out: GTI crops are video frames,
// neighbours are near-duplicates). Prints the held-out accuracy per folder
// and in all, and writes the model. With --mine-scenarios, windows it takes
// for vehicles on rendered road scenes away from every object are added as
// non-vehicles and it trains again (hard-negative mining), so that a frame's
// scenery does not light up.
#include "ppd/detect/crop_dataset.hpp"
#include "ppd/detect/hog_detector.hpp"
#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"
#include "ppd/sim/scenario.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace {

cv::Mat readCrop(const std::string& path, bool grey, cv::Size size) {
  cv::Mat m = cv::imread(path, grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
  if (m.empty()) throw std::runtime_error("cannot read " + path);
  if (m.size() != size) cv::resize(m, m, size, 0, 0, cv::INTER_AREA);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: ppd-train-detector CROPS_DIR [--out vehicle-hog-svm.yaml] [--C 0.1] [--seed 1] [--grey] [--flip] [--bins 9]\n"
                         "       ppd-train-detector CROPS_DIR --base MODEL.yaml [--out ...] [--mine-scenarios ...]\n"
                         "       ppd-train-detector CROPS_DIR --write-split DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  std::string out = "vehicle-hog-svm.yaml";
  double C = 0.1;
  unsigned seed = 1;
  bool grey = false, flip = false;
  std::string scenarios;
  int mine_rounds = 2, mine_frames = 300;
  int bins = 9;
  std::string split_dir, base;
  for (int i = 2; i < argc; i++) {
    if (!std::strcmp(argv[i], "--grey")) grey = true;
    else if (!std::strcmp(argv[i], "--flip")) flip = true;
    else if (i + 1 < argc && !std::strcmp(argv[i], "--mine-scenarios")) scenarios = argv[++i];
    else if (i + 1 < argc && !std::strcmp(argv[i], "--mine-rounds")) mine_rounds = std::atoi(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--mine-frames")) mine_frames = std::atoi(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--bins")) bins = std::atoi(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--out")) out = argv[++i];
    else if (i + 1 < argc && !std::strcmp(argv[i], "--write-split")) split_dir = argv[++i];
    else if (i + 1 < argc && !std::strcmp(argv[i], "--base")) base = argv[++i];
    else if (i + 1 < argc && !std::strcmp(argv[i], "--C")) C = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--seed")) seed = unsigned(std::atoi(argv[++i]));
  }
  try {
    using namespace ppd::det;
    HogWindowModel shape;
    shape.name = "hog-svm-vehicle";
    shape.object_class = ObjectClass::Vehicle;
    shape.vehicle_type = VehicleType::Car;
    shape.window = {64, 64};
    shape.bins = bins;
    shape.object = {0.03f, 0.06f, 0.94f, 0.88f};  // the crops are tight around the rear
    struct Folder {
      std::string path;
      bool vehicle;
      CropSplit split;
    };
    std::vector<Folder> folders;
    for (const char* kind : {"vehicles", "non-vehicles"})
      for (const std::string& f : cropFolders(dir + "/" + kind))
        folders.push_back({f, std::string(kind) == "vehicles", splitCropFolder(f)});
    if (!split_dir.empty()) {
      std::filesystem::create_directories(split_dir);
      for (const char* kind : {"vehicles", "non-vehicles"})
        for (const char* part : {"train", "held-out"}) {
          const std::string path = split_dir + "/" + kind + "-" + part + ".txt";
          std::ofstream list(path);
          std::size_t n = 0;
          for (const Folder& f : folders) {
            if (f.vehicle != (std::string(kind) == "vehicles")) continue;
            for (const std::string& p : std::string(part) == "train" ? f.split.train : f.split.test) {
              list << std::filesystem::absolute(p).string() << '\n';
              n++;
            }
          }
          if (!list.flush()) throw std::runtime_error("cannot write " + path);
          std::printf("%s: %zu images\n", path.c_str(), n);
        }
      return 0;
    }
    std::vector<cv::Mat> pos, neg;
    for (const Folder& f : folders)
      for (const std::string& p : f.split.train) {
        const cv::Mat crop = readCrop(p, grey, shape.window);
        auto& set = f.vehicle ? pos : neg;
        set.push_back(crop);
        // --flip: mirrored too (a car from the rear left is one from the rear
        // right); measured slightly worse on the held-out blocks (97.76 % vs 97.99 %).
        if (flip) {
          set.emplace_back();
          cv::flip(crop, set.back(), 1);
        }
      }
    // The order of the samples is the only randomness in the SVM's solver.
    std::mt19937 rng(seed);
    std::shuffle(pos.begin(), pos.end(), rng);
    std::shuffle(neg.begin(), neg.end(), rng);
    std::printf("training on %zu vehicles and %zu non-vehicles (%s HOG, C %.4g, seed %u) ...\n", pos.size(),
                neg.size(), grey ? "grey" : "colour", C, seed);
    // Stage one: the sliding window's HOG. Stage two: the verifier.
    const cv::HOGDescriptor hog = shape.descriptor();
    std::vector<float> f;
    VerifierScratch scratch;
    auto rows = [&](const std::vector<cv::Mat>& crops, bool verifier) {
      cv::Mat m;
      for (const cv::Mat& c : crops) {
        if (verifier)
          verifierFeatures(c, f, scratch);
        else
          hog.compute(c, f);
        m.push_back(cv::Mat(f).reshape(1, 1));
      }
      return m;
    };
    auto train = [&]() {
      HogWindowModel model = shape;
      model.weights = trainLinearSvm(rows(pos, false), rows(neg, false), C);
      if (!grey) model.verifier = trainLinearSvm(rows(pos, true), rows(neg, true), C);
      // With a verifier the first stage only proposes: let 98 % of the
      // training vehicles through it.
      if (!model.verifier.empty()) {
        std::vector<double> margins;
        for (const cv::Mat& c : pos) margins.push_back(windowMargin(model, hog, c, f));
        std::sort(margins.begin(), margins.end());
        model.threshold = std::min(0.0, margins[margins.size() * 2 / 100]);
      }
      return model;
    };
    // --base: the colour stages as trained before (a retrained colour model
    // would move every colour detection); only the grey verifier is new.
    HogWindowModel model = base.empty() ? train() : HogWindowModel::load(base);
    // Hard negatives: windows the model takes for vehicles on rendered road
    // scenes, away from every real object (the simulator knows where they
    // are), added as non-vehicles and trained again. `grey_frames`: the
    // scenes made grey (a grey camera), the crops grey too.
    auto mine = [&](const HogWindowModel& m, int round, bool grey_frames, std::vector<cv::Mat>& into) {
      const auto files = ppd::sim::libraryScenarios({scenarios});
      ppd::sim::Drive drive = ppd::sim::Drive::random(files, seed + unsigned(round), mine_frames + 1.0);
      drive.setFps(1.0);  // one frame a second: varied scenes
      // Rendered as ppdsimsrc does by default (sensor noise), then through
      // 4:2:0 chroma as a decoded video would be.
      ppd::sim::RenderOptions ro;
      ro.noise_sigma = 1.0;
      ppd::sim::Renderer renderer(drive.camera(), 1280, 720, seed + unsigned(round), ro);
      const ppd::GroundPlane road(renderer.intrinsics(), renderer.mount());
      const GroundConstraint constraint(road, {1280, 720});
      HogDetector det(m);
      cv::Mat bgr, yuv, frame;
      std::vector<ppd::sim::ObjectView> views;
      std::vector<Detection> found;
      std::size_t mined = 0;
      for (long long n = 0; n < drive.frameCount(); n++) {
        renderer.render(drive.frame(n), drive.road(), bgr, &views);
        cv::cvtColor(bgr, yuv, cv::COLOR_BGR2YUV_I420);
        cv::cvtColor(yuv, bgr, cv::COLOR_YUV2BGR_I420);
        if (grey_frames)
          cv::cvtColor(bgr, frame, cv::COLOR_BGR2GRAY);
        else
          frame = bgr;
        found.clear();
        det.detect(frame, &constraint, found);
        int kept = 0;
        for (const Detection& d : found) {
          bool near_object = false;
          for (const auto& v : views) near_object |= intersectionOverUnion(d.box, cv::Rect2f(v.box)) > 0.1f;
          if (near_object || kept >= 20) continue;
          const cv::Rect r = cv::Rect(d.box) & cv::Rect(0, 0, frame.cols, frame.rows);
          if (r.area() < 64) continue;
          cv::Mat crop;
          cv::resize(frame(r), crop, shape.window, 0, 0, cv::INTER_AREA);
          if (grey && !grey_frames) cv::cvtColor(crop, crop, cv::COLOR_BGR2GRAY);
          into.push_back(crop);
          kept++;
          mined++;
        }
      }
      std::printf("round %d: %zu false detections mined from %lld rendered%s frames; training again ...\n", round + 1,
                  mined, drive.frameCount(), grey_frames ? " grey" : "");
      return mined;
    };
    std::size_t mined_total = 0;
    for (int round = 0; round < mine_rounds && !scenarios.empty() && base.empty(); round++) {
      const std::size_t mined = mine(model, round, false, neg);
      mined_total += mined;
      if (mined == 0) break;
      model = train();
    }
    // The verifier for frames without colour (HogWindowModel::verifier_grey):
    // the same crops, the mined ones too, made grey; then hard negatives from
    // the same scenes made grey, for as many rounds. The colour model above
    // is untouched by it.
    std::size_t mined_grey = 0;
    if (!model.verifier.empty()) {
      auto greyCrops = [](const std::vector<cv::Mat>& crops) {
        std::vector<cv::Mat> out(crops.size());
        for (std::size_t i = 0; i < crops.size(); i++)
          if (crops[i].channels() == 1)
            out[i] = crops[i];
          else
            cv::cvtColor(crops[i], out[i], cv::COLOR_BGR2GRAY);
        return out;
      };
      auto greyRows = [&](const std::vector<cv::Mat>& crops) {
        cv::Mat m;
        for (const cv::Mat& c : crops) {
          greyVerifierFeatures(c, f, scratch);
          m.push_back(cv::Mat(f).reshape(1, 1));
        }
        return m;
      };
      const std::vector<cv::Mat> pos_grey = greyCrops(pos);
      std::vector<cv::Mat> neg_grey = greyCrops(neg);
      std::printf("training the grey verifier on %zu vehicles and %zu non-vehicles ...\n", pos_grey.size(),
                  neg_grey.size());
      model.verifier_grey = trainLinearSvm(greyRows(pos_grey), greyRows(neg_grey), C);
      for (int round = 0; round < mine_rounds && !scenarios.empty(); round++) {
        const std::size_t mined = mine(model, round, true, neg_grey);
        mined_grey += mined;
        if (mined == 0) break;
        model.verifier_grey = trainLinearSvm(greyRows(pos_grey), greyRows(neg_grey), C);
      }
    }
    // Held-out accuracy, per folder: the crops as they are, and (with a grey
    // verifier) made grey through both stages as a grey frame would be.
    int right = 0, total = 0, right_grey = 0;
    const bool has_grey = !model.verifier_grey.empty();
    std::printf("%-40s %8s %9s%s\n", "held-out folder", "crops", "accuracy", has_grey ? "      grey" : "");
    for (const Folder& fo : folders) {
      int r = 0, rg = 0;
      for (const std::string& p : fo.split.test) {
        const cv::Mat crop = readCrop(p, grey, shape.window);
        r += classifyCrop(model, hog, crop, f, scratch) == fo.vehicle;
        if (has_grey) {
          cv::Mat g = crop;
          if (g.channels() != 1) cv::cvtColor(crop, g, cv::COLOR_BGR2GRAY);
          rg += classifyCrop(model, hog, g, f, scratch, true) == fo.vehicle;
        }
      }
      const double n = double(std::max<std::size_t>(1, fo.split.test.size()));
      std::printf("%-40s %8zu %8.2f%%", std::filesystem::path(fo.path).lexically_relative(dir).c_str(),
                  fo.split.test.size(), 100.0 * r / n);
      if (has_grey) std::printf(" %8.2f%%", 100.0 * rg / n);
      std::printf("\n");
      right += r;
      right_grey += rg;
      total += int(fo.split.test.size());
    }
    const double accuracy = double(right) / std::max(1, total);
    const double accuracy_grey = double(right_grey) / std::max(1, total);
    std::printf("held-out accuracy %.2f%% over %d crops (first-stage threshold %.3f)\n", 100 * accuracy, total,
                model.threshold);
    if (has_grey)
      std::printf("held-out accuracy made grey %.2f%% (grey verifier; %zu grey windows mined)\n", 100 * accuracy_grey,
                  mined_grey);
    // The comment says how the colour stages were made: this run, or the
    // base model's own comment (--base) kept as it was.
    std::string comment;
    if (base.empty()) {
      char colour[640];
      std::snprintf(colour, sizeof colour,
                    "Trained by ppd-train-detector (seed %u, C %g, %s) on the Udacity vehicle-detection crops "
                    "(GTI vehicle database, research use; KITTI, CC BY-NC-SA 3.0): %zu vehicles, %zu "
                    "non-vehicles (%zu of them mined from rendered scenes). Held-out accuracy %.2f %% over %d crops.",
                    seed, C, grey ? "grey" : "colour", pos.size(), neg.size(), mined_total, 100 * accuracy, total);
      comment = colour;
    } else {
      std::ifstream in(base);
      for (std::string line; std::getline(in, line);)
        if (line.rfind("# ", 0) == 0) comment += (comment.empty() ? "" : " ") + line.substr(2);
    }
    if (has_grey) {
      char g[400];
      std::snprintf(g, sizeof g,
                    " Grey verifier (frames without colour; seed %u, C %g): the training crops made grey and %zu "
                    "windows mined from the rendered scenes made grey; held-out accuracy made grey %.2f %%.",
                    seed, C, mined_grey, 100 * accuracy_grey);
      comment += g;
    }
    model.save(out, comment);
    std::printf("written: %s\n", out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-train-detector: %s\n", e.what());
    return 1;
  }
  return 0;
}
