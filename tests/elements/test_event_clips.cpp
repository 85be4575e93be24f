// ppdeventclips: one WebM clip per event (or group of overlapping events),
// checked by decoding it: every frame of the source carries its own index as
// a pattern of light and dark blocks, so the decoded clip says exactly which
// frames it holds.
#include "pipeline.hpp"

#include <ppd/ppdmeta.h>

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/video/video.h>

#include <glib/gstdio.h>

#include <cstring>
#include <map>
#include <string>
#include <vector>

using namespace ppd::test;

namespace {

constexpr int kWidth = 160, kHeight = 120, kFps = 30;
constexpr int kCols = 4, kRows = 4;  // 16 bits of frame index
constexpr int kBlockW = kWidth / kCols, kBlockH = kHeight / kRows;

GstClockTime frameTime(int i) { return gst_util_uint64_scale(guint64(i), GST_SECOND, kFps); }
int frameAt(double seconds) { return int(seconds * kFps + 0.5); }

// An I420 frame showing `index` in binary, one block per bit.
GstBuffer* indexFrame(int index) {
  const gsize luma = gsize(kWidth) * kHeight;
  GstBuffer* b = gst_buffer_new_allocate(nullptr, luma * 3 / 2, nullptr);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_WRITE);
  for (int y = 0; y < kHeight; y++)
    for (int x = 0; x < kWidth; x++) {
      const int bit = (y / kBlockH) * kCols + x / kBlockW;
      map.data[y * kWidth + x] = (index >> bit) & 1 ? 220 : 30;
    }
  std::memset(map.data + luma, 128, luma / 2);
  gst_buffer_unmap(b, &map);
  GST_BUFFER_PTS(b) = frameTime(index);
  GST_BUFFER_DURATION(b) = frameTime(index + 1) - frameTime(index);
  return b;
}

int readIndex(const guint8* gray, int stride) {
  int index = 0;
  for (int bit = 0; bit < kCols * kRows; bit++) {
    const int cx = (bit % kCols) * kBlockW + kBlockW / 2, cy = (bit / kCols) * kBlockH + kBlockH / 2;
    int sum = 0;
    for (int dy = -4; dy < 4; dy++)
      for (int dx = -4; dx < 4; dx++) sum += gray[(cy + dy) * stride + cx + dx];
    if (sum / 64 > 125) index |= 1 << bit;
  }
  return index;
}

struct Event {
  guint64 id;
  double start, end;     // s
  double reported_at;    // s: the frame that carries it, as ppdevents would
  bool complete = true;
};

struct Clip {
  std::string path;
  std::vector<guint64> ids;
  GstClockTime start = 0, end = 0, stream_start = 0, stream_end = 0, duration = 0;
  bool pre_short = false, post_short = false, replaces = false;
};

struct Recording {
  std::vector<Clip> clips;
  std::vector<std::string> warnings;
  bool eos = false;
  GstStructure* stats = nullptr;
  ~Recording() {
    if (stats) gst_structure_free(stats);
  }
};

Clip parseClip(const GstStructure* s) {
  Clip c;
  c.path = gst_structure_get_string(s, "path");
  gst_structure_get_uint64(s, "start", &c.start);
  gst_structure_get_uint64(s, "end", &c.end);
  gst_structure_get_uint64(s, "stream-start", &c.stream_start);
  gst_structure_get_uint64(s, "stream-end", &c.stream_end);
  gst_structure_get_uint64(s, "duration", &c.duration);
  gboolean b = FALSE;
  gst_structure_get_boolean(s, "pre-roll-short", &b);
  c.pre_short = b;
  gst_structure_get_boolean(s, "post-roll-short", &b);
  c.post_short = b;
  gst_structure_get_boolean(s, "replaces", &b);
  c.replaces = b;
  const GValue* ids = gst_structure_get_value(s, "event-ids");
  for (guint i = 0; ids && i < gst_value_array_get_size(ids); i++)
    c.ids.push_back(g_value_get_uint64(gst_value_array_get_value(ids, i)));
  return c;
}

// Pops messages until EOS or error: the clips and warnings posted.
void collect(GstElement* pipeline, Recording& run, double timeout_s = 60) {
  GstBus* bus = gst_element_get_bus(pipeline);
  const GstClockTime deadline = gst_util_get_timestamp() + GstClockTime(timeout_s * GST_SECOND);
  while (!run.eos && gst_util_get_timestamp() < deadline) {
    GstMessage* m = gst_bus_timed_pop(bus, 100 * GST_MSECOND);
    if (!m) continue;
    if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_EOS) run.eos = true;
    if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_WARNING || GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) {
      GError* err = nullptr;
      if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_WARNING)
        gst_message_parse_warning(m, &err, nullptr);
      else
        gst_message_parse_error(m, &err, nullptr);
      run.warnings.push_back(err->message);
      g_clear_error(&err);
      if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) {
        gst_message_unref(m);
        break;
      }
    }
    const GstStructure* s = gst_message_get_structure(m);
    if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT && gst_structure_has_name(s, "ppd-clip"))
      run.clips.push_back(parseClip(s));
    gst_message_unref(m);
  }
  gst_object_unref(bus);
}

// appsrc ! ppdeventclips: `seconds` of indexed frames, each event's meta on
// the frame at its reported_at, then EOS.
void record(double seconds, const std::vector<Event>& events, const std::string& folder, Recording& run,
            const std::string& options = "") {
  GstElement* p = parseLaunch(
      "appsrc name=src format=time block=true max-bytes=2000000 caps=video/x-raw,format=I420,width=" +
      std::to_string(kWidth) + ",height=" + std::to_string(kHeight) + ",framerate=" + std::to_string(kFps) +
      "/1 ! ppdeventclips name=clips file-prefix=t- folder=\"" + folder + "\" " + options);
  ASSERT_NE(p, nullptr);
  GstElement* src = gst_bin_get_by_name(GST_BIN(p), "src");
  ASSERT_NE(gst_element_set_state(p, GST_STATE_PLAYING), GST_STATE_CHANGE_FAILURE);
  const int n = frameAt(seconds);
  for (int i = 0; i < n; i++) {
    GstBuffer* b = indexFrame(i);
    PpdEventMeta* meta = nullptr;
    for (const Event& e : events) {
      if (frameAt(e.reported_at) != i) continue;
      if (!meta) meta = ppd_buffer_add_event_meta(b);
      PpdEvent ev;
      ppd_event_init(&ev);
      ev.id = e.id;
      ppd_event_set_event_type_name(&ev, "test-event");
      ev.complete = e.complete;
      ev.start_running_time = GstClockTime(e.start * GST_SECOND);
      ev.end_running_time = GstClockTime(e.end * GST_SECOND);
      ev.start_stream_time = ev.start_running_time;
      ev.end_stream_time = ev.end_running_time;
      ppd_event_meta_add_event(meta, &ev);
    }
    ASSERT_EQ(gst_app_src_push_buffer(GST_APP_SRC(src), b), GST_FLOW_OK);
  }
  gst_app_src_end_of_stream(GST_APP_SRC(src));
  collect(p, run);
  GstElement* clips = gst_bin_get_by_name(GST_BIN(p), "clips");
  g_object_get(clips, "stats", &run.stats, nullptr);
  gst_object_unref(clips);
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(src);
  gst_object_unref(p);
}

struct Decoded {
  std::vector<int> indices;
  std::vector<GstClockTime> pts;
  std::vector<GstClockTime> keyframes;  // pts of the clip's keyframes
  bool eos = false;
};

// Decodes a clip file as a player would, and reads each frame's index.
Decoded decode(const std::string& path) {
  Decoded d;
  gchar* escaped = g_strescape(path.c_str(), nullptr);
  GstElement* p = parseLaunch(std::string("filesrc location=\"") + escaped +
                              "\" ! matroskademux name=demux ! vp8dec ! videoconvert ! "
                              "video/x-raw,format=GRAY8 ! appsink name=out sync=false");
  g_free(escaped);
  if (!p) return d;
  GstElement* demux = gst_bin_get_by_name(GST_BIN(p), "demux");
  // The demuxer's pad appears once the file is parsed: watch its buffers for keyframes.
  g_signal_connect(demux, "pad-added", G_CALLBACK(+[](GstElement*, GstPad* pad, gpointer data) {
                     gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER,
                                       [](GstPad*, GstPadProbeInfo* info, gpointer data) {
                                         GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
                                         if (!GST_BUFFER_FLAG_IS_SET(b, GST_BUFFER_FLAG_DELTA_UNIT))
                                           static_cast<Decoded*>(data)->keyframes.push_back(GST_BUFFER_PTS(b));
                                         return GST_PAD_PROBE_OK;
                                       },
                                       data, nullptr);
                   }),
                   &d);
  GstElement* out = gst_bin_get_by_name(GST_BIN(p), "out");
  gst_element_set_state(p, GST_STATE_PLAYING);
  while (GstSample* s = gst_app_sink_try_pull_sample(GST_APP_SINK(out), 10 * GST_SECOND)) {
    GstBuffer* b = gst_sample_get_buffer(s);
    GstVideoInfo info;
    gst_video_info_from_caps(&info, gst_sample_get_caps(s));
    GstMapInfo map;
    gst_buffer_map(b, &map, GST_MAP_READ);
    d.indices.push_back(readIndex(map.data, GST_VIDEO_INFO_PLANE_STRIDE(&info, 0)));
    d.pts.push_back(GST_BUFFER_PTS(b));
    gst_buffer_unmap(b, &map);
    gst_sample_unref(s);
  }
  d.eos = gst_app_sink_is_eos(GST_APP_SINK(out));
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(out);
  gst_object_unref(demux);
  gst_object_unref(p);
  return d;
}

// Just before EOS reaches `clips`, announces an event as ppdevents does at
// EOS: a custom downstream event, the ppd-event structure of the metadata
// library (with its type, which the library's parser asks for).
void announceBeforeEos(GstElement* clips, guint64 id, GstClockTime start, GstClockTime end) {
  GstPad* sink = gst_element_get_static_pad(clips, "sink");
  PpdEvent e;
  ppd_event_init(&e);
  e.id = id;
  ppd_event_set_event_type_name(&e, "overtake");
  e.complete = TRUE;
  e.start_running_time = start;
  e.end_running_time = end;
  GstStructure* fields = ppd_event_to_structure(&e);
  gst_pad_add_probe(
      sink, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM,
      [](GstPad* pad, GstPadProbeInfo* info, gpointer data) {
        if (GST_EVENT_TYPE(GST_PAD_PROBE_INFO_EVENT(info)) == GST_EVENT_EOS)
          gst_pad_send_event(pad, gst_event_new_custom(GST_EVENT_CUSTOM_DOWNSTREAM,
                                                       gst_structure_copy(static_cast<GstStructure*>(data))));
        return GST_PAD_PROBE_OK;
      },
      fields, reinterpret_cast<GDestroyNotify>(gst_structure_free));
  gst_object_unref(sink);
}

// Plays `p` (its ppdeventclips named "clips") to its end into `run`, with
// event `id` announced before EOS.
void playAnnouncing(GstElement* p, guint64 id, GstClockTime start, GstClockTime end, Recording& run) {
  GstElement* clips = gst_bin_get_by_name(GST_BIN(p), "clips");
  announceBeforeEos(clips, id, start, end);
  gst_element_set_state(p, GST_STATE_PLAYING);
  collect(p, run);
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(clips);
}

// Width and height of a clip's decoded frames.
std::pair<int, int> clipSize(const std::string& path) {
  gchar* escaped = g_strescape(path.c_str(), nullptr);
  GstElement* p = parseLaunch(std::string("filesrc location=\"") + escaped +
                              "\" ! matroskademux ! vp8dec ! appsink name=out sync=false");
  g_free(escaped);
  GstElement* out = gst_bin_get_by_name(GST_BIN(p), "out");
  gst_element_set_state(p, GST_STATE_PLAYING);
  std::pair<int, int> size{0, 0};
  if (GstSample* s = gst_app_sink_try_pull_sample(GST_APP_SINK(out), 10 * GST_SECOND)) {
    const GstStructure* st = gst_caps_get_structure(gst_sample_get_caps(s), 0);
    gst_structure_get_int(st, "width", &size.first);
    gst_structure_get_int(st, "height", &size.second);
    gst_sample_unref(s);
  }
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(out);
  gst_object_unref(p);
  return size;
}

// The decoded frames are one unbroken run of source frames.
void expectUnbroken(const Decoded& d) {
  ASSERT_FALSE(d.indices.empty());
  for (size_t i = 1; i < d.indices.size(); i++)
    ASSERT_EQ(d.indices[i], d.indices[i - 1] + 1) << "frame " << i << " of the clip";
}

// The clip at `path` plays one unbroken run of source frames, from
// `first` or a keyframe before it to `last`.
void expectClipFrames(const std::string& path, int first, int last) {
  const Decoded d = decode(path);
  expectUnbroken(d);
  if (d.indices.empty()) return;
  EXPECT_LE(d.indices.front(), first) << path;
  EXPECT_EQ(d.indices.back(), last) << path;
}

double decodedSeconds(const Decoded& d) {
  return double(d.pts.back() - d.pts.front() + frameTime(1)) / GST_SECOND;
}

}  // namespace

// The acceptance case: an event at 10-12 s of a 30 s stream gives
// one clip from 5 s (or the keyframe just before) to 17 s, and the decoded
// clip holds every frame in between.
TEST(PpdEventClips, ClipCoversEventWithPreAndPostRoll) {
  const std::string folder = tempFolder("ppd-clips");
  Recording run;
  record(30, {{7, 10, 12, 13.5}}, folder, run);
  EXPECT_TRUE(run.eos);
  EXPECT_TRUE(run.warnings.empty()) << run.warnings.front();
  ASSERT_EQ(run.clips.size(), 1u);
  const Clip& c = run.clips[0];
  EXPECT_EQ(c.ids, std::vector<guint64>{7});
  EXPECT_EQ(c.path, folder + "/t-event-7.webm");
  EXPECT_FALSE(c.pre_short);
  EXPECT_FALSE(c.post_short);
  // The pre-roll is never cut short; it may grow by up to one keyframe interval.
  EXPECT_LE(c.stream_start, 5 * GST_SECOND);
  EXPECT_GE(c.stream_start + GST_SECOND, 5 * GST_SECOND + frameTime(1));
  EXPECT_GE(c.stream_end, 17 * GST_SECOND);
  EXPECT_LE(c.stream_end, 17 * GST_SECOND + 2 * frameTime(1));

  const Decoded d = decode(c.path);
  EXPECT_TRUE(d.eos);
  expectUnbroken(d);
  EXPECT_LE(d.indices.front(), frameAt(5));
  EXPECT_GT(d.indices.front(), frameAt(5) - kFps);
  EXPECT_EQ(d.indices.back(), frameAt(17));
  EXPECT_EQ(d.pts.front(), 0u) << "a clip starts at 0, as players expect";
  EXPECT_GE(decodedSeconds(d), 12.0);
  EXPECT_NEAR(double(c.duration) / GST_SECOND, double(d.indices.size()) / kFps, 1e-3);
}

TEST(PpdEventClips, KeyframesComeEveryIntervalOfRunningTime) {
  const std::string folder = tempFolder("ppd-clips");
  Recording run;
  record(20, {{1, 8, 9, 10}}, folder, run, "keyframe-interval=0.5");
  ASSERT_EQ(run.clips.size(), 1u);
  const Decoded d = decode(run.clips[0].path);
  ASSERT_GE(d.keyframes.size(), 20u);
  EXPECT_EQ(d.keyframes.front(), 0u) << "the clip starts at a keyframe";
  for (size_t i = 1; i < d.keyframes.size(); i++)
    EXPECT_LE(d.keyframes[i] - d.keyframes[i - 1], GST_SECOND / 2 + frameTime(1));
  // A pre-roll from a half-second keyframe grid starts within half a second of 3 s.
  EXPECT_LE(run.clips[0].stream_start, 3 * GST_SECOND);
  EXPECT_GT(run.clips[0].stream_start, 3 * GST_SECOND - GST_SECOND / 2);
}

TEST(PpdEventClips, OverlappingEventsShareOneClip) {
  const std::string folder = tempFolder("ppd-clips");
  Recording run;
  // 1 and 2 are 3 s apart (< pre + post roll): one clip [3, 18]; 2 is
  // reported while 1's clip is still being written. 3 is far: its own.
  record(40, {{1, 8, 9, 10}, {2, 12, 13, 13.5}, {3, 30, 31, 32}}, folder, run);
  EXPECT_TRUE(run.eos);
  ASSERT_EQ(run.clips.size(), 2u);
  EXPECT_EQ(run.clips[0].ids, (std::vector<guint64>{1, 2}));
  EXPECT_EQ(run.clips[1].ids, std::vector<guint64>{3});
  expectClipFrames(run.clips[0].path, frameAt(3), frameAt(18));
  expectClipFrames(run.clips[1].path, frameAt(25), frameAt(36));
}

// A long event that began during an earlier clip but is reported after that
// clip was finished rewrites it with both events, at the same path.
TEST(PpdEventClips, ALateOverlappingEventRewritesTheClip) {
  const std::string folder = tempFolder("ppd-clips");
  Recording run;
  record(40, {{1, 8, 9, 10}, {2, 13, 20, 21}}, folder, run);
  EXPECT_TRUE(run.eos);
  ASSERT_EQ(run.clips.size(), 2u);
  EXPECT_EQ(run.clips[0].ids, std::vector<guint64>{1});
  EXPECT_FALSE(run.clips[0].replaces);
  EXPECT_EQ(run.clips[1].path, run.clips[0].path);
  EXPECT_TRUE(run.clips[1].replaces);
  EXPECT_EQ(run.clips[1].ids, (std::vector<guint64>{1, 2}));
  expectClipFrames(run.clips[1].path, frameAt(3), frameAt(25));
  // Only whole clips in the folder: the .part files were renamed.
  GDir* dir = g_dir_open(folder.c_str(), 0, nullptr);
  std::vector<std::string> names;
  while (const gchar* n = g_dir_read_name(dir)) names.push_back(n);
  g_dir_close(dir);
  EXPECT_EQ(names, std::vector<std::string>{"t-event-1.webm"});
}

// An event reported a second time (not complete the first) keeps its clip
// and lengthens it.
TEST(PpdEventClips, AnUpdatedEventLengthensItsClip) {
  const std::string folder = tempFolder("ppd-clips");
  Recording run;
  Event first{4, 10, 11, 11.5};
  first.complete = false;
  record(30, {first, {4, 10, 16, 17}}, folder, run);
  ASSERT_EQ(run.clips.size(), 1u);
  EXPECT_EQ(run.clips[0].ids, std::vector<guint64>{4});
  expectClipFrames(run.clips[0].path, frameAt(5), frameAt(21));
}

TEST(PpdEventClips, PreRollIsTruncatedToTheStreamStart) {
  const std::string folder = tempFolder("ppd-clips");
  Recording run;
  record(20, {{1, 2, 3, 4}}, folder, run);
  ASSERT_EQ(run.clips.size(), 1u);
  const Clip& c = run.clips[0];
  EXPECT_TRUE(c.pre_short);
  EXPECT_FALSE(c.post_short);
  EXPECT_EQ(c.stream_start, 0u);
  const Decoded d = decode(c.path);
  expectUnbroken(d);
  EXPECT_EQ(d.indices.front(), 0);
  EXPECT_EQ(d.indices.back(), frameAt(8));
}

TEST(PpdEventClips, EosBeforeThePostRollFinishesAPlayableClip) {
  const std::string folder = tempFolder("ppd-clips");
  Recording run;
  record(15, {{1, 12, 13, 14}}, folder, run);
  EXPECT_TRUE(run.eos);
  ASSERT_EQ(run.clips.size(), 1u);
  const Clip& c = run.clips[0];
  EXPECT_TRUE(c.post_short);
  EXPECT_FALSE(c.pre_short);
  const Decoded d = decode(c.path);
  EXPECT_TRUE(d.eos);
  expectUnbroken(d);
  EXPECT_LE(d.indices.front(), frameAt(7));
  EXPECT_EQ(d.indices.back(), frameAt(15) - 1);
}

// Every event reported on the last buffer (as ppdevents does at EOS through
// a custom event) still gets its clip.
TEST(PpdEventClips, TakesEventsAnnouncedByCustomEvents) {
  const std::string folder = tempFolder("ppd-clips");
  GstElement* p = parseLaunch("videotestsrc num-buffers=300 pattern=ball ! video/x-raw,width=320,height=240,"
                              "framerate=30/1 ! tee name=t t. ! queue ! fakesink t. ! queue ! "
                              "ppdeventclips name=clips file-prefix=v- folder=\"" + folder + "\"");
  ASSERT_NE(p, nullptr);
  Recording run;
  playAnnouncing(p, 9, 8 * GST_SECOND, 9 * GST_SECOND, run);
  gst_object_unref(p);
  EXPECT_TRUE(run.eos);
  ASSERT_EQ(run.clips.size(), 1u);
  EXPECT_EQ(run.clips[0].ids, std::vector<guint64>{9});
  EXPECT_TRUE(run.clips[0].post_short);
  EXPECT_LE(run.clips[0].stream_start, 3 * GST_SECOND);
  EXPECT_EQ(run.clips[0].stream_end, 10 * GST_SECOND);
  const Decoded d = decode(run.clips[0].path);
  EXPECT_TRUE(d.eos);
  EXPECT_GE(d.pts.size(), size_t(7 * kFps));
}

TEST(PpdEventClips, UnwritableFolderWarnsAndTheVideoFlowsToEos) {
  // A folder under a regular file can be neither created nor written, even as root.
  const std::string file = tempPath("not-a-folder");
  g_file_set_contents(file.c_str(), "x", 1, nullptr);
  Recording run;
  record(20, {{1, 8, 9, 10}}, file + "/clips", run);
  EXPECT_TRUE(run.eos);
  EXPECT_TRUE(run.clips.empty());
  ASSERT_GE(run.warnings.size(), 2u) << "one at start, one for the lost clip";
  EXPECT_NE(run.warnings[0].find("Cannot write clips"), std::string::npos) << run.warnings[0];
  EXPECT_NE(run.warnings[1].find("events 1"), std::string::npos) << run.warnings[1];
  ASSERT_NE(run.stats, nullptr);
  guint64 encoded = 0, failed = 0;
  gst_structure_get_uint64(run.stats, "frames-encoded", &encoded);
  gst_structure_get_uint64(run.stats, "clips-failed", &failed);
  EXPECT_EQ(encoded, guint64(frameAt(20)));
  EXPECT_EQ(failed, 1u);
}

// The ring holds ring-duration (plus at most one keyframe group), not the drive.
TEST(PpdEventClips, TheRingStaysWithinItsDuration) {
  const std::string folder = tempFolder("ppd-clips");
  Recording run;
  record(60, {}, folder, run, "ring-duration=8 pre-roll=3");
  ASSERT_NE(run.stats, nullptr);
  guint64 span = 0, frames = 0;
  gst_structure_get_uint64(run.stats, "ring-span", &span);
  gst_structure_get_uint64(run.stats, "ring-frames", &frames);
  EXPECT_GE(span, 8 * GST_SECOND);
  EXPECT_LE(span, 9 * GST_SECOND);
  EXPECT_LE(frames, guint64(9 * kFps + 1));
}

// Big frames are scaled down to max-width with their shape kept, whatever
// the source (ppdsimsrc once came out 640x720 from a width-only limit).
TEST(PpdEventClips, WideFramesAreScaledDownKeepingTheirShape) {
  for (const std::string& source : {std::string("ppdsimsrc scenario=cruise num-buffers=45"),
                                     std::string("videotestsrc num-buffers=45 ! video/x-raw,width=1280,height=720,"
                                                 "framerate=30/1")}) {
    const std::string folder = tempFolder("ppd-clips");
    GstElement* p = parseLaunch(source + " ! ppdeventclips name=clips pre-roll=0.5 post-roll=0.5 max-width=640 "
                                         "file-prefix=s- folder=\"" + folder + "\"");
    ASSERT_NE(p, nullptr);
    Recording run;
    playAnnouncing(p, 1, GST_SECOND / 2, GST_SECOND, run);
    gst_object_unref(p);
    ASSERT_EQ(run.clips.size(), 1u) << source;
    EXPECT_EQ(clipSize(run.clips[0].path), std::make_pair(640, 360)) << source;
  }
}
