/* What ppddiarysink reads of a buffer, its caps and its events, as the
 * values of lib/diary's DriveRecorder (ppd/diary/recorder.hpp); the metas'
 * copies are ppdlibmeta.h's.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include "ppdlibmeta.h"

#include "ppd/diary/recorder.hpp"

#include <ppd/ppdmeta.h>

#include <gst/gst.h>

#include <string>
#include <vector>

/* Unix time in ns of the buffer's reference timestamp (caps
 * `timestamp/x-unix` or `timestamp/x-ntp`), or kNoTime. */
gint64 ppd_diary_reference_wall_ns (GstBuffer * buf);

/* The caps as the drive's camera settings, a JSON object ("{}" without caps). */
std::string ppd_diary_camera_json (GstCaps * caps);

/* The source's URI, asked upstream of `sinkpad`; else `tag_uri` (a
 * location tag seen earlier). */
std::string ppd_diary_source_uri (GstPad * sinkpad, const std::string & tag_uri);

/* TRUE when `s` is a `ppd-clip` structure (<ppd/ppdclip.h>): its events
 * and clip into `event_ids` and `clip`. */
gboolean ppd_diary_clip_structure (const GstStructure * s, std::vector < guint64 > *event_ids,
    ppd::diary::Clip * clip);

/* TRUE when `event` is a `ppd-gap` event (<ppd/ppdgap.h>): the gap into `gap`. */
gboolean ppd_diary_gap_event (GstEvent * event, ppd::diary::Gap * gap);

/* TRUE when `event` is a tag event with a location: it into `location`. */
gboolean ppd_diary_location_tag (GstEvent * event, std::string * location);

/* The drive as the sink knows it at its first frame: the source's URI, the
 * caps of `sinkpad` as camera settings, the car and driver ("": not known). */
ppd::diary::DriveInfo ppd_diary_drive_info (GstPad * sinkpad, const std::string & tag_uri,
    const std::string & vehicle, const std::string & driver);
