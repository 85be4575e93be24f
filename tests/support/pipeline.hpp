// Running small pipelines in tests: parse, play to EOS or error, with a deadline.
#pragma once

#include <gst/gst.h>
#include <gtest/gtest.h>

#include "temp_dir.hpp"

#include <algorithm>
#include <vector>
#include <string>
#include <utility>

namespace ppd::test {

struct PipelineResult {
  bool eos = false;
  std::string error;  // the first error message, if any
  std::string warning;
  std::vector<std::string> element_messages;  // their structures, serialised, in order
};

// Plays `pipeline` until EOS, an error or `timeout_s` without progress; the
// pipeline is left in NULL. The deadline is a hang detector, not a speed
// limit: while the sinks' position keeps advancing (a sanitizer build on a
// loaded machine runs many times slower) it moves on; meson's own test timeout
// bounds the whole.
inline PipelineResult runToEos(GstElement* pipeline, double timeout_s = 60) {
  PipelineResult r;
  GstBus* bus = gst_element_get_bus(pipeline);
  // A failed state change posts its reason as an error: wait briefly for it.
  const bool failed =
      gst_element_set_state(pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE;
  if (failed) timeout_s = 2;
  const GstClockTime budget = GstClockTime(timeout_s * GST_SECOND);
  GstClockTime deadline = gst_util_get_timestamp() + budget;
  gint64 position = -1;
  while (!r.eos) {
    const GstClockTime now = gst_util_get_timestamp();
    gint64 p = -1;
    if (!failed && gst_element_query_position(pipeline, GST_FORMAT_TIME, &p) && p > position) {
      position = p;
      deadline = std::max(deadline, now + budget);
    }
    if (now >= deadline) {
      if (r.error.empty()) r.error = failed ? "state change to PLAYING failed" : "timed out";
      break;
    }
    GstMessage* msg = gst_bus_timed_pop_filtered(
        bus, std::min<GstClockTime>(deadline - now, GST_SECOND),
        GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR | GST_MESSAGE_WARNING | GST_MESSAGE_ELEMENT));
    if (!msg) continue;
    if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ELEMENT) {
      if (const GstStructure* s = gst_message_get_structure(msg)) {
        gchar* text = gst_structure_to_string(s);
        r.element_messages.push_back(text);
        g_free(text);
      }
    } else if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_EOS) {
      r.eos = true;
    } else {
      GError* err = nullptr;
      gchar* dbg = nullptr;
      if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR) {
        gst_message_parse_error(msg, &err, &dbg);
        if (r.error.empty()) r.error = err->message;
      } else {
        gst_message_parse_warning(msg, &err, &dbg);
        if (r.warning.empty()) r.warning = err->message;
      }
      g_clear_error(&err);
      g_free(dbg);
      if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR) {
        gst_message_unref(msg);
        break;
      }
    }
    gst_message_unref(msg);
  }
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(bus);
  return r;
}

inline GstElement* parseLaunch(const std::string& desc) {
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(desc.c_str(), &err);
  EXPECT_EQ(err, nullptr) << desc << ": " << (err ? err->message : "");
  g_clear_error(&err);
  return p;
}

// Calls `on_buffer(GstBuffer*)` with each buffer that reaches the sink pad
// of the element named `name` in `pipeline`: what a test counts or collects
// of what flowed there. It runs on the streaming thread; the pipeline holds
// a copy of `on_buffer` until it is freed, so what it refers to must outlive
// the run.
template <typename OnBuffer>
inline void forEachBufferInto(GstElement* pipeline, const char* name, OnBuffer on_buffer) {
  GstElement* element = gst_bin_get_by_name(GST_BIN(pipeline), name);
  ASSERT_NE(element, nullptr) << "no element named " << name;
  GstPad* pad = gst_element_get_static_pad(element, "sink");
  gst_pad_add_probe(
      pad, GST_PAD_PROBE_TYPE_BUFFER,
      [](GstPad*, GstPadProbeInfo* info, gpointer data) -> GstPadProbeReturn {
        (*static_cast<OnBuffer*>(data))(GST_PAD_PROBE_INFO_BUFFER(info));
        return GST_PAD_PROBE_OK;
      },
      new OnBuffer(std::move(on_buffer)), [](gpointer data) { delete static_cast<OnBuffer*>(data); });
  gst_object_unref(pad);
  gst_object_unref(element);
}

// `desc` must fail with an error mentioning `mention`, not reach EOS.
inline void expectPipelineError(const std::string& desc, const std::string& mention) {
  GstElement* p = parseLaunch(desc);
  ASSERT_NE(p, nullptr);
  PipelineResult r = runToEos(p, 20);
  gst_object_unref(p);
  EXPECT_FALSE(r.eos) << desc;
  EXPECT_NE(r.error.find(mention), std::string::npos) << r.error;
}

// What a player shows of a WebM clip (an event clip): decoded through the
// VP8 decoder to its end, its frames, the first one's PTS and the end of
// the last one. `eos` false with `error` empty: the decoder did not finish.
struct DecodedClip {
  bool eos = false;
  std::string error;
  guint64 frames = 0;
  GstClockTime first = GST_CLOCK_TIME_NONE, end = 0;
};

inline DecodedClip decodeClip(const std::string& file, double timeout_s = 60) {
  DecodedClip d;
  GstElement* p = parseLaunch("filesrc location=\"" + file + "\" ! matroskademux ! vp8dec ! fakesink name=out");
  if (!p) {
    d.error = "cannot build the decoder";
    return d;
  }
  forEachBufferInto(p, "out", [&d](GstBuffer* b) {
    d.frames++;
    if (!GST_CLOCK_TIME_IS_VALID(d.first)) d.first = GST_BUFFER_PTS(b);
    const GstClockTime dur = GST_BUFFER_DURATION_IS_VALID(b) ? GST_BUFFER_DURATION(b) : 0;
    d.end = std::max(d.end, GST_BUFFER_PTS(b) + dur);
  });
  const PipelineResult r = runToEos(p, timeout_s);
  gst_object_unref(p);
  d.eos = r.eos;
  d.error = r.error;
  return d;
}

}  // namespace ppd::test
