/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppdclock.h"

#include <ppd/ppdgap.h>

void
ppd_clock_set_caps (PpdClock & c, GstCaps * caps)
{
  gint n = 0, d = 1;
  const GstStructure *s = caps && gst_caps_get_size (caps) > 0 ?
      gst_caps_get_structure (caps, 0) : NULL;
  if (s && gst_structure_get_fraction (s, "framerate", &n, &d) && n > 0 && d > 0)
    c.clock.setFrameStep (double (d) / n);
  else
    c.clock.setFrameStep (0);
}

void
ppd_clock_sink_event (PpdClock & c, GstEvent * event)
{
  if (GST_EVENT_TYPE (event) == GST_EVENT_FLUSH_STOP) {
    c.clock.reset ();
  } else if (GST_EVENT_TYPE (event) == GST_EVENT_CAPS) {
    GstCaps *caps = NULL;
    gst_event_parse_caps (event, &caps);
    ppd_clock_set_caps (c, caps);
  }
  else if (ppd_gap_event_parse (event, NULL, NULL, NULL))
    c.clock.markGap ();
}

ppd::FrameTime
ppd_clock_frame (PpdClock & c, GstElement * element, const GstSegment * segment, GstBuffer * buf,
    const char *backwards_then)
{
  const GstClockTime pts = GST_BUFFER_PTS (buf);
  const GstClockTime rt = GST_CLOCK_TIME_IS_VALID (pts) && segment->format == GST_FORMAT_TIME ?
      gst_segment_to_running_time (segment, GST_FORMAT_TIME, pts) : GST_CLOCK_TIME_NONE;
  std::optional < int64_t > running;
  if (GST_CLOCK_TIME_IS_VALID (rt))
    running = (int64_t) rt;
  const double step = c.clock.step ();
  const uint64_t frame = c.clock.frames ();
  const ppd::FrameTime f = c.clock.push (running);
  if (f.untimed && !c.warned_untimed) {
    c.warned_untimed = true;
    GST_ELEMENT_WARNING (element, STREAM, FORMAT,
        ("Frames without timestamps: each taken as %.3f s after the one before.", step),
        ("first on frame %" G_GUINT64_FORMAT, frame));
  }
  if (f.backwards && !c.warned_backwards) {
    c.warned_backwards = true;
    GST_ELEMENT_WARNING (element, STREAM, FORMAT,
        ("Timestamps went backwards (from %.3f s to %.3f s): %s.", f.before, f.t,
            backwards_then), ("frame %" G_GUINT64_FORMAT, frame));
  }
  return f;
}
