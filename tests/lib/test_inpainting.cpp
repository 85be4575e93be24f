// The inpainting verification (paper equation 4): a person-like figure on a
// textured background is kept, the background itself (plain texture, a
// facade edge, a pole) is not, whatever the inpainting method; boxes at the
// border, outside or empty are handled; the detector's flag drops exactly
// what the verifier rejects.
#include "ppd/detect/inpainting_verifier.hpp"
#include "ppd/detect/road_user_detector.hpp"

#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>

using namespace ppd::det;

namespace {

// Stationary BGR texture: blurred noise on a mid grey, like foliage or
// asphalt at a distance.
cv::Mat texture(cv::Size size, int seed) {
  cv::Mat noise(size, CV_8UC3);
  cv::RNG rng(static_cast<uint64_t>(seed));
  rng.fill(noise, cv::RNG::NORMAL, cv::Scalar(110, 120, 115), cv::Scalar(30, 30, 30));
  cv::GaussianBlur(noise, noise, cv::Size(3, 3), 0);
  return noise;
}

// A standing figure 40 x 120 px with its feet at `feet`: head, coat, legs,
// in colours unlike the background, with a little texture of their own.
void drawPerson(cv::Mat& img, cv::Point feet) {
  const int h = 120, x = feet.x, top = feet.y - h;
  cv::ellipse(img, {x, top + 10}, {8, 10}, 0, 0, 360, cv::Scalar(90, 140, 200), cv::FILLED);
  cv::rectangle(img, cv::Rect(x - 16, top + 20, 32, 50), cv::Scalar(40, 30, 160), cv::FILLED);
  cv::rectangle(img, cv::Rect(x - 13, top + 70, 10, 50), cv::Scalar(60, 40, 30), cv::FILLED);
  cv::rectangle(img, cv::Rect(x + 3, top + 70, 10, 50), cv::Scalar(60, 40, 30), cv::FILLED);
  for (int i = 0; i < 6; i++) cv::line(img, {x - 16, top + 25 + 8 * i}, {x + 16, top + 25 + 8 * i}, cv::Scalar(20, 20, 120), 1);
}

const InpaintMethod kMethods[] = {InpaintMethod::Exemplar, InpaintMethod::Telea, InpaintMethod::NavierStokes};

class Methods : public testing::TestWithParam<InpaintMethod> {};

}  // namespace

TEST_P(Methods, APersonIsKeptAndBackgroundIsRejected) {
  InpaintingParams p;
  p.method = GetParam();
  InpaintingVerifier v(p);
  cv::Mat scene = texture({400, 300}, 1);
  drawPerson(scene, {200, 240});
  const cv::Rect person(178, 116, 44, 128);
  const float person_d = v.dissimilarity(scene, person);
  EXPECT_TRUE(v.keep(scene, person)) << inpaintMethodName(p.method) << " person " << person_d;

  const cv::Mat plain = texture({400, 300}, 2);
  const cv::Rect patch(180, 90, 44, 128);
  const float plain_d = v.dissimilarity(plain, patch);
  EXPECT_FALSE(v.keep(plain, patch)) << inpaintMethodName(p.method) << " texture " << plain_d;
  EXPECT_LT(plain_d, person_d);

  // A facade edge: two textures meeting down the middle of the box.
  cv::Mat facade = texture({400, 300}, 3);
  facade.colRange(200, 400) = facade.colRange(200, 400) * 0.5 + cv::Scalar(20, 60, 90);
  EXPECT_FALSE(v.keep(facade, patch)) << inpaintMethodName(p.method) << " edge " << v.dissimilarity(facade, patch);

  // A pole through the box and beyond it, above and below.
  cv::Mat pole = texture({400, 300}, 4);
  cv::rectangle(pole, cv::Rect(196, 0, 8, 300), cv::Scalar(70, 70, 70), cv::FILLED);
  EXPECT_FALSE(v.keep(pole, patch)) << inpaintMethodName(p.method) << " pole " << v.dissimilarity(pole, patch);
}

INSTANTIATE_TEST_SUITE_P(Inpainting, Methods, testing::ValuesIn(kMethods),
                         [](const testing::TestParamInfo<InpaintMethod>& i) {
                           std::string n = inpaintMethodName(i.param);
                           n.erase(std::remove(n.begin(), n.end(), '-'), n.end());
                           return n;
                         });

TEST(InpaintingVerifier, GreyFramesWorkToo) {
  InpaintingVerifier v;
  cv::Mat scene = texture({400, 300}, 1), gray;
  drawPerson(scene, {200, 240});
  cv::cvtColor(scene, gray, cv::COLOR_BGR2GRAY);
  EXPECT_TRUE(v.keep(gray, cv::Rect(178, 116, 44, 128)));
  cv::cvtColor(texture({400, 300}, 2), gray, cv::COLOR_BGR2GRAY);
  EXPECT_FALSE(v.keep(gray, cv::Rect(180, 90, 44, 128)));
}

TEST(InpaintingVerifier, BordersEmptyAndOutsideBoxesAreHandledByEveryMethod) {
  for (InpaintMethod m : {InpaintMethod::Exemplar, InpaintMethod::Telea, InpaintMethod::NavierStokes,
                          InpaintMethod::ShiftMap}) {
    SCOPED_TRACE(inpaintMethodName(m));
    InpaintingParams p;
    p.method = m;
    InpaintingVerifier v(p);
    cv::Mat scene = texture({320, 240}, 5);
    // Empty, outside, degenerate: nothing to judge, so kept.
    EXPECT_EQ(v.dissimilarity(scene, cv::Rect(10, 10, 0, 0)), 1.0f);
    EXPECT_EQ(v.dissimilarity(scene, cv::Rect(-50, -50, 20, 40)), 1.0f);
    EXPECT_EQ(v.dissimilarity(scene, cv::Rect(500, 10, 20, 40)), 1.0f);
    EXPECT_EQ(v.dissimilarity(scene, cv::Rect(5, 5, 1, 40)), 1.0f);
    // The whole frame: no context left.
    EXPECT_EQ(v.dissimilarity(scene, cv::Rect(0, 0, 320, 240)), 1.0f);
    // Touching or crossing each border, tiny and huge: a value in [0, 1].
    for (const cv::Rect& b : {cv::Rect(0, 0, 30, 90), cv::Rect(300, 200, 40, 120), cv::Rect(-10, 100, 30, 90),
                              cv::Rect(150, -20, 30, 90), cv::Rect(100, 100, 2, 3), cv::Rect(0, 0, 320, 200),
                              cv::Rect(10, 0, 300, 240)}) {
      const float d = v.dissimilarity(scene, b);
      EXPECT_GE(d, 0.0f) << b;
      EXPECT_LE(d, 1.0f) << b;
    }
    // A tiny frame, narrower than a patch, in grey too.
    EXPECT_LE(v.dissimilarity(texture({12, 30}, 6), cv::Rect(4, 5, 4, 20)), 1.0f);
    cv::Mat gray;
    cv::cvtColor(scene, gray, cv::COLOR_BGR2GRAY);
    EXPECT_LE(v.dissimilarity(gray, cv::Rect(300, 200, 40, 120)), 1.0f);
  }
}

TEST(InpaintingVerifier, TheShapeWeightHasMeanOneAndPeaksOnTheBodyAxis) {
  const cv::Mat w = InpaintingVerifier::shapeWeight({16, 48});
  EXPECT_NEAR(cv::mean(w)[0], 1.0, 1e-4);
  for (int y : {2, 20, 40}) {
    const float* row = w.ptr<float>(y);
    EXPECT_GT(row[7], row[0]) << "row " << y;
    EXPECT_GT(row[8], row[15]) << "row " << y;
  }
  // The shoulders are wider than the head.
  EXPECT_GT(w.at<float>(16, 2), w.at<float>(1, 2));
  const cv::Mat flat = InpaintingVerifier::shapeWeight({16, 48}, false);
  EXPECT_EQ(cv::countNonZero(flat != 1.0f), 0);
}

TEST(InpaintingVerifier, TheDetectorDropsExactlyWhatTheVerifierRejects) {
  const std::string clip_frame = ppd::test::sharedData() + "/detection/kitti-object/image_2/000000.png";
  if (!std::filesystem::exists(clip_frame)) GTEST_SKIP() << "no KITTI frames under " << ppd::test::sharedData();
  const cv::Mat bgr = cv::imread(clip_frame);
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  RoadUserParams p;
  p.geometry = false;
  p.people_threshold = -0.5;  // many candidates, most of them wrong
  RoadUserDetector plain(p);
  p.verify_pedestrians = true;
  RoadUserDetector verified(p);
  std::vector<Detection> all, kept;
  plain.detect(bgr, gray, nullptr, all);
  verified.detect(bgr, gray, nullptr, kept);
  ASSERT_GT(all.size(), 0u);
  InpaintingVerifier v(p.inpainting);
  std::size_t expected = 0;
  for (const Detection& d : all) expected += v.keep(bgr, cv::Rect(d.box));
  EXPECT_EQ(kept.size(), expected);
  EXPECT_EQ(verified.verified(), int(all.size()));
  EXPECT_EQ(verified.rejectedByInpainting(), int(all.size() - kept.size()));
  EXPECT_EQ(plain.verified(), 0);
}
