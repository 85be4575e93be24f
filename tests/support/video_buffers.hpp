// Video buffers and bus messages for element tests.
#pragma once

#include <gst/gst.h>
#include <gst/video/video.h>
#include <opencv2/core.hpp>

#include <cstring>
#include <string>

namespace ppd::test {

// A BGR video buffer of `bgr`, rows padded as GStreamer lays them out.
inline GstBuffer* bgrBuffer(const cv::Mat& bgr) {
  GstVideoInfo info;
  gst_video_info_set_format(&info, GST_VIDEO_FORMAT_BGR, guint(bgr.cols), guint(bgr.rows));
  GstBuffer* b = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&info), nullptr);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_WRITE);
  for (int y = 0; y < bgr.rows; y++)
    std::memcpy(map.data + y * GST_VIDEO_INFO_PLANE_STRIDE(&info, 0), bgr.ptr(y), std::size_t(bgr.cols) * 3);
  gst_buffer_unmap(b, &map);
  return b;
}

// Counts the warnings and errors an element posted on its own bus; the
// first warning's text into `first_warning`, if given.
inline void countMessages(GstBus* bus, int& warnings, int& errors, std::string* first_warning = nullptr) {
  warnings = errors = 0;
  while (GstMessage* msg = gst_bus_pop(bus)) {
    if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_WARNING) {
      if (first_warning && first_warning->empty()) {
        GError* err = nullptr;
        gst_message_parse_warning(msg, &err, nullptr);
        *first_warning = err->message;
        g_clear_error(&err);
      }
      warnings++;
    }
    errors += GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR;
    gst_message_unref(msg);
  }
}

}  // namespace ppd::test
