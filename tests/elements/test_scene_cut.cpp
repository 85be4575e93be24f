// A scene cut through the chain: two real dashcam clips spliced together
// (decoded here, pushed through appsrc as one stream with no time between)
// into ppdodometry ! ppddetect ! ppdtrack ! ppdevents ! ppddiarysink. The
// diary holds one gap, "scene cut", at the join; no event and no track spans
// it; ppdodometry posts it and measures motion again after it.
#include "pipeline.hpp"
#include "test_paths.hpp"

#include "ppd/diary/diary.hpp"

#include <ppd/ppdmeta.h>
#include <ppd/ppdmeta.hpp>

#include <gst/app/gstappsrc.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace diary = ppd::diary;
using namespace ppd::test;

namespace {

constexpr int kW = 640, kH = 360;  // what the test pushes: the detector's cost stays small
constexpr GstClockTime kStep = GST_SECOND / 25;

std::string clip(const char* name) { return sharedData() + "/dashcam/" + name + ".mp4"; }

// Every frame of a clip, grey, at kW x kH.
std::vector<cv::Mat> decode(const std::string& path) {
  std::vector<cv::Mat> out;
  cv::VideoCapture cap(path);
  cv::Mat bgr, grey, small;
  while (cap.read(bgr)) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    cv::resize(grey, small, cv::Size(kW, kH), 0, 0, cv::INTER_AREA);
    out.push_back(small.clone());
  }
  return out;
}

struct Seen {
  std::vector<GstClockTime> pts;
  std::vector<bool> valid;  // ego motion measured
  std::vector<std::vector<guint64>> tracks;  // ppdtrack's track ids on each frame
  std::vector<GstStructure*> gaps;  // ppd-gap messages from ppdodometry
  ~Seen() {
    for (GstStructure* s : gaps) gst_structure_free(s);
  }
};

struct Played {
  PipelineResult result;
  Seen seen;
};

// Pushes `frames` at 25 fps from 0 through the chain into `db`.
void play(const std::vector<cv::Mat>& frames, const std::string& db, bool detect_cuts, Played& run) {
  GstElement* p = parseLaunch(
      "appsrc name=src format=time caps=video/x-raw,format=GRAY8,width=" + std::to_string(kW) +
      ",height=" + std::to_string(kH) +
      ",framerate=25/1 ! ppdodometry name=odo detect-cuts=" + (detect_cuts ? "true" : "false") +
      " ! ppddetect ! ppdtrack ! ppdevents ! ppddiarysink name=diary location=" + db);
  ASSERT_NE(p, nullptr);
  // What ppdodometry measured, at the diary's door.
  forEachBufferInto(p, "diary", [&seen = run.seen](GstBuffer* b) {
    const PpdEgoMotionMeta* m = ppd_buffer_get_ego_motion_meta(b);
    seen.pts.push_back(GST_BUFFER_PTS(b));
    seen.valid.push_back(m && m->valid);
    seen.tracks.emplace_back();
    for (const PpdTrack& t : ppd::meta::tracks(ppd_buffer_get_tracks_meta(b))) seen.tracks.back().push_back(t.id);
  });
  // ppdodometry's element messages, synchronously (runToEos pops only errors,
  // warnings and EOS).
  GstBus* bus = gst_element_get_bus(p);
  gst_bus_set_sync_handler(
      bus,
      [](GstBus*, GstMessage* m, gpointer data) {
        const GstStructure* s = gst_message_get_structure(m);
        if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT && s && gst_structure_has_name(s, "ppd-gap") &&
            GST_MESSAGE_SRC(m) && g_str_equal(GST_OBJECT_NAME(GST_MESSAGE_SRC(m)), "odo"))
          static_cast<Seen*>(data)->gaps.push_back(gst_structure_copy(s));
        return GST_BUS_PASS;
      },
      &run.seen, nullptr);
  gst_object_unref(bus);

  GstElement* src = gst_bin_get_by_name(GST_BIN(p), "src");
  g_object_set(src, "block", TRUE, "max-bytes", guint64(8) * kW * kH, NULL);
  ASSERT_NE(gst_element_set_state(p, GST_STATE_PAUSED), GST_STATE_CHANGE_FAILURE);
  // appsrc blocks when full: push from another thread while the pipeline runs.
  struct Feed {
    GstElement* src;
    const std::vector<cv::Mat>* frames;
  } feed{src, &frames};
  GThread* pusher = g_thread_new(
      "push",
      [](gpointer data) -> gpointer {
        auto* f = static_cast<Feed*>(data);
        for (std::size_t i = 0; i < f->frames->size(); i++) {
          const cv::Mat& m = (*f->frames)[i];
          GstBuffer* b = gst_buffer_new_memdup(m.data, m.total());
          GST_BUFFER_PTS(b) = i * kStep;
          GST_BUFFER_DURATION(b) = kStep;
          if (gst_app_src_push_buffer(GST_APP_SRC(f->src), b) != GST_FLOW_OK) break;
        }
        gst_app_src_end_of_stream(GST_APP_SRC(f->src));
        return nullptr;
      },
      &feed);
  run.result = runToEos(p, 120);
  g_thread_join(pusher);
  gst_object_unref(src);
  gst_object_unref(p);
}

bool haveClips() {
  return std::filesystem::exists(clip("test_video")) && std::filesystem::exists(clip("udacity-project-cut"));
}

}  // namespace

TEST(PpdOdometrySceneCut, SplicedClipsGiveOneGapAtTheJoinAndNothingAcrossIt) {
  if (!haveClips())
    GTEST_SKIP() << "the dashcam clips are not under PPD_SHARED_DATA=" << sharedData()
                 << " (../shared/data beside the checkout)";
  // 38 frames of two cars ahead-right, then 76 of another freeway.
  std::vector<cv::Mat> frames = decode(clip("test_video"));
  const std::size_t join = frames.size();
  ASSERT_GT(join, 30u);
  for (cv::Mat& f : decode(clip("udacity-project-cut"))) frames.push_back(f);
  ASSERT_GT(frames.size(), join + 60);
  const GstClockTime lost = (join - 1) * kStep, resumed = join * kStep;

  const std::string db = tempPath("cut.db");
  Played run;
  play(frames, db, true, run);
  ASSERT_TRUE(run.result.eos) << run.result.error;
  ASSERT_EQ(run.seen.pts.size(), frames.size());

  // ppdodometry's message: the frames on each side of the join.
  ASSERT_EQ(run.seen.gaps.size(), 1u);
  guint64 v = 0;
  EXPECT_TRUE(gst_structure_get_uint64(run.seen.gaps[0], "lost", &v));
  EXPECT_EQ(v, lost);
  EXPECT_TRUE(gst_structure_get_uint64(run.seen.gaps[0], "resumed", &v));
  EXPECT_EQ(v, resumed);
  EXPECT_STREQ(gst_structure_get_string(run.seen.gaps[0], "reason"), "scene cut");
  // Motion is measured again from the frame after the cut: nothing to
  // compare that frame with.
  EXPECT_FALSE(run.seen.valid[join]);

  diary::Diary d(db, diary::Diary::Mode::ReadOnly);
  const std::vector<diary::Gap> gaps = d.gaps();
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_EQ(gaps[0].start_running_ns, gint64(lost));
  EXPECT_EQ(gaps[0].end_running_ns, gint64(resumed));
  EXPECT_EQ(gaps[0].reason, "scene cut");
  for (const diary::Event& e : d.events())
    EXPECT_FALSE(e.start_running_ns < gint64(resumed) && e.end_running_ns > gint64(lost))
        << e.type << " " << e.event_id << " from " << e.start_running_ns / 1e9 << " s to "
        << e.end_running_ns / 1e9 << " s spans the cut at " << resumed / 1e9 << " s";
  // The diary keeps only the tracks events name: none may go on across
  // the cut.
  ASSERT_EQ(d.drives().size(), 1u);
  for (const diary::Track& t : d.tracks(d.drives()[0].id))
    EXPECT_FALSE(t.first_seen_ns <= gint64(lost) && t.last_seen_ns >= gint64(resumed))
        << "track " << t.track_id << " from " << t.first_seen_ns / 1e9 << " s to " << t.last_seen_ns / 1e9
        << " s goes on across the cut";
  // ppdtrack's own tracks, frame by frame: both clips have cars in view, so
  // there are tracks on each side (the check has something to check), and
  // no id is on both. (Counting the diary's tracks needed an event on each
  // side, and test_video's two cars ahead make none.)
  std::set<guint64> before, after;
  for (std::size_t i = 0; i < run.seen.tracks.size(); i++)
    for (guint64 id : run.seen.tracks[i]) (i < join ? before : after).insert(id);
  EXPECT_FALSE(before.empty());
  EXPECT_FALSE(after.empty());
  for (guint64 id : before) EXPECT_EQ(after.count(id), 0u) << "track " << id << " is on both sides of the cut";
  std::printf("spliced clip: %zu frames, cut after frame %zu; %zu events, track ids %zu before and %zu after\n",
              frames.size(), join - 1, d.events().size(), before.size(), after.size());
}

TEST(PpdOdometrySceneCut, OffMeansNoGap) {
  if (!haveClips()) GTEST_SKIP() << "the dashcam clips are not under PPD_SHARED_DATA=" << sharedData();
  std::vector<cv::Mat> frames = decode(clip("test_video"));
  const std::size_t join = frames.size();
  for (cv::Mat& f : decode(clip("udacity-project-cut"))) frames.push_back(f);
  frames.resize(join + 20);
  const std::string db = tempPath("nocut.db");
  Played run;
  play(frames, db, false, run);
  ASSERT_TRUE(run.result.eos) << run.result.error;
  EXPECT_TRUE(run.seen.gaps.empty());
  EXPECT_TRUE(diary::Diary(db, diary::Diary::Mode::ReadOnly).gaps().empty());
}

TEST(PpdOdometrySceneCut, PropertyDefaultsOn) {
  GstElement* e = gst_element_factory_make("ppdodometry", nullptr);
  ASSERT_NE(e, nullptr);
  gboolean on = FALSE;
  g_object_get(e, "detect-cuts", &on, NULL);
  EXPECT_TRUE(on);
  gst_object_unref(e);
}
