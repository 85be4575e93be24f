// The DNN backend on real frames: every model family finds the labelled cars
// of the KITTI object frames and the two cars of the dashcam clip; bad model
// files are refused with a reason; a blank frame gives nothing.
#include "ppd/detect/crop_dataset.hpp"
#include "ppd/detect/detection_worker.hpp"
#include "ppd/detect/dnn_detector.hpp"
#include "ppd/detect/ground_constraint.hpp"
#include "ppd/detect/hog_detector.hpp"
#include "ppd/detect/road_user_detector.hpp"

#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using namespace ppd::det;
using ppd::test::sharedData;
using ppd::test::sourceRoot;

namespace {

struct Family {
  const char* model;
  DnnFamily family;
  float confidence;
};

// Yolo-FastestV2 is the least sure of the small KITTI car (36x22 px): 0.2.
const Family kFamilies[] = {
    {"yolo-fastest/yolo-fastest-1.1-xl.weights", DnnFamily::YoloDarknet, 0.3f},
    {"yolo-fastestv2/model.onnx", DnnFamily::YoloFastestV2, 0.2f},
    {"yolox-nano/yolox_nano.onnx", DnnFamily::Yolox, 0.3f},
    {"nanodet/nanodet.onnx", DnnFamily::NanoDet, 0.3f},
};

std::vector<cv::Rect2f> kittiCars(const std::string& label_file) {
  std::ifstream in(label_file);
  std::vector<cv::Rect2f> cars;
  for (std::string line; std::getline(in, line);) {
    std::istringstream s(line);
    std::string type;
    float trunc, occ, alpha, x0, y0, x1, y1;
    s >> type >> trunc >> occ >> alpha >> x0 >> y0 >> x1 >> y1;
    if (type == "Car") cars.emplace_back(x0, y0, x1 - x0, y1 - y0);
  }
  return cars;
}

bool found(const std::vector<Detection>& dets, const cv::Rect2f& truth, float iou = 0.5f) {
  for (const Detection& d : dets)
    if (d.object_class == ObjectClass::Vehicle && intersectionOverUnion(d.box, truth) >= iou) return true;
  return false;
}

class DnnFamilies : public testing::TestWithParam<Family> {};

}  // namespace

TEST_P(DnnFamilies, FindsTheLabelledKittiCarsAndTheDashcamCars) {
  const std::string models = sharedData() + "/models/";
  if (!std::filesystem::exists(models + GetParam().model)) GTEST_SKIP() << "no models under " << models;
  DnnParams p;
  p.model = models + GetParam().model;
  p.confidence = GetParam().confidence;
  DnnDetector det(p);
  EXPECT_EQ(det.family(), GetParam().family);
  std::vector<Detection> out;
  const std::string kitti = sharedData() + "/detection/kitti-object/";
  int cars = 0;
  for (const char* frame : {"000000", "000001", "000002"}) {
    det.detect(cv::imread(kitti + "image_2/" + frame + ".png"), out);
    for (const cv::Rect2f& car : kittiCars(kitti + "label_2/" + frame + ".txt")) {
      EXPECT_TRUE(found(out, car)) << "frame " << frame << " car at " << car;
      cars++;
    }
  }
  EXPECT_EQ(cars, 2);
  // test_video.mp4: two cars ahead on the right, in every frame; boxes
  // checked against the first frame's (measured by all four families).
  cv::VideoCapture clip(sharedData() + "/dashcam/test_video.mp4");
  ASSERT_TRUE(clip.isOpened());
  cv::Mat frame;
  ASSERT_TRUE(clip.read(frame));
  det.detect(frame, out);
  EXPECT_TRUE(found(out, cv::Rect2f(813, 406, 131, 89), 0.6f));
  EXPECT_TRUE(found(out, cv::Rect2f(1010, 405, 187, 92), 0.6f));
  // The same cars a third the size, far ahead near the horizon: the second,
  // magnified look at the focus region finds them.
  cv::Mat far(720, 1280, CV_8UC3, cv::Scalar(110, 115, 120));
  cv::Mat small;
  cv::resize(frame, small, frame.size() / 3, 0, 0, cv::INTER_AREA);
  small.copyTo(far(cv::Rect(640 - small.cols / 2, 300, small.cols, small.rows)));
  const cv::Point2f at(640 - small.cols / 2.f, 300);
  det.detect(far, out, cv::Point2f(640, 360));
  EXPECT_TRUE(found(out, cv::Rect2f(at.x + 813 / 3.f, at.y + 406 / 3.f, 131 / 3.f, 89 / 3.f), 0.5f));
  EXPECT_TRUE(found(out, cv::Rect2f(at.x + 1010 / 3.f, at.y + 405 / 3.f, 187 / 3.f, 92 / 3.f), 0.5f));
  // Nothing in a blank frame.
  det.detect(cv::Mat(720, 1280, CV_8UC3, cv::Scalar::all(0)), out);
  EXPECT_TRUE(out.empty());
  det.detect(cv::Mat(), out);
  EXPECT_TRUE(out.empty());
}

INSTANTIATE_TEST_SUITE_P(Models, DnnFamilies, testing::ValuesIn(kFamilies),
                         [](const testing::TestParamInfo<Family>& i) {
                           std::string name = dnnFamilyName(i.param.family);
                           name.erase(std::remove(name.begin(), name.end(), '-'), name.end());
                           return name;
                         });

TEST(DnnDetector, TheFocusRegionIsAZoomthOfTheFrameInsideIt) {
  EXPECT_EQ(focusRegion({1280, 720}, {640, 360}, 2.5f), cv::Rect(384, 216, 512, 288));
  // Pushed inside the frame near its edges.
  EXPECT_EQ(focusRegion({1280, 720}, {10, 700}, 2.f), cv::Rect(0, 360, 640, 360));
  EXPECT_TRUE(focusRegion({1280, 720}, {640, 360}, 1.f).empty());
  EXPECT_TRUE(focusRegion({1280, 720}, {-1, -1}, 2.f).empty());
  EXPECT_TRUE(focusRegion({0, 0}, {0, 0}, 2.f).empty());
}

TEST(DnnDetector, MissingOrCorruptModelsAreRefusedWithAReason) {
  DnnParams p;
  p.model = "/no/such/model.onnx";
  try {
    DnnDetector d(p);
    FAIL() << "a missing model loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read model"), std::string::npos) << e.what();
  }
  const std::string bad = (std::filesystem::temp_directory_path() / "ppd-corrupt.onnx").string();
  {
    std::ofstream f(bad);
    f << "this is not a network";
  }
  p.model = bad;
  EXPECT_THROW(DnnDetector{p}, std::runtime_error);
  std::remove(bad.c_str());
}

TEST(Detection, OverlapsSuppressedWithinAClassOnly) {
  std::vector<Detection> d(3);
  d[0].box = {0, 0, 100, 100};
  d[0].score = 0.5f;
  d[0].object_class = ObjectClass::Vehicle;
  d[1] = d[0];
  d[1].box.x = 10;
  d[1].score = 0.9f;
  d[2] = d[0];
  d[2].object_class = ObjectClass::Pedestrian;
  suppressOverlaps(d, 0.45f);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_FLOAT_EQ(d[0].score, 0.9f);
  EXPECT_EQ(d[1].object_class, ObjectClass::Pedestrian);
}

// HOG's vehicle scale ladder puts nested boxes on one car (60 to 120 px
// wide): IoU-NMS keeps a box twice as large around another (IoU 0.25), the
// nested suppression does not; boxes side by side and other classes stay.
TEST(Detection, NestedVehicleBoxesSuppressedBesideOnesKept) {
  auto box = [](float x, float y, float w, float h, float score, ObjectClass c = ObjectClass::Vehicle) {
    Detection d;
    d.box = {x, y, w, h};
    d.score = score;
    d.object_class = c;
    return d;
  };
  std::vector<Detection> d = {box(100, 100, 60, 56, 0.8f),     // inside the best one
                              box(80, 80, 121, 113, 0.99f),    // the best
                              box(300, 100, 60, 56, 0.7f),     // beside, apart: another car
                              box(105, 105, 40, 90, 0.9f, ObjectClass::Pedestrian),
                              box(20, 30, 250, 200, 0.6f)};    // around the best (IoU 0.27): goes too
  std::vector<Detection> iou = d;
  suppressOverlaps(iou, 0.3f);
  EXPECT_EQ(iou.size(), 5u) << "IoU alone keeps the nested boxes";
  suppressNested(d, ObjectClass::Vehicle, 0.7f);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_FLOAT_EQ(d[0].score, 0.99f);
  EXPECT_FLOAT_EQ(d[1].score, 0.7f);
  EXPECT_EQ(d[2].object_class, ObjectClass::Pedestrian);
}

TEST(GroundConstraint, ACarTooCloseToShowItsWheelsIsPlacedByItsWidth) {
  // Rear faces 1.8 m wide and 1.5 m tall, 0.2 m to the right, at 2-12 m
  // from a camera 1.4 m up. Closer than about 4.3 m the box is cut by the
  // frame's bottom; its bottom row alone would say 4.3 m however close.
  const ppd::Intrinsics k = ppd::Intrinsics::fromHorizontalFov(1280, 720, 60.0);
  const ppd::GroundPlane road(k, {1.4, 0.0});
  const GroundConstraint c(road, {1280, 720});
  const cv::Rect2f frame(0, 0, 1280, 720);
  int cut = 0;
  for (const double z : {2.0, 2.5, 3.0, 3.5, 4.0, 6.0, 12.0}) {
    const cv::Point2d wheels = *road.groundToImage({0.2, z});
    const double w = k.fx * 1.8 / z, h = k.fy * 1.5 / z;
    const cv::Rect2f whole(float(wheels.x - w / 2), float(wheels.y - h), float(w), float(h));
    const cv::Rect2f seen = whole & frame;
    if (seen.height < whole.height) cut++;
    for (const auto type : {VehicleType::Car, VehicleType::Truck}) {
      const auto g = c.groundPoint(seen, ObjectClass::Vehicle, type);
      ASSERT_TRUE(g.has_value());
      EXPECT_NEAR(g->y, z, 0.03 * z) << "at " << z << " m";
      EXPECT_NEAR(g->x, 0.2, 0.05) << "at " << z << " m";
    }
    // Detectors end such boxes a little short of the last row.
    if (seen.height < whole.height) {
      cv::Rect2f short_of_edge = seen;
      short_of_edge.height -= 12;
      EXPECT_NEAR(c.groundPoint(short_of_edge, ObjectClass::Vehicle, VehicleType::Car)->y, z, 0.03 * z) << z;
    }
    // Not a vehicle: the bottom row it has, as before.
    if (seen.height < whole.height) {
      EXPECT_GT(c.groundPoint(seen, ObjectClass::Pedestrian)->y, 4.0);
    }
  }
  EXPECT_EQ(cut, 5);  // 2-4 m: the case this is for
  // Cut at a side as well, nothing says how near it is: no road point.
  const cv::Point2d wheels = *road.groundToImage({-1.5, 2.5});
  const double w = k.fx * 1.8 / 2.5, h = k.fy * 1.5 / 2.5;
  const cv::Rect2f side = cv::Rect2f(float(wheels.x - w / 2), float(wheels.y - h), float(w), float(h)) & frame;
  ASSERT_LT(side.x, 1.0f);
  EXPECT_FALSE(c.groundPoint(side, ObjectClass::Vehicle, VehicleType::Car).has_value());
}

TEST(GroundConstraint, KnownBoxesMapToTheirRoadPositionsAndImpossibleOnesAreRejected) {
  const ppd::Intrinsics k = ppd::Intrinsics::fromHorizontalFov(1280, 720, 60.0);
  const ppd::GroundPlane road(k, {1.4, 0.0});
  const GroundConstraint c(road, {1280, 720});
  // A 1.7 m person 12 m ahead and 1.5 m to the right.
  const cv::Point2d feet = *road.groundToImage({1.5, 12.0});
  const double px = k.fy * 1.7 / 12.0;
  const cv::Rect2f person(float(feet.x - 0.2 * px), float(feet.y - px), float(0.4 * px), float(px));
  const auto g = c.groundPoint(person);
  ASSERT_TRUE(g.has_value());
  EXPECT_NEAR(g->x, 1.5, 0.01);
  EXPECT_NEAR(g->y, 12.0, 0.01);
  EXPECT_NEAR(c.pixelsPerMetre(feet.y), k.fx / 12.0, 0.02 * k.fx / 12.0);
  EXPECT_TRUE(c.plausible(person, ObjectClass::Pedestrian));
  // The same box three times as tall (a 5 m person), or lifted above the
  // horizon, cannot be a pedestrian; a 4 m box there can be a lorry.
  cv::Rect2f giant = person;
  giant.height *= 3;
  giant.y -= 2 * person.height;
  EXPECT_FALSE(c.plausible(giant, ObjectClass::Pedestrian));
  cv::Rect2f floating = person;
  floating.y = float(c.horizonRow() - 2 * person.height);
  EXPECT_FALSE(c.plausible(floating, ObjectClass::Pedestrian));
  cv::Rect2f lorry = person;
  lorry.height = float(k.fy * 3.8 / 12.0);
  lorry.y = float(feet.y - lorry.height);
  EXPECT_TRUE(c.plausible(lorry, ObjectClass::Vehicle));
  EXPECT_FALSE(c.plausible(lorry, ObjectClass::Pedestrian));
  // A person as tall as the frame stands nowhere on this road.
  EXPECT_FALSE(c.bottomRows(720.0, typicalHeight(ObjectClass::Pedestrian)).has_value());
  const auto rows = c.bottomRows(px, typicalHeight(ObjectClass::Pedestrian));
  ASSERT_TRUE(rows.has_value());
  EXPECT_LE(rows->first, feet.y);
  EXPECT_GE(rows->second, feet.y);
}

TEST(HogBlockGrid, GivesOpenCvsDescriptorsAndMargins) {
  // A textured image: the grid's blocks must be cv::HOGDescriptor's, for
  // grey and colour, so that weights trained on OpenCV's features apply.
  cv::Mat image(200, 300, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(5, 5), 1.5);
  cv::rectangle(image, cv::Rect(60, 40, 90, 110), cv::Scalar(250, 20, 120), -1);
  for (int channels : {1, 3})
    for (const cv::Size window : {cv::Size(64, 64), cv::Size(64, 128)}) {
      cv::Mat img = image;
      if (channels == 1) cv::cvtColor(image, img, cv::COLOR_BGR2GRAY);
      cv::HOGDescriptor hog(window, {16, 16}, {8, 8}, {8, 8}, 9);
      std::vector<float> weights(hog.getDescriptorSize() + 1);
      cv::randn(weights, 0.0, 0.1);
      hog.setSVMDetector(weights);
      std::vector<cv::Point> hits;
      std::vector<double> margins;
      hog.detect(img, hits, margins, -1e9, cv::Size(8, 8));
      HogBlockGrid grid;
      grid.compute(img);
      const HogWindowScorer scorer(weights, window);
      ASSERT_EQ(hits.size(), std::size_t((grid.cols() - scorer.cols() + 1) * (grid.rows() - scorer.rows() + 1)));
      for (std::size_t i = 0; i < hits.size(); i++)
        ASSERT_NEAR(scorer.margin(grid, hits[i].x / 8, hits[i].y / 8), margins[i], 1e-4) << hits[i];
      // One window's descriptor, value by value.
      std::vector<float> expected, mine;
      hog.compute(img(cv::Rect(cv::Point(40, 24), window)).clone(), expected);
      grid.compute(img(cv::Rect(cv::Point(40, 24), window)).clone());
      grid.appendWindow(0, 0, window, mine);
      ASSERT_EQ(mine.size(), expected.size());
      for (std::size_t i = 0; i < mine.size(); i++) ASSERT_NEAR(mine[i], expected[i], 1e-5) << i;
    }
}

TEST(HogFrameGrids, ADetectorOnAnothersGridsFindsWhatItFindsAlone) {
  // Two detectors of the same scales on the same image: the second reads the
  // first's recorded grids instead of computing its own, and must find the
  // same windows with the same margins.
  cv::Mat image(240, 320, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(7, 7), 2.0);
  HogWindowModel model = HogWindowModel::dalalTriggs();
  model.threshold = -3.0;  // many windows pass: something to compare
  HogDetector alone(model), first(model), second(model);
  HogFrameGrids grids;
  first.shareGrids(&grids);
  second.shareGrids(&grids);
  std::vector<Detection> expected, recorded, reused;
  alone.detect(image, nullptr, expected);
  grids.reset();
  first.detect(image, nullptr, recorded);
  ASSERT_NE(grids.find(image, 1.0, 0, image.rows), nullptr);
  EXPECT_EQ(grids.find(image.clone(), 1.0, 0, image.rows), nullptr);  // another image: nothing to share
  second.detect(image, nullptr, reused);
  ASSERT_FALSE(expected.empty());
  ASSERT_EQ(reused.size(), expected.size());
  EXPECT_EQ(second.windowsEvaluated(), alone.windowsEvaluated());
  for (std::size_t i = 0; i < expected.size(); i++) {
    EXPECT_EQ(reused[i].box, expected[i].box);
    EXPECT_FLOAT_EQ(reused[i].score, expected[i].score);
  }
}

TEST(HogPeople, TheRoadConstraintSearchesFewerWindowsAndStillFindsTheKittiPedestrian) {
  const std::string image = sharedData() + "/detection/kitti-object/image_2/000000.png";
  if (!std::filesystem::exists(image)) GTEST_SKIP() << "no KITTI object frames under " << sharedData();
  const cv::Mat gray = cv::imread(image, cv::IMREAD_GRAYSCALE);
  ppd::Intrinsics k;  // calib/000000.txt P2, camera 1.65 m up
  k.fx = k.fy = 707.0493;
  k.cx = 604.0814;
  k.cy = 180.5066;
  k.width = gray.cols;
  k.height = gray.rows;
  const GroundConstraint road(ppd::GroundPlane(k, {1.65, 0.0}), gray.size());
  // A 4-pixel window step: at 8 this one pedestrian falls between windows.
  HogSearch hs;
  hs.stride = 4;
  HogDetector hog(HogWindowModel::dalalTriggs(), hs);
  std::vector<Detection> full, constrained;
  hog.detect(gray, nullptr, full);  // appends
  const long long full_windows = hog.windowsEvaluated();
  hog.detect(gray, &road, constrained);
  const long long constrained_windows = hog.windowsEvaluated();
  std::printf("windows: %lld full, %lld constrained; detections %zu / %zu\n", full_windows, constrained_windows,
              full.size(), constrained.size());
  EXPECT_LT(constrained_windows * 2, full_windows);
  // label_2/000000.txt: a pedestrian 712-811 x 143-308 px.
  bool found = false;
  for (const Detection& d : constrained)
    found |= intersectionOverUnion(d.box, cv::Rect2f(712, 143, 99, 165)) > 0.3f;
  EXPECT_TRUE(found);
}

namespace {

std::string bundledVehicleModel() { return sourceRoot() + "/models/vehicle-hog-svm.yaml"; }

}  // namespace

TEST(VehicleModel, TheBundledModelClassifiesTheHeldOutCropsAtLeast97PercentRight) {
  // Issue 5: at least 97 % on held-out crop folders (every fifth block of 50
  // of each folder, as ppd-train-detector split them; measured 97.65 %).
  const std::string crops = sharedData() + "/crops";
  if (!std::filesystem::exists(crops + "/vehicles")) GTEST_SKIP() << "no crops under " << sharedData();
  const HogWindowModel m = HogWindowModel::load(bundledVehicleModel());
  EXPECT_EQ(m.object_class, ObjectClass::Vehicle);
  ASSERT_FALSE(m.verifier.empty());
  const cv::HOGDescriptor hog = m.descriptor();
  std::vector<float> f;
  VerifierScratch scratch;
  int right = 0, total = 0;
  for (const char* kind : {"vehicles", "non-vehicles"})
    for (const std::string& folder : cropFolders(crops + "/" + kind))
      for (const std::string& p : splitCropFolder(folder).test) {
        right += classifyCrop(m, hog, cv::imread(p), f, scratch) == (std::string(kind) == "vehicles");
        total++;
      }
  EXPECT_EQ(total, 1742);
  EXPECT_GE(double(right) / total, 0.97) << right << " of " << total;
}

TEST(VehicleModel, OnGreyCropsTheGreyVerifierDecides) {
  // A grey camera (KITTI's image_0): the colour verifier sees flat chroma no
  // training crop had and passes what the first stage passes; the grey
  // verifier, trained on the crops made grey, keeps the non-vehicles out.
  const std::string crops = sharedData() + "/crops";
  if (!std::filesystem::exists(crops + "/vehicles")) GTEST_SKIP() << "no crops under " << sharedData();
  const HogWindowModel m = HogWindowModel::load(bundledVehicleModel());
  ASSERT_FALSE(m.verifier_grey.empty());
  HogWindowModel colour_only = m;
  colour_only.verifier_grey.clear();
  const cv::HOGDescriptor hog = m.descriptor();
  std::vector<float> f;
  VerifierScratch scratch;
  int right = 0, total = 0, non_vehicles = 0, passed = 0, passed_colour = 0;
  for (const char* kind : {"vehicles", "non-vehicles"})
    for (const std::string& folder : cropFolders(crops + "/" + kind))
      for (const std::string& p : splitCropFolder(folder).test) {
        const bool vehicle = std::string(kind) == "vehicles";
        cv::Mat grey = cv::imread(p, cv::IMREAD_GRAYSCALE);
        cv::resize(grey, grey, m.window, 0, 0, cv::INTER_AREA);
        const bool yes = classifyCrop(m, hog, grey, f, scratch, true);
        right += yes == vehicle;
        total++;
        if (vehicle) continue;
        non_vehicles++;
        passed += yes;
        passed_colour += classifyCrop(colour_only, hog, grey, f, scratch, true);
      }
  // Measured: 95.46 % right; non-vehicles through 1.8 % against 14.4 %.
  EXPECT_GE(double(right) / total, 0.95) << right << " of " << total;
  EXPECT_LT(passed * 100, non_vehicles * 3) << passed << " of " << non_vehicles;
  EXPECT_GT(passed_colour, 4 * passed) << passed_colour << " with the colour verifier";
}

TEST(VehicleModel, AGreyFrameGoesToTheGreyVerifier) {
  const std::string clip = sharedData() + "/dashcam/test_video.mp4";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << "no dashcam clips under " << sharedData();
  cv::VideoCapture cap(clip);
  cv::Mat bgr, gray, grey_bgr;
  ASSERT_TRUE(cap.read(bgr));
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(gray, grey_bgr, cv::COLOR_GRAY2BGR);
  EXPECT_TRUE(hasColour(bgr));
  EXPECT_FALSE(hasColour(grey_bgr));
  EXPECT_FALSE(hasColour(gray));
  const ppd::Intrinsics k = ppd::Intrinsics::fromHorizontalFov(bgr.cols, bgr.rows, 70.0);
  const GroundConstraint road(ppd::GroundPlane(k, {1.3, 0.0}), bgr.size());
  // A grey verifier that turns everything down: a grey frame (one channel,
  // or three that agree) finds nothing, the colour frame is not affected.
  HogWindowModel none = HogWindowModel::load(bundledVehicleModel());
  none.verifier_grey.back() = -1e6f;
  HogDetector det(none);
  std::vector<Detection> out;
  det.detect(gray, &road, out, bgr);
  EXPECT_TRUE(found(out, cv::Rect2f(813, 406, 131, 89), 0.5f));
  out.clear();
  det.detect(gray, &road, out, grey_bgr);
  EXPECT_TRUE(out.empty());
  det.detect(gray, &road, out);
  EXPECT_TRUE(out.empty());
  // Without a grey verifier grey frames go to the colour one, as before.
  none.verifier_grey.clear();
  HogDetector old(none);
  old.detect(gray, &road, out, grey_bgr);
  EXPECT_FALSE(out.empty());
}

TEST(VehicleModel, AFrameHasColourUnlessItsChannelsAgree) {
  cv::Mat frame(360, 640, CV_8UC3, cv::Scalar(90, 90, 90));
  EXPECT_FALSE(hasColour(frame));
  // Within 4 levels is grey (rounding in a decoder); a coloured patch over
  // 1 % of the picture is colour.
  frame.setTo(cv::Scalar(92, 90, 88));
  EXPECT_FALSE(hasColour(frame));
  frame(cv::Rect(0, 0, 64, 64)).setTo(cv::Scalar(40, 60, 200));
  EXPECT_TRUE(hasColour(frame));
  frame.setTo(cv::Scalar(90, 90, 90));
  frame(cv::Rect(0, 0, 16, 16)).setTo(cv::Scalar(40, 60, 200));
  EXPECT_FALSE(hasColour(frame));
}

TEST(VehicleModel, HogBackendFindsTheDashcamCarsOnTheRoad) {
  const std::string clip = sharedData() + "/dashcam/test_video.mp4";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << "no dashcam clips under " << sharedData();
  cv::VideoCapture cap(clip);
  cv::Mat bgr, gray;
  ASSERT_TRUE(cap.read(bgr));
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  RoadUserParams p;
  p.vehicle_model = bundledVehicleModel();
  RoadUserDetector det(p);
  EXPECT_TRUE(det.needsColour());
  // An uncalibrated dashcam: 70 degrees across, 1.3 m up.
  const ppd::Intrinsics k = ppd::Intrinsics::fromHorizontalFov(bgr.cols, bgr.rows, 70.0);
  const ppd::GroundPlane road(k, {1.3, 0.0});
  std::vector<Detection> out;
  det.detect(bgr, gray, &road, out);
  EXPECT_TRUE(found(out, cv::Rect2f(813, 406, 131, 89), 0.5f));
  EXPECT_TRUE(found(out, cv::Rect2f(1010, 405, 187, 92), 0.5f));
  for (const Detection& d : out) EXPECT_TRUE(d.has_ground);
}

TEST(DnnDetector, YoloxOnACanvasOfTheFramesAspectFindsWhatTheSquareFinds) {
  const std::string model = sharedData() + "/models/yolox-nano/yolox_nano.onnx";
  if (!std::filesystem::exists(model)) GTEST_SKIP() << "no YOLOX under " << sharedData();
  cv::VideoCapture clip(sharedData() + "/dashcam/test_video.mp4");
  ASSERT_TRUE(clip.isOpened());
  cv::Mat frame;
  ASSERT_TRUE(clip.read(frame));
  DnnParams p;
  p.model = model;
  p.fit_input = false;
  DnnDetector square(p);
  p.fit_input = true;
  DnnDetector fitted(p);
  std::vector<Detection> a, b;
  const cv::Point2f focus(640, 360);
  square.detect(frame, a, focus);
  fitted.detect(frame, b, focus);
  ASSERT_FALSE(a.empty());
  // Every confident box of the square is found again on the 416x256 canvas
  // (the grey padding it no longer has is all that differs).
  for (const Detection& d : a)
    if (d.score > 0.5f) {
      EXPECT_TRUE(found(b, d.box, 0.8f)) << "box " << d.box << " score " << d.score;
    }
  EXPECT_NEAR(double(b.size()), double(a.size()), 2.0);
}

TEST(DnnDetector, AtAnotherInputSizeFindsWhatItsOwnSizeFinds) {
  // Yolo-Fastest's .cfg says 320 and YOLOX was trained at 416; each runs at
  // the other. FastestV2 (352) and NanoDet (320) hold their own grid in
  // their reshapes: refused, with the reason.
  const std::string models = sharedData() + "/models/";
  for (const char* needed : {"yolox-nano/yolox_nano.onnx", "yolo-fastest/yolo-fastest-1.1-xl.weights",
                             "yolo-fastestv2/model.onnx", "nanodet/nanodet.onnx"})
    if (!std::filesystem::exists(models + needed)) GTEST_SKIP() << "no " << needed << " under " << models;
  cv::VideoCapture clip(sharedData() + "/dashcam/test_video.mp4");
  ASSERT_TRUE(clip.isOpened());
  cv::Mat frame;
  ASSERT_TRUE(clip.read(frame));
  const std::pair<const char*, int> resized[] = {{"yolo-fastest/yolo-fastest-1.1-xl.weights", 416},
                                                 {"yolox-nano/yolox_nano.onnx", 320}};
  for (const auto& [model, size] : resized) {
    DnnParams p;
    p.model = models + model;
    DnnDetector own(p);
    p.input_size = size;
    DnnDetector other(p);
    EXPECT_EQ(other.inputSize(), cv::Size(size, size)) << model;
    EXPECT_NE(own.inputSize(), other.inputSize()) << model;
    std::vector<Detection> a, b;
    own.detect(frame, a);
    other.detect(frame, b);
    // The two cars ahead (see FindsTheLabelledKittiCarsAndTheDashcamCars) at both sizes.
    for (const std::vector<Detection>* dets : {&a, &b}) {
      EXPECT_TRUE(found(*dets, cv::Rect2f(813, 406, 131, 89), 0.6f)) << model;
      EXPECT_TRUE(found(*dets, cv::Rect2f(1010, 405, 187, 92), 0.6f)) << model;
    }
    for (const Detection& d : a)
      if (d.score > 0.5f && d.object_class == ObjectClass::Vehicle) {
        EXPECT_TRUE(found(b, d.box, 0.7f)) << model << " box " << d.box << " score " << d.score;
      }
  }
  for (const char* fixed : {"yolo-fastestv2/model.onnx", "nanodet/nanodet.onnx"}) {
    DnnParams p;
    p.model = models + fixed;
    p.input_size = 416;
    try {
      DnnDetector d(p);
      ADD_FAILURE() << fixed << " ran at 416x416";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("at 416x416"), std::string::npos) << e.what();
    }
  }
  DnnParams odd;
  odd.model = models + "yolox-nano/yolox_nano.onnx";
  odd.input_size = 400;  // not whole cells of stride 32
  EXPECT_THROW(DnnDetector{odd}, std::runtime_error);
}

// The detector on its own thread leaves a core to the stream; in the
// stream OpenCV's own choice (every core) stands; a count given is kept.
TEST(DetectionWorker, LeavesTheStreamingThreadACoreWhenItHasAThreadOfItsOwn) {
  EXPECT_EQ(detectorThreads(0, true, 2), 1);
  EXPECT_EQ(detectorThreads(0, true, 8), 7);
  EXPECT_EQ(detectorThreads(0, true, 1), 1);
  EXPECT_EQ(detectorThreads(0, false, 2), 0);
  EXPECT_EQ(detectorThreads(3, true, 2), 3);
  EXPECT_EQ(detectorThreads(3, false, 2), 3);
}

TEST(DetectionWorker, RunsTasksOneAtATimeAndSaysWhenEachIsReady) {
  DetectionWorker worker;
  EXPECT_FALSE(worker.busy());
  std::mutex gate;
  std::unique_lock<std::mutex> held(gate);  // the first task waits on it
  auto first = worker.start([&](std::vector<Detection>& found) {
    std::lock_guard<std::mutex> wait(gate);
    found.resize(2);
  });
  EXPECT_TRUE(worker.busy());
  EXPECT_FALSE(worker.ready(*first));
  held.unlock();
  // A second task waits for the first: the caller blocks in start().
  auto second = worker.start([](std::vector<Detection>&) { throw std::runtime_error("no frame"); });
  EXPECT_TRUE(worker.ready(*first));
  EXPECT_EQ(first->found.size(), 2u);
  EXPECT_TRUE(first->error.empty());
  worker.waitIdle();
  EXPECT_FALSE(worker.busy());
  ASSERT_TRUE(worker.ready(*second));
  EXPECT_EQ(second->error, "no frame");
  EXPECT_TRUE(second->found.empty());
}

TEST(DetectionWorker, GoingAwayWaitsForTheRunningTask) {
  bool finished = false;
  {
    DetectionWorker worker;
    worker.start([&](std::vector<Detection>&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      finished = true;
    });
  }
  EXPECT_TRUE(finished);
}
