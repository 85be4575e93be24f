// ppdtrack: tracks on every frame (detected or not), identities through
// the detector's interval, the metas through videoconvert ! queue ! tee,
// and bad input (no detections ever, empty boxes, a new frame size) met
// with clear warnings instead of crashes.
#include "bus_harness.hpp"
#include "pipeline.hpp"
#include "video_buffers.hpp"

#include <ppd/ppdmeta.h>
#include <ppd/ppdmeta.hpp>

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstring>
#include <string>

using namespace ppd::test;

namespace {

// A cluttered BGR frame with a two-colour figure in `box`.
cv::Mat frameWith(const cv::Rect& box, cv::Size size = {320, 240}) {
  cv::Mat small(size.height / 8, size.width / 8, CV_8UC3);
  cv::RNG rng(5);
  rng.fill(small, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::Mat img;
  cv::resize(small, img, size, 0, 0, cv::INTER_NEAREST);
  const cv::Rect upper(box.x, box.y, box.width, box.height / 2);
  img(box & cv::Rect(cv::Point(), size)).setTo(cv::Scalar(200, 60, 20));
  img(upper & cv::Rect(cv::Point(), size)).setTo(cv::Scalar(30, 40, 220));
  return img;
}

GstBuffer* bgrBuffer(const cv::Mat& bgr, int frame) {
  GstBuffer* b = ppd::test::bgrBuffer(bgr);
  GST_BUFFER_PTS(b) = GstClockTime(frame) * GST_SECOND / 25;
  GST_BUFFER_DURATION(b) = GST_SECOND / 25;
  return b;
}

void addDetection(GstBuffer* b, const cv::Rect& box, PpdObjectClass cls = PPD_OBJECT_CLASS_PEDESTRIAN,
                  const char* detector = nullptr) {
  PpdObjectsMeta* m = ppd_buffer_get_objects_meta(b);
  if (!m) m = ppd_buffer_add_objects_meta(b);
  PpdObject o = {};
  if (detector) ppd_object_set_detector_name(&o, detector);
  o.id = m->n_objects;
  o.object_class = cls;
  o.x = box.x;
  o.y = box.y;
  o.w = box.width;
  o.h = box.height;
  o.score = 0.9f;
  ppd_objects_meta_add_object(m, &o);
}

// The tracker's harness, fed BGR unless told otherwise.
struct Harness : BusHarness {
  explicit Harness(const char* desc, const char* caps = "video/x-raw,format=BGR,width=320,height=240,framerate=25/1")
      : BusHarness(gst_harness_new_parse(desc), caps) {}
};

}  // namespace

TEST(PpdTrack, TracksOnEveryFrameAndKeepTheirIdThroughTheDetectorsInterval) {
  // Detections on every third frame (ppddetect interval=3) of a figure
  // walking right: every frame gets a tracks meta; once confirmed, the same
  // track is on every frame, following the figure between detections.
  Harness t("ppdtrack");
  guint64 id = 0;
  int with_track = 0;
  for (int k = 0; k < 30; k++) {
    const cv::Rect box(40 + 4 * k, 60, 30, 80);
    GstBuffer* in = bgrBuffer(frameWith(box), k);
    if (k % 3 == 0) addDetection(in, box);
    GstBuffer* out = gst_harness_push_and_pull(t.h, in);
    ASSERT_NE(out, nullptr);
    PpdTracksMeta* m = ppd_buffer_get_tracks_meta(out);
    ASSERT_NE(m, nullptr) << "frame " << k;
    if (k >= 6) {
      ASSERT_EQ(m->n_tracks, 1u) << "frame " << k;
      const PpdTrack& tr = m->tracks[0];
      if (!id) id = tr.id;
      EXPECT_EQ(tr.id, id);
      EXPECT_EQ(tr.object_class, PPD_OBJECT_CLASS_PEDESTRIAN);
      EXPECT_EQ(tr.state, PPD_TRACK_STATE_CONFIRMED);
      EXPECT_NEAR(tr.x, box.x, 6) << "frame " << k;
      EXPECT_EQ(tr.missed, guint(k % 3));
      EXPECT_EQ(tr.first_seen, 0u);
      EXPECT_EQ(tr.last_seen, GstClockTime(k - k % 3) * GST_SECOND / 25);
      EXPECT_EQ(tr.age, guint(k + 1));
      // No ego motion, so no road positions: unknown, not zero.
      EXPECT_TRUE(std::isnan(tr.ego_z));
      EXPECT_TRUE(std::isnan(tr.world_vz));
      with_track++;
    }
    gst_buffer_unref(out);
  }
  EXPECT_EQ(with_track, 24);
  int warnings, errors;
  std::string warning;
  countMessages(t.bus, warnings, errors, &warning);
  EXPECT_EQ(warnings, 1);  // no ego motion: said once
  EXPECT_NE(warning.find("No ego motion"), std::string::npos) << warning;
  EXPECT_EQ(errors, 0);
}

// min-hits=0 (the default): four detections in a row confirm a track when
// HOG made them (its false alarms repeat on scenery), three otherwise; a
// number given is used whatever the detector.
TEST(PpdTrack, MinHitsFollowTheDetectorUnlessGiven) {
  struct Case {
    const char* desc;
    const char* detector;
    int first_confirmed;  // frame index
  };
  for (const Case& c : {Case{"ppdtrack", "hog-dalal-triggs+hog-svm-vehicle", 3}, Case{"ppdtrack", "yolox-nano", 2},
                        Case{"ppdtrack", nullptr, 2}, Case{"ppdtrack min-hits=2", "hog-dalal-triggs", 1}}) {
    Harness t(c.desc);
    guint min_hits = 99;
    g_object_get(gst_harness_find_element(t.h, "ppdtrack"), "min-hits", &min_hits, nullptr);
    int first = -1;
    for (int k = 0; k < 8; k++) {
      const cv::Rect box(60 + 2 * k, 60, 60, 56);
      GstBuffer* in = bgrBuffer(frameWith(box), k);
      addDetection(in, box, PPD_OBJECT_CLASS_VEHICLE, c.detector);
      GstBuffer* out = gst_harness_push_and_pull(t.h, in);
      ASSERT_NE(out, nullptr);
      PpdTracksMeta* m = ppd_buffer_get_tracks_meta(out);
      ASSERT_NE(m, nullptr);
      if (first < 0 && m->n_tracks == 1 && m->tracks[0].state == PPD_TRACK_STATE_CONFIRMED) first = k;
      gst_buffer_unref(out);
    }
    EXPECT_EQ(first, c.first_confirmed) << c.desc << " " << (c.detector ? c.detector : "(no name)");
    EXPECT_EQ(min_hits, std::string(c.desc).find("min-hits") == std::string::npos ? 0u : 2u);
  }
}

TEST(PpdTrack, RoadPositionsFromTheEgoMotionMeta) {
  // A level camera 1.4 m up, f = 250 px on 320x240: a pedestrian whose feet
  // are at row 155 stands 1.4 * 250 / 35 = 10 m ahead.
  Harness t("ppdtrack");
  const double H[9] = {1.0 / 250, 0, -160.0 / 250, 0, 0, 1.4, 0, 1.0 / 250, -120.0 / 250};
  PpdTrack last;
  ppd_track_init(&last);
  for (int k = 0; k < 10; k++) {
    const cv::Rect box(150, 75, 20, 80);
    GstBuffer* in = bgrBuffer(frameWith(box), k);
    PpdEgoMotionMeta* ego = ppd_buffer_add_ego_motion_meta(in);
    ego->valid = TRUE;
    ego->z = 2.0 * k / 25;  // creeping forward at 2 m/s
    ego->speed = 2.0;
    ppd_ego_motion_meta_set_homography(ego, H, 320, 240);
    addDetection(in, box);
    PpdObject& o = ppd_buffer_get_objects_meta(in)->objects[0];
    o.has_ground = TRUE;
    o.ground_x = 0;
    o.ground_z = 10;
    GstBuffer* out = gst_harness_push_and_pull(t.h, in);
    PpdTracksMeta* m = ppd_buffer_get_tracks_meta(out);
    ASSERT_NE(m, nullptr);
    if (m->n_tracks) last = m->tracks[0];
    gst_buffer_unref(out);
  }
  // A pedestrian's footprint centre is 0.15 m behind the face seen; it
  // keeps its distance, so it walks with the car in the drive frame.
  EXPECT_NEAR(last.ego_z, 10.15, 0.2);
  EXPECT_NEAR(last.ego_x, 0, 0.1);
  EXPECT_NEAR(last.world_z, 10.15 + 2.0 * 9 / 25, 0.2);
  EXPECT_NEAR(last.ego_vz, 0, 0.5);
  int warnings, errors;
  countMessages(t.bus, warnings, errors);
  EXPECT_EQ(warnings, 0);
  EXPECT_EQ(errors, 0);
}

TEST(PpdTrack, NoDetectionsEverEmptyBoxesAndANewFrameSize) {
  // No objects meta at all: an empty tracks meta on every frame.
  {
    Harness t("ppdtrack", "video/x-raw,format=I420,width=320,height=240,framerate=25/1");
    for (int k = 0; k < 20; k++) {
      GstBuffer* in = gst_harness_create_buffer(t.h, 320 * 240 * 3 / 2);
      gst_buffer_memset(in, 0, 90, 320 * 240 * 3 / 2);
      GstBuffer* out = gst_harness_push_and_pull(t.h, in);
      PpdTracksMeta* m = ppd_buffer_get_tracks_meta(out);
      ASSERT_NE(m, nullptr);
      EXPECT_EQ(m->n_tracks, 0u);
      gst_buffer_unref(out);
    }
    int warnings, errors;
    countMessages(t.bus, warnings, errors);
    EXPECT_EQ(warnings, 2);  // no ego motion; no timestamps (once each)
    EXPECT_EQ(errors, 0);
  }
  // Zero-size boxes: ignored, said once.
  {
    Harness t("ppdtrack");
    for (int k = 0; k < 10; k++) {
      GstBuffer* in = bgrBuffer(frameWith({10, 10, 20, 40}), k);
      addDetection(in, {50, 50, 0, 0});
      addDetection(in, {80, 50, 20, -3});
      GstBuffer* out = gst_harness_push_and_pull(t.h, in);
      EXPECT_EQ(ppd_buffer_get_tracks_meta(out)->n_tracks, 0u);
      gst_buffer_unref(out);
    }
    int warnings, errors;
    std::string warning;
    countMessages(t.bus, warnings, errors, &warning);
    EXPECT_EQ(warnings, 2);  // no ego motion, empty boxes
    EXPECT_EQ(errors, 0);
  }
  // The frame size changes under confirmed tracks, in NV12 (visual tracking
  // converting regions of both sizes).
  {
    Harness t("ppdtrack", "video/x-raw,format=NV12,width=320,height=240,framerate=25/1");
    const auto push = [&](int w, int h, int k, bool detect) {
      GstVideoInfo info;
      gst_video_info_set_format(&info, GST_VIDEO_FORMAT_NV12, guint(w), guint(h));
      GstBuffer* in = gst_harness_create_buffer(t.h, GST_VIDEO_INFO_SIZE(&info));
      gst_buffer_memset(in, 0, guint8(40 + k), GST_VIDEO_INFO_SIZE(&info));
      GST_BUFFER_PTS(in) = GstClockTime(k) * GST_SECOND / 25;
      if (detect) addDetection(in, {w / 4, h / 4, w / 8, h / 3}, PPD_OBJECT_CLASS_VEHICLE);
      GstBuffer* out = gst_harness_push_and_pull(t.h, in);
      PpdTracksMeta* m = ppd_buffer_get_tracks_meta(out);
      const guint n = m ? m->n_tracks : 999;
      gst_buffer_unref(out);
      return n;
    };
    for (int k = 0; k < 6; k++) push(320, 240, k, k < 4);
    gst_harness_set_src_caps_str(t.h, "video/x-raw,format=NV12,width=641,height=361,framerate=25/1");
    EXPECT_EQ(push(641, 361, 6, false), 0u);  // the old tracks are gone
    for (int k = 7; k < 12; k++) push(641, 361, k, true);
    EXPECT_EQ(push(641, 361, 12, true), 1u);
    int warnings, errors;
    std::string warning;
    countMessages(t.bus, warnings, errors, &warning);
    EXPECT_EQ(errors, 0);
    EXPECT_EQ(warnings, 2);  // no ego motion; the new size
  }
}

TEST(PpdTrack, TracksSurviveVideoconvertQueueAndTee) {
  GstElement* p = parseLaunch(
      "appsrc name=src format=time caps=video/x-raw,format=BGR,width=320,height=240,framerate=25/1 ! ppdtrack ! "
      "videoconvert ! video/x-raw,format=I420 ! queue ! tee name=t ! queue ! appsink name=a sync=false "
      "t. ! queue ! appsink name=b sync=false");
  ASSERT_NE(p, nullptr);
  GstElement* src = gst_bin_get_by_name(GST_BIN(p), "src");
  GstElement* sinks[2] = {gst_bin_get_by_name(GST_BIN(p), "a"), gst_bin_get_by_name(GST_BIN(p), "b")};
  gst_element_set_state(p, GST_STATE_PLAYING);
  for (int k = 0; k < 12; k++) {
    const cv::Rect box(40 + 4 * k, 60, 30, 80);
    GstBuffer* in = bgrBuffer(frameWith(box), k);
    addDetection(in, box);
    ASSERT_EQ(gst_app_src_push_buffer(GST_APP_SRC(src), in), GST_FLOW_OK);
  }
  gst_app_src_end_of_stream(GST_APP_SRC(src));
  for (GstElement* sink : sinks) {
    int frames = 0, tracked = 0;
    guint64 id = 0;
    while (GstSample* s = gst_app_sink_pull_sample(GST_APP_SINK(sink))) {
      GstBuffer* b = gst_sample_get_buffer(s);
      PpdTracksMeta* m = ppd_buffer_get_tracks_meta(b);
      EXPECT_NE(m, nullptr) << "frame " << frames;
      if (m && m->n_tracks == 1) {
        if (!id) id = m->tracks[0].id;
        EXPECT_EQ(m->tracks[0].id, id);
        tracked++;
      }
      frames++;
      gst_sample_unref(s);
    }
    EXPECT_EQ(frames, 12);
    EXPECT_EQ(tracked, 10);  // from the third frame on
    gst_object_unref(sink);
  }
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(src);
  gst_object_unref(p);
}
