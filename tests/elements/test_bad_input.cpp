// Bad input through the elements and the real pipeline (issue 10, point 1):
// damaged and non-video files, caps the elements cannot take, unusable
// calibrations, broken model files, bad scenarios and timestamps that jump.
// Every case must end in a clear error or warning within a bounded time,
// never a crash or a hang, and leave what the diary already held intact.
#include "bus_harness.hpp"
#include "meta_samples.hpp"
#include "pipeline.hpp"
#include "test_encoding.hpp"
#include "test_paths.hpp"
#include "video_buffers.hpp"

#include "ppd/diary/diary.hpp"
#include "ppd/odometry/trajectory_metrics.hpp"

#include <ppd/ppdmeta.h>
#include <ppd/ppdmeta.hpp>

#include <gst/check/gstharness.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace diary = ppd::diary;
using namespace ppd::test;

namespace {

// ---------------------------------------------------------------------------
// Damaged video files through the whole chain into a diary.

// The analysis chain as ppd-record builds it, from a file into `db`. No
// commit of the trajectory until the sink stops: what a damaged file leaves
// in the diary is what stopping (at EOS or on an error) stores.
std::string chainFrom(const std::string& file, const std::string& db) {
  return "filesrc location=" + file +
         " ! decodebin ! videoconvert ! ppdodometry fx=554.256 fy=554.256 camera-height=1.4 "
         "! ppddetect ! ppdtrack ! ppdevents ! ppddiarysink name=diary commit-interval=600 location=" +
         db;
}

struct Played {
  PipelineResult result;
  int frames = 0;  // buffers that reached the diary sink
  double seconds = 0;
};

Played play(const std::string& desc, double timeout_s) {
  Played out;
  GstElement* p = parseLaunch(desc);
  if (!p) return out;
  GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "diary");
  if (sink) {
    GstPad* pad = gst_element_get_static_pad(sink, "sink");
    gst_pad_add_probe(
        pad, GST_PAD_PROBE_TYPE_BUFFER,
        [](GstPad*, GstPadProbeInfo*, gpointer data) {
          g_atomic_int_inc(static_cast<int*>(data));
          return GST_PAD_PROBE_OK;
        },
        &out.frames, nullptr);
    gst_object_unref(pad);
    gst_object_unref(sink);
  }
  const gint64 t0 = g_get_monotonic_time();
  out.result = runToEos(p, timeout_s);
  out.seconds = double(g_get_monotonic_time() - t0) / G_USEC_PER_SEC;
  gst_object_unref(p);
  return out;
}

struct DriveSnapshot {
  int64_t id = 0;
  double duration = 0, distance = 0;
  std::size_t samples = 0;
  std::string source;
};

std::vector<DriveSnapshot> drivesIn(const std::string& db) {
  std::vector<DriveSnapshot> out;
  diary::Diary d(db, diary::Diary::Mode::ReadOnly);
  for (const diary::Drive& dr : d.drives())
    out.push_back({dr.id, dr.totals.duration, dr.totals.distance, d.trajectory(dr.id).size(), dr.info.source_uri});
  return out;
}

class DamagedVideo : public ::testing::Test {
 protected:
  static std::unique_ptr<TempDir> folder_;
  static fs::path dir_;
  static std::string good_;     // 6 s of a simulated drive, VP8 in WebM
  static std::string diary_;    // a diary holding that drive
  static int good_frames_;
  static std::vector<DriveSnapshot> before_;

  static void SetUpTestSuite() {
    folder_ = std::make_unique<TempDir>("ppd-test-bad");
    ASSERT_FALSE(folder_->path().empty()) << "no temporary folder";
    dir_ = folder_->path();
    good_ = (dir_ / "good.webm").string();
    GstElement* enc = parseLaunch(
        "ppdsimsrc scenario=sudden-stop seed=3 num-buffers=180 ! "
        "video/x-raw,width=640,height=360,framerate=30/1 ! videoconvert "
        "! " + std::string(kVp8Encoder) + " keyframe-max-dist=30 ! webmmux ! filesink location=" +
        good_);
    ASSERT_NE(enc, nullptr);
    const PipelineResult made = runToEos(enc, 180);
    gst_object_unref(enc);
    ASSERT_TRUE(made.eos) << "could not make the drive video: " << made.error;

    diary_ = (dir_ / "earlier.db").string();
    const Played first = play(chainFrom(good_, diary_), 300);
    ASSERT_TRUE(first.result.eos) << first.result.error;
    good_frames_ = first.frames;
    ASSERT_EQ(good_frames_, 180);
    before_ = drivesIn(diary_);
    ASSERT_EQ(before_.size(), 1u);
    ASSERT_GT(before_[0].samples, 0u);
  }
  static void TearDownTestSuite() { folder_.reset(); }

  // A copy of the diary with the earlier drive, for one test to add to.
  std::string freshDiary(const char* name) {
    const fs::path p = dir_ / name;
    fs::copy_file(diary_, p, fs::copy_options::overwrite_existing);
    return p.string();
  }

  std::string writeFile(const char* name, const std::string& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p.string();
  }

  std::string goodBytes() {
    std::ifstream in(good_, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

  // The earlier drive is still there, unchanged, and the diary is sound.
  void expectEarlierDriveIntact(const std::string& db) {
    diary::Diary d(db, diary::Diary::Mode::ReadOnly);
    EXPECT_EQ(d.check(), "ok");
    const std::vector<DriveSnapshot> now = drivesIn(db);
    ASSERT_GE(now.size(), 1u);
    EXPECT_EQ(now[0].id, before_[0].id);
    EXPECT_EQ(now[0].samples, before_[0].samples);
    EXPECT_DOUBLE_EQ(now[0].duration, before_[0].duration);
    EXPECT_DOUBLE_EQ(now[0].distance, before_[0].distance);
  }
};

std::unique_ptr<TempDir> DamagedVideo::folder_;
fs::path DamagedVideo::dir_;
std::string DamagedVideo::good_;
std::string DamagedVideo::diary_;
int DamagedVideo::good_frames_ = 0;
std::vector<DriveSnapshot> DamagedVideo::before_;

}  // namespace

TEST_F(DamagedVideo, AFileCutMidFrameKeepsTheFramesBeforeTheCut) {
  // Cut at 55 % of the bytes: inside a frame's data, not on a boundary.
  const std::string bytes = goodBytes();
  const std::string cut = writeFile("cut.webm", bytes.substr(0, bytes.size() * 55 / 100 + 7));
  const std::string db = freshDiary("cut.db");
  const Played r = play(chainFrom(cut, db), 120);
  std::printf("cut: %d of %d frames in %.1f s; warning \"%s\"\n", r.frames, good_frames_, r.seconds,
              r.result.warning.c_str());
  EXPECT_TRUE(r.result.eos) << r.result.error;
  EXPECT_LT(r.seconds, 120);
  EXPECT_GT(r.frames, good_frames_ * 4 / 10);
  EXPECT_LT(r.frames, good_frames_);
  expectEarlierDriveIntact(db);
  const std::vector<DriveSnapshot> now = drivesIn(db);
  ASSERT_EQ(now.size(), 2u);
  EXPECT_GT(now[1].samples, 0u);
  EXPECT_GT(now[1].duration, 0.4 * before_[0].duration);
  EXPECT_LT(now[1].duration, before_[0].duration);
}

TEST_F(DamagedVideo, FlippedBytesWarnAndTheDriveIsStillRecorded) {
  // 300 random bytes from 40 % to 60 % of the file flipped: damaged
  // blocks in the container and damaged VP8 frames.
  std::string bytes = goodBytes();
  std::mt19937 random(11);
  std::uniform_int_distribution<std::size_t> at(bytes.size() * 4 / 10, bytes.size() * 6 / 10);
  for (int i = 0; i < 300; i++) bytes[at(random)] ^= char(0xff);
  const std::string flipped = writeFile("flipped.webm", bytes);
  const std::string db = freshDiary("flipped.db");
  const Played r = play(chainFrom(flipped, db), 120);
  std::printf("flipped: %d of %d frames in %.1f s, %s; warning \"%s\", error \"%s\"\n", r.frames, good_frames_,
              r.seconds, r.result.eos ? "EOS" : "no EOS", r.result.warning.c_str(), r.result.error.c_str());
  // The demuxer or the decoder says so; the stream goes on or ends, never hangs.
  EXPECT_FALSE(r.result.warning.empty() && r.result.error.empty()) << "no word of the damage";
  EXPECT_NE(r.result.error, "timed out");
  EXPECT_LT(r.seconds, 120);
  EXPECT_GT(r.frames, good_frames_ * 3 / 10);  // the frames before the damage
  expectEarlierDriveIntact(db);
  const std::vector<DriveSnapshot> now = drivesIn(db);
  ASSERT_EQ(now.size(), 2u);
  EXPECT_GT(now[1].samples, 0u);
  EXPECT_GT(now[1].duration, 0.3 * before_[0].duration);
}

TEST_F(DamagedVideo, AnErrorMidDriveKeepsWhatWasRecordedUpToIt) {
  // Whatever fails upstream mid-drive (here identity's error-after, as a
  // source or decoder failing at frame 90): the pipeline errors out, and the
  // drive up to the failure is in the diary beside the earlier one.
  const std::string db = freshDiary("failed.db");
  std::string desc = chainFrom(good_, db);
  desc.replace(desc.find("! videoconvert"), 0, "! identity error-after=90 ");
  const Played r = play(desc, 120);
  std::printf("failed: %d of %d frames in %.1f s; error \"%s\"\n", r.frames, good_frames_, r.seconds,
              r.result.error.c_str());
  EXPECT_FALSE(r.result.eos);
  EXPECT_FALSE(r.result.error.empty());
  EXPECT_NE(r.result.error, "timed out");
  EXPECT_GE(r.frames, 80);
  EXPECT_LT(r.frames, 90);
  expectEarlierDriveIntact(db);
  const std::vector<DriveSnapshot> now = drivesIn(db);
  ASSERT_EQ(now.size(), 2u);
  EXPECT_GT(now[1].samples, 0u);
  EXPECT_GT(now[1].duration, 2.5);  // of the 3 s before the failure
}

TEST_F(DamagedVideo, AnEmptyFileIsAnErrorAndAddsNoDrive) {
  const std::string empty = writeFile("empty.webm", "");
  const std::string db = freshDiary("empty.db");
  const Played r = play(chainFrom(empty, db), 60);
  std::printf("empty: error \"%s\", %zu drive(s)\n", r.result.error.c_str(), drivesIn(db).size());
  EXPECT_FALSE(r.result.eos);
  EXPECT_NE(r.result.error.find("no data"), std::string::npos) << r.result.error;
  EXPECT_EQ(r.frames, 0);
  expectEarlierDriveIntact(db);
  for (const DriveSnapshot& d : drivesIn(db)) EXPECT_TRUE(d.id == before_[0].id || d.samples == 0);
}

TEST_F(DamagedVideo, AFileThatIsNotVideoIsAnErrorAndAddsNoDrive) {
  const std::string text = writeFile("notes.webm", "Shopping list:\n  milk\n  bread\n  a new dashcam\n");
  const std::string db = freshDiary("text.db");
  const Played r = play(chainFrom(text, db), 60);
  std::printf("text: error \"%s\", %zu drive(s)\n", r.result.error.c_str(), drivesIn(db).size());
  EXPECT_FALSE(r.result.eos);
  EXPECT_NE(r.result.error.find("Could not determine type of stream"), std::string::npos) << r.result.error;
  EXPECT_EQ(r.frames, 0);
  expectEarlierDriveIntact(db);
  for (const DriveSnapshot& d : drivesIn(db)) EXPECT_TRUE(d.id == before_[0].id || d.samples == 0);
}

// ---------------------------------------------------------------------------
// Caps an element cannot take: refused at negotiation, with a warning from
// the element naming what it refused and why, then the upstream error.

namespace {

// `caps` arriving at `element` at run time (as a decoder's caps do, known
// only once the stream plays): appsrc without caps at link time, then set.
PipelineResult negotiateAtRunTime(const std::string& element, const std::string& caps) {
  GstElement* p = parseLaunch("appsrc name=src format=time ! " + element + " ! fakesink");
  if (!p) return {};
  GstElement* src = gst_bin_get_by_name(GST_BIN(p), "src");
  GstCaps* c = gst_caps_from_string(caps.c_str());
  g_object_set(src, "caps", c, nullptr);
  gst_caps_unref(c);
  gst_element_set_state(p, GST_STATE_PLAYING);
  // A small buffer: refused caps fail before any pixel is looked at.
  GstBuffer* b = gst_buffer_new_allocate(nullptr, 64, nullptr);
  GST_BUFFER_PTS(b) = 0;
  GstFlowReturn flow = GST_FLOW_OK;
  g_signal_emit_by_name(src, "push-buffer", b, &flow);
  gst_buffer_unref(b);
  g_signal_emit_by_name(src, "end-of-stream", &flow);
  gst_object_unref(src);
  PipelineResult r = runToEos(p, 30);
  gst_object_unref(p);
  return r;
}

// The launch line `caps ! element` is refused at link time; its message.
std::string linkError(const std::string& element, const std::string& caps) {
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(("videotestsrc num-buffers=2 ! " + caps + " ! " + element + " ! fakesink").c_str(),
                                   &err);
  const std::string m = err ? err->message : "";
  g_clear_error(&err);
  if (p) gst_object_unref(p);
  return m;
}

bool acceptsCaps(const char* factory, const std::string& caps) {
  GstElement* e = gst_element_factory_make(factory, nullptr);
  GstPad* pad = gst_element_get_static_pad(e, "sink");
  GstCaps* c = gst_caps_from_string(caps.c_str());
  const bool ok = gst_pad_query_accept_caps(pad, c);
  gst_caps_unref(c);
  gst_object_unref(pad);
  gst_object_unref(e);
  return ok;
}

}  // namespace

TEST(BadCaps, SizesAndFormatsTheVideoElementsCannotTakeAreRefusedSayingWhy) {
  struct Case {
    const char* element;
    const char* caps;
    const char* says;  // in the element's warning
  };
  const Case cases[] = {
      {"ppdodometry", "video/x-raw,format=GRAY8,width=1,height=1", "width 1 is not in [ 64, 4096 ]"},
      {"ppdodometry", "video/x-raw,format=GRAY8,width=8000,height=8000", "width 8000"},
      {"ppdodometry", "video/x-raw,format=BGR,width=320,height=240", "format BGR is not in"},
      {"ppddetect", "video/x-raw,format=GRAY8,width=1,height=1", "width 1"},
      {"ppddetect", "video/x-raw,format=GRAY8,width=8000,height=8000", "width 8000 is not in [ 64, 4096 ]"},
      {"ppddetect", "video/x-raw,format=YUY2,width=320,height=240", "format YUY2"},
      {"ppdtrack", "video/x-raw,format=GRAY8,width=1,height=1", "height 1 is not in [ 48, 8192 ]"},
      {"ppdtrack", "video/x-raw,format=GRAY16_LE,width=320,height=240", "format GRAY16_LE"},
      {"ppdoverlay", "video/x-raw,format=GRAY8,width=1,height=1", "width 1 is not in [ 16, 16384 ]"},
      {"ppdoverlay", "video/x-raw,format=v210,width=320,height=240", "format v210"},
  };
  for (const Case& c : cases) {
    EXPECT_FALSE(acceptsCaps(c.element, c.caps)) << c.element << " " << c.caps;
    // In a launch line: the link fails, naming the caps.
    EXPECT_NE(linkError(c.element, c.caps).find("can't handle caps"), std::string::npos) << c.element << " " << c.caps;
    // At run time: the element says what it refused and why, then the
    // source's not-negotiated error ends the stream.
    const PipelineResult r = negotiateAtRunTime(c.element, c.caps);
    std::printf("%s: warning \"%s\", error \"%s\"\n", c.caps, r.warning.c_str(), r.error.c_str());
    EXPECT_FALSE(r.eos) << c.element << " " << c.caps;
    EXPECT_NE(r.error, "timed out") << c.element << " " << c.caps;
    EXPECT_FALSE(r.error.empty()) << c.element << " " << c.caps;
    EXPECT_NE(r.warning.find(c.element), std::string::npos) << c.caps << ": " << r.warning;
    EXPECT_NE(r.warning.find(c.says), std::string::npos) << c.element << " " << c.caps << ": " << r.warning;
  }
}

TEST(BadCaps, AudioIsNotVideo) {
  // Caps that do not even share the media type: the link itself fails, and
  // says between which elements.
  for (const char* element : {"ppdodometry", "ppddetect", "ppdtrack", "ppdoverlay"}) {
    EXPECT_FALSE(acceptsCaps(element, "audio/x-raw,format=S16LE,rate=44100,channels=1")) << element;
    GError* err = nullptr;
    GstElement* p = gst_parse_launch((std::string("audiotestsrc num-buffers=2 ! ") + element + " ! fakesink").c_str(),
                                     &err);
    ASSERT_NE(err, nullptr) << element;
    EXPECT_NE(std::string(err->message).find("could not link"), std::string::npos) << err->message;
    g_clear_error(&err);
    if (p) gst_object_unref(p);
    // Audio caps arriving at run time: the element says it is not video.
    const PipelineResult r = negotiateAtRunTime(element, "audio/x-raw,format=S16LE,rate=8000,channels=1,layout=interleaved");
    EXPECT_FALSE(r.eos) << element;
    EXPECT_NE(r.warning.find("not video/x-raw"), std::string::npos) << element << ": " << r.warning;
  }
}

TEST(BadCaps, OddSizesAreTakenAndEveryFrameGetsItsMeta) {
  // 641x359 I420: odd luma, chroma planes of 321x180. Through the whole
  // chain with the overlay drawing boxes to the very edge (ASan checks the
  // planes are not overrun).
  GstElement* p = parseLaunch(
      "ppdsimsrc scenario=pedestrian-crossing seed=4 num-buffers=40 ! videoscale "
      "! video/x-raw,format=I420,width=641,height=359 ! ppdodometry ! ppddetect ! ppdtrack "
      "! ppdevents ! ppdoverlay ! fakesink name=sink");
  ASSERT_NE(p, nullptr);
  AnalysedFrames seen;
  forEachBufferInto(p, "sink", [&seen](GstBuffer* b) { seen.count(b); });
  const PipelineResult r = runToEos(p, 120);
  gst_object_unref(p);
  EXPECT_TRUE(r.eos) << r.error;
  expectAllAnalysed(seen, 40);
}

TEST(BadCaps, OverlayDrawsOnOddSizedYuvToTheEdge) {
  // Boxes past the bottom-right corner of 17x17 and 641x359 I420 and NV12
  // frames: clipped to the frame, the chroma planes' last column written,
  // nothing beyond (ASan).
  for (const char* format : {"I420", "NV12", "YUY2"}) {
    for (const auto& [w, h] : {std::pair{17, 17}, std::pair{641, 359}}) {
      GstHarness* hr = gst_harness_new("ppdoverlay");
      GstVideoInfo info;
      gst_video_info_set_format(&info, gst_video_format_from_string(format), guint(w), guint(h));
      GST_VIDEO_INFO_FPS_N(&info) = 30;
      gst_harness_set_src_caps(hr, gst_video_info_to_caps(&info));
      GstBuffer* b = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&info), nullptr);
      gst_buffer_memset(b, 0, 90, GST_VIDEO_INFO_SIZE(&info));
      PpdTracksMeta* tm = ppd_buffer_add_tracks_meta(b);
      PpdTrack t = confirmedTrack(1, PPD_OBJECT_CLASS_VEHICLE);
      t.x = w - 9;
      t.y = h - 9;
      t.w = 40;
      t.h = 40;
      ppd_tracks_meta_add_track(tm, &t);
      GstBuffer* out = gst_harness_push_and_pull(hr, b);
      ASSERT_NE(out, nullptr) << format << " " << w << "x" << h;
      // Something was drawn in the frame's last row.
      GstVideoFrame f;
      ASSERT_TRUE(gst_video_frame_map(&f, &info, out, GST_MAP_READ));
      const guint8* last = GST_VIDEO_FRAME_COMP_DATA(&f, 0) + (h - 1) * GST_VIDEO_FRAME_COMP_STRIDE(&f, 0);
      int changed = 0;
      for (int x = 0; x < w; x++) changed += last[x * GST_VIDEO_FRAME_COMP_PSTRIDE(&f, 0)] != 90;
      gst_video_frame_unmap(&f);
      EXPECT_GT(changed, 0) << format << " " << w << "x" << h;
      gst_buffer_unref(out);
      gst_harness_teardown(hr);
    }
  }
}

TEST(BadCaps, EightThousandSquareIsRefusedBeforeAnyFrameIsMade) {
  // The chain's first element refuses the size: no 64 MP frame is allocated,
  // and the refusal comes at once, not after a frame's analysis.
  const gint64 t0 = g_get_monotonic_time();
  const PipelineResult r =
      negotiateAtRunTime("ppdodometry ! ppddetect", "video/x-raw,format=I420,width=8000,height=8000,framerate=30/1");
  const double s = double(g_get_monotonic_time() - t0) / G_USEC_PER_SEC;
  EXPECT_FALSE(r.eos);
  EXPECT_NE(r.warning.find("8000"), std::string::npos) << r.warning;
  EXPECT_LT(s, 10.0);
}

// ---------------------------------------------------------------------------
// Calibrations that do not fit.

namespace {

std::string writeText(const char* name, const std::string& text) {
  const std::string p = tempPath(name);
  std::ofstream(p) << text;
  return p;
}

// Plays `desc` until its first error or EOS (at most 30 s); the error's
// message and debug text, "" at EOS. The pipeline is always stopped.
std::string firstError(const std::string& desc, bool* eos = nullptr) {
  GstElement* p = parseLaunch(desc);
  if (!p) return "could not parse";
  GstBus* bus = gst_element_get_bus(p);
  gst_element_set_state(p, GST_STATE_PLAYING);
  GstMessage* m =
      gst_bus_timed_pop_filtered(bus, 30 * GST_SECOND, GstMessageType(GST_MESSAGE_ERROR | GST_MESSAGE_EOS));
  std::string all = m ? "" : "timed out";
  if (eos) *eos = m && GST_MESSAGE_TYPE(m) == GST_MESSAGE_EOS;
  if (m && GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) {
    GError* err = nullptr;
    gchar* dbg = nullptr;
    gst_message_parse_error(m, &err, &dbg);
    all = std::string(err->message) + " " + (dbg ? dbg : "");
    g_clear_error(&err);
    g_free(dbg);
  }
  if (m) gst_message_unref(m);
  gst_object_unref(bus);
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(p);
  return all;
}

std::string opencvCalibration(const char* name, const std::string& matrix, int w, int h) {
  return writeText(name, "%YAML:1.0\n---\nimage_width: " + std::to_string(w) + "\nimage_height: " +
                             std::to_string(h) +
                             "\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ " +
                             matrix + " ]\n");
}

PipelineResult odometryWith(const std::string& properties) {
  GstElement* p = parseLaunch("videotestsrc num-buffers=3 ! video/x-raw,format=GRAY8,width=640,height=360 "
                              "! ppdodometry " +
                              properties + " ! fakesink");
  if (!p) return {};
  PipelineResult r = runToEos(p, 30);
  gst_object_unref(p);
  return r;
}

}  // namespace

TEST(BadCalibration, EachUnusableCalibrationIsAnErrorThatSaysWhy) {
  struct Case {
    std::string file;
    const char* says;
  };
  const Case cases[] = {
      {"/no/such/calib.txt", "cannot read calibration"},
      {writeText("empty.txt", ""), "not a readable calibration"},
      {writeText("kitti-zero.txt", "P0: 0 0 320 0 0 0 180 0 0 0 1 0\n"), "no focal length"},
      {writeText("kitti-negative.txt", "P0: -500 0 320 0 0 -500 180 0 0 0 1 0\n"), "no focal length"},
      {writeText("kitti-nan.txt", "P0: nan 0 320 0 0 nan 180 0 0 0 1 0\n"), "P0"},
      {writeText("kitti-short.txt", "P0: 500 0 320 0\n"), "12 numbers"},
      {opencvCalibration("zero.yaml", "0, 0, 320, 0, 0, 180, 0, 0, 1", 640, 360), "no focal length"},
      {opencvCalibration("nan.yaml", ".nan, 0, 320, 0, .nan, 180, 0, 0, 1", 640, 360), "no focal length"},
      {opencvCalibration("inf.yaml", ".inf, 0, 320, 0, .inf, 180, 0, 0, 1", 640, 360), "not a finite"},
      {opencvCalibration("negative-cx.yaml", "500, 0, -320, 0, 500, 180, 0, 0, 1", 640, 360), "not a finite"},
      // Made at 1280x720: fits 640x360 scaled, not 640x480 frames.
      {opencvCalibration("other-aspect.yaml", "1000, 0, 640, 0, 1000, 360, 0, 0, 1", 1280, 960),
       "another aspect ratio"},
      // The principal point outside the frames.
      {opencvCalibration("outside.yaml", "500, 0, 900, 0, 500, 180, 0, 0, 1", 640, 360), "does not fit"},
  };
  for (const Case& c : cases) {
    const PipelineResult r = odometryWith("calibration=" + c.file);
    EXPECT_FALSE(r.eos) << c.file;
    EXPECT_NE(r.error, "timed out") << c.file;
    // The message says the calibration is the trouble; the details say why.
    EXPECT_NE(r.error.find("alibration"), std::string::npos) << c.file << ": " << r.error;
    const std::string all = firstError("videotestsrc num-buffers=1 ! video/x-raw,format=GRAY8,width=640,height=360 "
                                       "! ppdodometry calibration=" +
                                       c.file + " ! fakesink");
    EXPECT_NE(all.find(c.says), std::string::npos) << c.file << ": " << all;
  }
}

TEST(BadCalibration, TheSameShapeAtAnotherSizeIsScaled) {
  // 1280x720 calibration on 640x360 frames: used, halved, no error.
  const std::string f = opencvCalibration("hd.yaml", "1108.5, 0, 640, 0, 1108.5, 360, 0, 0, 1", 1280, 720);
  const PipelineResult r = odometryWith("calibration=" + f);
  EXPECT_TRUE(r.eos) << r.error;
}

// ---------------------------------------------------------------------------
// Timestamps that go backwards, are missing, or jump far ahead.

namespace {

// A textured GRAY8 frame shifted `dx` pixels: something to measure.
GstBuffer* texturedFrame(int w, int h, int dx, GstClockTime pts) {
  static cv::Mat base;
  if (base.empty()) {
    cv::Mat small(h / 8, (w + 64) / 8, CV_8UC1);
    cv::RNG rng(3);
    rng.fill(small, cv::RNG::UNIFORM, 0, 256);
    cv::resize(small, base, cv::Size(w + 64, h), 0, 0, cv::INTER_LINEAR);
  }
  GstBuffer* b = gst_buffer_new_allocate(nullptr, gsize(w * h), nullptr);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_WRITE);
  for (int y = 0; y < h; y++) std::memcpy(map.data + y * w, base.ptr(y) + (dx % 64), std::size_t(w));
  gst_buffer_unmap(b, &map);
  GST_BUFFER_PTS(b) = pts;
  return b;
}

struct Messages {
  int warnings = 0, errors = 0;
  std::vector<std::string> texts;
};

Messages drain(GstBus* bus) {
  Messages m;
  while (GstMessage* msg = gst_bus_pop(bus)) {
    GError* err = nullptr;
    if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_WARNING) {
      gst_message_parse_warning(msg, &err, nullptr);
      m.warnings++;
    } else if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR) {
      gst_message_parse_error(msg, &err, nullptr);
      m.errors++;
    }
    if (err) m.texts.push_back(err->message);
    g_clear_error(&err);
    gst_message_unref(msg);
  }
  return m;
}

int mentioning(const Messages& m, const char* what) {
  int n = 0;
  for (const std::string& t : m.texts) n += t.find(what) != std::string::npos;
  return n;
}

constexpr GstClockTime kNone = GST_CLOCK_TIME_NONE;

// Backwards twice, missing three times, then an hour's jump, then on.
std::vector<GstClockTime> jumpyTimes() {
  std::vector<GstClockTime> t;
  for (int i = 0; i < 10; i++) t.push_back(i * GST_SECOND / 10);
  t.push_back(5 * GST_SECOND / 10);  // back
  t.push_back(3 * GST_SECOND / 10);  // back again
  for (int i = 11; i < 15; i++) t.push_back(i * GST_SECOND / 10);
  t.push_back(kNone);
  t.push_back(kNone);
  t.push_back(kNone);
  for (int i = 18; i < 22; i++) t.push_back(i * GST_SECOND / 10);
  for (int i = 0; i < 10; i++) t.push_back(3600 * GST_SECOND + i * GST_SECOND / 10);
  return t;
}

}  // namespace

TEST(BadTimestamps, OdometryWarnsOnceForEachKindAndKeepsItsMetasSane) {
  BusHarness harness(gst_harness_new("ppdodometry"), "video/x-raw,format=GRAY8,width=320,height=240,framerate=10/1");
  GstHarness* h = harness.h;
  GstBus* bus = harness.bus;
  const std::vector<GstClockTime> times = jumpyTimes();
  for (std::size_t i = 0; i < times.size(); i++) {
    GstBuffer* out = gst_harness_push_and_pull(h, texturedFrame(320, 240, int(i) * 2, times[i]));
    ASSERT_NE(out, nullptr) << "frame " << i;
    PpdEgoMotionMeta* m = ppd_buffer_get_ego_motion_meta(out);
    ASSERT_NE(m, nullptr) << "frame " << i;
    EXPECT_TRUE(std::isfinite(m->speed) && std::isfinite(m->z) && std::isfinite(m->accel_long)) << "frame " << i;
    EXPECT_LT(std::abs(m->speed), 100.0) << "frame " << i;
    if (i == 23) {
      EXPECT_FALSE(m->valid) << "the frame after an hour's jump is not measured across it";
    }
    gst_buffer_unref(out);
  }
  const Messages m = drain(bus);
  EXPECT_EQ(m.errors, 0);
  EXPECT_EQ(mentioning(m, "backwards"), 1);
  EXPECT_EQ(mentioning(m, "without timestamps"), 1);
}

TEST(BadTimestamps, UntimedFramesInARenderedDriveKeepSpeedsRight) {
  // Every 4th frame of the sudden acceleration loses its timestamp: the
  // untimed frame is one frame after the one before, so the frame after it is
  // measured over one frame's time, not two.
  const std::string gt = tempPath("truth.json");
  GstElement* p = parseLaunch(
      "ppdsimsrc scenario=sudden-acceleration seed=1 num-buffers=300 ground-truth=" + gt + " "
      "! video/x-raw,format=I420,width=640,height=360,framerate=30/1 "
      "! identity name=strip ! ppdodometry fx=554.256 fy=554.256 camera-height=1.4 ! fakesink name=sink");
  ASSERT_NE(p, nullptr);
  GstElement* strip = gst_bin_get_by_name(GST_BIN(p), "strip");
  GstPad* spad = gst_element_get_static_pad(strip, "src");
  gst_pad_add_probe(
      spad, GST_PAD_PROBE_TYPE_BUFFER,
      [](GstPad*, GstPadProbeInfo* info, gpointer) {
        GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
        const long frame = long(std::llround(double(GST_BUFFER_PTS(b)) * 30 / GST_SECOND));
        if (frame % 4 == 3) {
          b = gst_buffer_make_writable(b);
          GST_BUFFER_PTS(b) = GST_BUFFER_DTS(b) = GST_CLOCK_TIME_NONE;
          GST_PAD_PROBE_INFO_DATA(info) = b;
        }
        return GST_PAD_PROBE_OK;
      },
      nullptr, nullptr);
  gst_object_unref(spad);
  gst_object_unref(strip);
  struct Speeds {
    std::vector<double> v;
  } speeds;
  GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "sink");
  GstPad* pad = gst_element_get_static_pad(sink, "sink");
  gst_pad_add_probe(
      pad, GST_PAD_PROBE_TYPE_BUFFER,
      [](GstPad*, GstPadProbeInfo* info, gpointer data) {
        PpdEgoMotionMeta* m = ppd_buffer_get_ego_motion_meta(GST_PAD_PROBE_INFO_BUFFER(info));
        static_cast<Speeds*>(data)->v.push_back(m ? m->speed : -1);
        return GST_PAD_PROBE_OK;
      },
      &speeds, nullptr);
  gst_object_unref(pad);
  gst_object_unref(sink);
  const PipelineResult r = runToEos(p, 240);
  gst_object_unref(p);
  ASSERT_TRUE(r.eos) << r.error;
  EXPECT_NE(r.warning.find("without timestamps"), std::string::npos) << r.warning;
  ASSERT_EQ(speeds.v.size(), 300u);
  // Speeds within 5 % of the truth (RMS) once the car moves faster than
  // 2 m/s, as with every frame timed (test_odometry): the frame after an
  // untimed one is not divided by two frames' time.
  const std::vector<ppd::odo::EgoSample> truth = ppd::odo::readSimulatorTruth(gt);
  ASSERT_GE(truth.size(), 300u);
  int moving = 0;
  double sq = 0, worst = 0;
  for (std::size_t i = 2; i < speeds.v.size(); i++) {
    if (truth[i].speed < 2.0) continue;
    const double rel = (speeds.v[i] - truth[i].speed) / truth[i].speed;
    moving++;
    sq += rel * rel;
    worst = std::max(worst, std::abs(rel));
  }
  const double rms = moving ? std::sqrt(sq / moving) : 1;
  std::printf("moving frames %d: speed error RMS %.2f %%, max %.2f %%\n", moving, 100 * rms, 100 * worst);
  EXPECT_GT(moving, 50);
  EXPECT_LT(rms, 0.05);
  std::remove(gt.c_str());
}

TEST(BadTimestamps, TrackKeepsItsTracksThroughUntimedFramesAndWarnsOnce) {
  BusHarness harness(gst_harness_new_parse("ppdtrack min-hits=2"),
                     "video/x-raw,format=GRAY8,width=320,height=240,framerate=25/1");
  GstHarness* h = harness.h;
  GstBus* bus = harness.bus;
  std::vector<guint64> ids;
  for (int i = 0; i < 60; i++) {
    // From frame 20 on, every 3rd frame has no timestamp.
    const GstClockTime pts = i >= 20 && i % 3 == 0 ? kNone : GstClockTime(100 * GST_SECOND + i * GST_SECOND / 25);
    GstBuffer* b = texturedFrame(320, 240, 0, pts);
    PpdObjectsMeta* om = ppd_buffer_add_objects_meta(b);
    PpdObject o = {};
    o.object_class = PPD_OBJECT_CLASS_VEHICLE;
    o.x = 100 + i;
    o.y = 100;
    o.w = 60;
    o.h = 40;
    o.score = 0.9f;
    ppd_objects_meta_add_object(om, &o);
    GstBuffer* out = gst_harness_push_and_pull(h, b);
    ASSERT_NE(out, nullptr);
    for (const PpdTrack& t : ppd::meta::tracks(ppd_buffer_get_tracks_meta(out)))
      if (t.state == PPD_TRACK_STATE_CONFIRMED && (ids.empty() || ids.back() != t.id)) ids.push_back(t.id);
    gst_buffer_unref(out);
  }
  const Messages m = drain(bus);
  EXPECT_EQ(m.errors, 0);
  EXPECT_EQ(ids.size(), 1u) << "the track started again " << ids.size() - 1 << " time(s)";
  EXPECT_EQ(mentioning(m, "went back"), 0);
  EXPECT_EQ(mentioning(m, "without timestamps"), 1);
}

TEST(BadTimestamps, EventsIntervalsNeverRunBackwards) {
  // A standing car that drives off and stops again, timed with every kind
  // of bad timestamp: every interval reported starts at 0 or later and ends
  // no earlier than it starts; one warning of each kind.
  BusHarness harness(gst_harness_new("ppdevents"), "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
  GstHarness* h = harness.h;
  GstBus* bus = harness.bus;
  std::vector<GstClockTime> times;
  for (int i = 0; i < 300; i++) times.push_back(i * GST_SECOND / 10);
  times[80] = times[40];  // back 4 s, mid-brake
  times[81] = times[10];  // and further, before the drive-off
  times[150] = times[151] = times[152] = kNone;
  for (int i = 200; i < 300; i++) times[std::size_t(i)] += 3600 * GST_SECOND;  // an hour later
  struct Interval {
    std::string type;
    double start, end;
  };
  std::vector<Interval> seen;
  double z = 0;
  for (int i = 0; i < 300; i++) {
    // 0-3 s standing, then 4 m/s² to 16 m/s, a hard stop at 8 s, standing.
    const double t = i / 10.0;
    const double v = t < 3 ? 0 : t < 7 ? std::min(16.0, 4 * (t - 3)) : t < 9 ? std::max(0.0, 16 - 8 * (t - 7)) : 0;
    z += v / 10;
    GstBuffer* b = gst_buffer_new_allocate(nullptr, 256, nullptr);
    GST_BUFFER_PTS(b) = times[std::size_t(i)];
    PpdEgoMotionMeta* e = ppd_buffer_add_ego_motion_meta(b);
    e->valid = TRUE;
    e->z = z;
    e->speed = v;
    e->accel_long = t < 3 ? 0 : t < 7 ? (v < 16 ? 4 : 0) : t < 9 ? (v > 0 ? -8 : 0) : 0;
    ppd_buffer_add_tracks_meta(b);
    GstBuffer* out = gst_harness_push_and_pull(h, b);
    ASSERT_NE(out, nullptr);
    for (const PpdEvent& ev : ppd::meta::events(ppd::meta::get<PpdEventMeta>(out)))
      seen.push_back({ppd_event_get_event_type_name(&ev), ev.start_running_time / 1e9, ev.end_running_time / 1e9});
    gst_buffer_unref(out);
  }
  gst_harness_push_event(h, gst_event_new_eos());
  Messages m = drain(bus);
  EXPECT_EQ(m.errors, 0);
  EXPECT_EQ(mentioning(m, "backwards"), 1);
  EXPECT_EQ(mentioning(m, "without timestamps"), 1);
  std::printf("%zu event(s) on buffers\n", seen.size());
  EXPECT_FALSE(seen.empty()) << "the drive-off or the stop should be found despite the bad times";
  for (const Interval& i : seen) {
    std::printf("  %s %.2f to %.2f s\n", i.type.c_str(), i.start, i.end);
    EXPECT_GE(i.start, 0.0);
    EXPECT_GE(i.end, i.start);
  }
}

// ---------------------------------------------------------------------------
// Model files cut short.

TEST(BadModels, TruncatedDetectorAndEventModelsAreErrorsAtStart) {
  auto truncated = [](const std::string& from, const char* name, double keep) {
    std::ifstream in(from, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    EXPECT_GT(bytes.size(), 1000u) << from;
    const std::string p = tempPath(name);
    std::ofstream(p, std::ios::binary) << bytes.substr(0, std::size_t(bytes.size() * keep));
    return p;
  };
  const std::string hog = truncated(sourceRoot() + "/models/vehicle-hog-svm.yaml", "hog.yaml", 0.5);
  expectPipelineError("videotestsrc num-buffers=3 ! ppddetect vehicle-model=" + hog + " ! fakesink",
                      "Cannot load the detector");
  const std::string events = truncated(sourceRoot() + "/models/events-default.json", "events.json", 0.6);
  expectPipelineError("fakesrc num-buffers=1 ! ppdevents model=" + events + " ! fakesink",
                      "Cannot load the events model");
  // The ONNX model is in the shared data only: without it the checks above
  // have run and the test stops here as skipped (a failure above still fails it).
  const std::string onnx_src = sharedData() + "/models/yolox-nano/yolox_nano.onnx";
  if (!fs::exists(onnx_src))
    GTEST_SKIP() << "no models under PPD_SHARED_DATA=" << sharedData()
                 << " (../shared/data beside the checkout): the truncated ONNX model is not tried";
  const std::string onnx = truncated(onnx_src, "yolox.onnx", 0.5);
  expectPipelineError("videotestsrc num-buffers=3 ! ppddetect detector=dnn model=" + onnx + " ! fakesink",
                      "Cannot load the detector");
}

// ---------------------------------------------------------------------------
// Scenarios with values of the wrong type or out of range, through ppdsimsrc.

TEST(BadScenarios, WrongTypesAndOutOfRangeValuesAreElementErrorsThatNameTheField) {
  struct Case {
    const char* json;
    const char* says;
  };
  const Case cases[] = {
      {R"({"version": 1, "duration": "ten"})", "duration"},
      {R"({"version": 1, "duration": 10, "ego": {"speed": -5}})", "speed"},
      {R"({"version": 1, "duration": 10, "ego": {"speed": "fast"}})", "speed"},
      {R"({"version": 1, "duration": 1e12})", "duration"},
      {R"({"version": 1, "duration": 10, "road": {"lanes": 100000000}})", "lanes"},
      {R"({"version": 1, "duration": 10, "actors": {"kind": "car"}})", "actors"},
      {R"({"version": 1, "duration": 10, "actors": [{"kind": "car", "speed": [20, 1e300]}]})", "speed"},
      {R"({"version": 1, "duration": 10)", ""},
  };
  for (const Case& c : cases) {
    const std::string file = writeText("bad-scenario.json", c.json);
    bool eos = false;
    const std::string all =
        firstError("ppdsimsrc scenario=" + file + " num-buffers=2 ! video/x-raw,width=64,height=36 ! fakesink", &eos);
    EXPECT_FALSE(eos) << c.json << " was accepted";
    EXPECT_NE(all.find("Cannot use scenario"), std::string::npos) << c.json << ": " << all;
    EXPECT_NE(all.find(c.says), std::string::npos) << c.json << ": " << all;
  }
}
