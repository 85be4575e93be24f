// ppdsimsrc: negotiates the formats it lists, stamps frames by their time,
// is deterministic, writes valid ground truth, and fails clearly on bad input.
#include "child_process.hpp"
#include "pipeline.hpp"

#include "ppd/json.hpp"

#include <gst/app/gstappsink.h>
#include <gst/video/video.h>
#include <glib/gstdio.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace ppd::test;

namespace {

struct Pulled {
  std::vector<GstClockTime> pts, duration;
  std::vector<std::string> checksums;
  std::string caps;
  double variance = 0;  // of the first frame's first plane
  std::string error;
};

Pulled pull(const std::string& src_desc, const std::string& caps, int n) {
  Pulled out;
  GstElement* p = parseLaunch(src_desc + " num-buffers=" + std::to_string(n) + " ! " + caps +
                              " ! appsink name=sink sync=false");
  if (!p) return out;
  GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "sink");
  gst_element_set_state(p, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(p);
  const GstClockTime deadline = gst_util_get_timestamp() + 120 * GST_SECOND;
  for (;;) {
    GstSample* s = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), GST_SECOND / 10);
    if (!s) {
      // No frame yet: finished, failed, or still working.
      if (gst_app_sink_is_eos(GST_APP_SINK(sink))) break;
      if (GstMessage* msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR)) {
        GError* e = nullptr;
        gst_message_parse_error(msg, &e, nullptr);
        out.error = e->message;
        g_error_free(e);
        gst_message_unref(msg);
        break;
      }
      if (gst_util_get_timestamp() > deadline) {
        out.error = "timed out";
        break;
      }
      continue;
    }
    GstBuffer* b = gst_sample_get_buffer(s);
    out.pts.push_back(GST_BUFFER_PTS(b));
    out.duration.push_back(GST_BUFFER_DURATION(b));
    GstMapInfo m;
    gst_buffer_map(b, &m, GST_MAP_READ);
    gchar* sum = g_compute_checksum_for_data(G_CHECKSUM_SHA256, m.data, m.size);
    out.checksums.push_back(sum);
    g_free(sum);
    if (out.pts.size() == 1) {
      gchar* c = gst_caps_to_string(gst_sample_get_caps(s));
      out.caps = c;
      g_free(c);
      GstVideoInfo info;
      gst_video_info_from_caps(&info, gst_sample_get_caps(s));
      const int w = GST_VIDEO_INFO_COMP_WIDTH(&info, 0), h = GST_VIDEO_INFO_COMP_HEIGHT(&info, 0);
      const int stride = GST_VIDEO_INFO_PLANE_STRIDE(&info, 0);
      const int ps = GST_VIDEO_INFO_COMP_PSTRIDE(&info, 0);
      double sum1 = 0, sum2 = 0;
      for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
          const double v = m.data[y * stride + x * ps];
          sum1 += v;
          sum2 += v * v;
        }
      const double cnt = double(w) * h;
      out.variance = sum2 / cnt - (sum1 / cnt) * (sum1 / cnt);
    }
    gst_buffer_unmap(b, &m);
    gst_sample_unref(s);
  }
  if (GstMessage* msg = out.error.empty() ? gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR) : nullptr) {
    GError* e = nullptr;
    gst_message_parse_error(msg, &e, nullptr);
    out.error = e->message;
    g_error_free(e);
    gst_message_unref(msg);
  }
  gst_object_unref(bus);
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(sink);
  gst_object_unref(p);
  return out;
}

}  // namespace

TEST(PpdSimSrc, NegotiatesEveryListedFormat) {
  for (const char* fmt : {"BGR", "RGB", "BGRx", "RGBx", "BGRA", "RGBA", "I420", "NV12", "GRAY8"}) {
    Pulled p = pull("ppdsimsrc scenario=cruise",
                    std::string("video/x-raw,format=") + fmt + ",width=322,height=182,framerate=10/1", 3);
    ASSERT_EQ(p.pts.size(), 3u) << fmt << ": " << p.error;
    EXPECT_NE(p.caps.find(fmt), std::string::npos) << p.caps;
    EXPECT_GT(p.variance, 50.0) << fmt << ": a frame with a real picture";
  }
  // Odd sizes too (the chroma of I420 rounds up).
  Pulled odd = pull("ppdsimsrc scenario=cruise", "video/x-raw,format=I420,width=161,height=91", 2);
  EXPECT_EQ(odd.pts.size(), 2u) << odd.error;
}

TEST(PpdSimSrc, FixatesToTheScenarioCameraAndStampsFramesByTime) {
  Pulled p = pull("ppdsimsrc scenario=cruise", "video/x-raw", 4);
  ASSERT_EQ(p.pts.size(), 4u) << p.error;
  EXPECT_NE(p.caps.find("width=(int)1280"), std::string::npos) << p.caps;
  EXPECT_NE(p.caps.find("height=(int)720"), std::string::npos) << p.caps;
  EXPECT_NE(p.caps.find("framerate=(fraction)30/1"), std::string::npos) << p.caps;
  for (size_t i = 0; i < 4; i++) {
    EXPECT_EQ(p.pts[i], gst_util_uint64_scale(i, GST_SECOND, 30));
    EXPECT_EQ(p.pts[i] + p.duration[i], gst_util_uint64_scale(i + 1, GST_SECOND, 30));
  }
}

TEST(PpdSimSrc, SameSeedSameFramesOtherSeedOtherFrames) {
  const std::string caps = "video/x-raw,format=GRAY8,width=160,height=90,framerate=10/1";
  Pulled a = pull("ppdsimsrc scenario=overtake seed=4", caps, 20);
  Pulled b = pull("ppdsimsrc scenario=overtake seed=4", caps, 20);
  Pulled c = pull("ppdsimsrc scenario=overtake seed=5", caps, 20);
  ASSERT_EQ(a.checksums.size(), 20u);
  EXPECT_EQ(a.checksums, b.checksums);
  EXPECT_NE(a.checksums, c.checksums);
}

TEST(PpdSimSrc, SameSeedSameGroundTruth) {
  const std::string a = tempPath("a.json"), b = tempPath("b.json");
  const std::string caps = "video/x-raw,width=96,height=54,framerate=10/1";
  pull("ppdsimsrc scenario=sudden-stop-vehicle seed=3 ground-truth=" + a, caps, 1000);
  pull("ppdsimsrc scenario=sudden-stop-vehicle seed=3 ground-truth=" + b, caps, 1000);
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  const std::string ta = slurp(a);
  EXPECT_GT(ta.size(), 1000u);
  EXPECT_EQ(ta, slurp(b));
  for (const std::string& p : {a, b}) {
    g_unlink(p.c_str());
    g_unlink((p.substr(0, p.size() - 5) + ".poses.txt").c_str());
  }
}

TEST(PpdSimSrc, LiveSourceDeliversFramesAtTheirTime) {
  // With is-live the sink's own sync is not needed: frames come on the clock.
  const gint64 start = g_get_monotonic_time();
  Pulled p = pull("ppdsimsrc scenario=cruise is-live=true",
                  "video/x-raw,width=64,height=36,framerate=10/1", 6);
  const double secs = double(g_get_monotonic_time() - start) / 1e6;
  ASSERT_EQ(p.pts.size(), 6u) << p.error;
  EXPECT_GE(secs, 0.45);  // frame 5 is due 0.5 s after frame 0
}

// A consumer that takes 100 ms a frame behind a 30 fps live camera: the
// camera skips the frames whose time passed (each delivered one is the
// frame of its moment), unless drop-late is off; the ground truth still has
// every frame, the skipped ones marked.
TEST(PpdSimSrc, ALiveCameraBehindTheClockSkipsFramesInsteadOfLagging) {
  const std::string caps = "video/x-raw,width=160,height=90,framerate=30/1 ! identity sleep-time=100000";
  const std::string path = tempPath("gt-live.json");
  Pulled dropping = pull("ppdsimsrc scenario=cruise is-live=true ground-truth=" + path, caps, 20);
  Pulled lagging = pull("ppdsimsrc scenario=cruise is-live=true drop-late=false", caps, 20);
  ASSERT_EQ(dropping.pts.size(), 20u) << dropping.error;
  ASSERT_EQ(lagging.pts.size(), 20u) << lagging.error;
  // Late: every frame, 1/30 s apart, however long they took to come.
  EXPECT_EQ(lagging.pts.back() - lagging.pts.front(), gst_util_uint64_scale(19, GST_SECOND, 30));
  // Dropping: about a frame a 100 ms (at least 3 frames apart on average).
  const double span = double(dropping.pts.back() - dropping.pts.front()) / GST_SECOND;
  EXPECT_GE(span, 19 * 0.1 * 0.9) << "the camera did not keep up with the clock";
  for (std::size_t i = 1; i < dropping.pts.size(); i++) EXPECT_GT(dropping.pts[i], dropping.pts[i - 1]);

  const ppd::Json gt = ppd::Json::parse(readFile(path));
  const auto& frames = gt.find("frames")->asArray();
  int uncaptured = 0;
  long long first = -1;  // the first frame captured (0 unless the start was late)
  for (std::size_t i = 0; i < frames.size(); i++) {
    EXPECT_EQ(frames[i].find("frame")->asNumber(), double(i));
    const ppd::Json* captured = frames[i].find("captured");
    if (captured && !captured->asBool()) {
      uncaptured++;
      EXPECT_TRUE(frames[i].find("objects")->asArray().empty());
    } else if (first < 0) {
      first = (long long)i;
    }
  }
  // The base class shifts a live source's times by its startup latency (how
  // late the first frame was): count frames from the first one's time.
  const long long last =
      first + (long long)(gst_util_uint64_scale_round(dropping.pts.back() - dropping.pts.front(), 30, GST_SECOND));
  EXPECT_EQ((long long)frames.size(), last + 1) << "every frame up to the last, at its index";
  EXPECT_EQ(uncaptured, int(frames.size()) - 20);
  g_unlink(path.c_str());
}

TEST(PpdSimSrc, TextureFolderDressesVehicles) {
  const char* shared = g_getenv("PPD_SHARED_DATA");
  const std::string folder = std::string(shared ? shared : "") + "/crops/vehicles/KITTI_extracted";
  if (!g_file_test(folder.c_str(), G_FILE_TEST_IS_DIR)) GTEST_SKIP() << "no " << folder;
  const std::string caps = "video/x-raw,format=GRAY8,width=320,height=180,framerate=10/1";
  Pulled plain = pull("ppdsimsrc scenario=tailgating seed=2", caps, 2);
  Pulled dressed = pull("ppdsimsrc scenario=tailgating seed=2 texture-folder=" + folder, caps, 2);
  ASSERT_EQ(dressed.pts.size(), 2u) << dressed.error;
  EXPECT_NE(plain.checksums, dressed.checksums);
}

TEST(PpdSimSrc, WritesGroundTruthAndKittiPoses) {
  const std::string path = tempPath("gt.json");
  // 10 fps: the overtake scenario's 22 s are 220 frames.
  Pulled p = pull("ppdsimsrc scenario=overtake seed=2 ground-truth=" + path,
                  "video/x-raw,width=320,height=180,framerate=10/1", 1000);
  ASSERT_TRUE(p.error.empty()) << p.error;
  ASSERT_EQ(p.pts.size(), 220u);
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const ppd::Json gt = ppd::Json::parse(ss.str());
  ASSERT_EQ(gt.find("frames")->size(), 220u);
  EXPECT_EQ(gt.find("camera")->find("width")->asNumber(), 320);
  const auto& events = gt.find("events")->asArray();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].find("type")->asString(), "overtake");
  // A vehicle in view in the first frame, with a box inside the frame.
  const auto& objects = gt.find("frames")->asArray()[0].find("objects")->asArray();
  ASSERT_FALSE(objects.empty());
  const auto& box = objects[0].find("box")->asArray();
  EXPECT_GE(box[0].asNumber(), 0);
  EXPECT_LE(box[0].asNumber() + box[2].asNumber(), 320);
  std::ifstream poses(path.substr(0, path.size() - 5) + ".poses.txt");
  int lines = 0;
  for (std::string l; std::getline(poses, l);) lines++;
  EXPECT_EQ(lines, 220);
  g_unlink(path.c_str());
}

TEST(PpdSimSrc, BadScenariosAreElementErrors) {
  Pulled missing = pull("ppdsimsrc scenario=no-such-scenario", "video/x-raw", 2);
  EXPECT_TRUE(missing.pts.empty());
  EXPECT_NE(missing.error.find("no-such-scenario"), std::string::npos) << missing.error;

  const std::string path = tempPath("broken.json");
  std::ofstream(path) << "{\"duration\": \"soon\"}";
  Pulled broken = pull("ppdsimsrc scenario=" + path, "video/x-raw", 2);
  EXPECT_TRUE(broken.pts.empty());
  EXPECT_NE(broken.error.find("Cannot use scenario"), std::string::npos) << broken.error;
  g_unlink(path.c_str());

  Pulled unwritable = pull("ppdsimsrc scenario=cruise ground-truth=/no/such/dir/gt.json",
                           "video/x-raw,width=64,height=36", 2);
  EXPECT_TRUE(unwritable.pts.empty());
  EXPECT_NE(unwritable.error.find("/no/such/dir/gt.json"), std::string::npos) << unwritable.error;
}
