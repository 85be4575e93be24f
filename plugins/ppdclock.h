/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* How the analysis elements take time (ppd/frame_clock.hpp has the rule):
 * a buffer's running time through the element's segment, the caps' frame
 * rate for untimed buffers, the `ppd-gap` and flush events, and one warning
 * for each kind of bad time (the first untimed buffer, the first step
 * back). ppdodometry, ppdtrack, ppdevents and ppddiarysink each hold one. */
#pragma once

#include "ppd/frame_clock.hpp"

#include <gst/gst.h>

struct PpdClock {
  ppd::FrameClock clock;
  bool warned_untimed = false, warned_backwards = false;
};

/* The frame step of the caps' frame rate, when they have one. */
void ppd_clock_set_caps (PpdClock & c, GstCaps * caps);

/* A flush starts the clock again; caps give the frame step; after a
 * `ppd-gap` the next frame is across a gap. For every event the sink pad sees. */
void ppd_clock_sink_event (PpdClock & c, GstEvent * event);

/* The buffer on the clock. The first untimed buffer and the first step
 * back warn (GST_ELEMENT_WARNING of `element`), the latter saying what
 * the element does then (`backwards_then`, "that step is taken as one
 * frame's time"). */
ppd::FrameTime ppd_clock_frame (PpdClock & c, GstElement * element, const GstSegment * segment,
    GstBuffer * buf, const char *backwards_then);
