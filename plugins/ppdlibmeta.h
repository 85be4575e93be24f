/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* The copies between the metadata library's records and lib/'s types, in
 * one place for every element: a #PpdObject is a ppd::det::Detection, a
 * #PpdTrack a ppd::track::TrackedObject (and the recogniser's TrackObs, and
 * the diary's TrackObservation), a #PpdEvent a recognised
 * ppd::ev::Detection (and the diary's Event), the #PpdEgoMotionMeta the
 * road, the tracker's ego pose, the recogniser's frame and the diary's pose.
 * The class and vehicle type numbers are the same on both sides
 * (ppd/vocabulary.hpp, ppd/ppdmetatypes.h); their names are the nicks. */
#pragma once

#include "ppd/camera.hpp"
#include "ppd/detect/detection.hpp"
#include "ppd/diary/recorder.hpp"
#include "ppd/events/recogniser.hpp"
#include "ppd/odometry/ego_motion.hpp"
#include "ppd/track/multi_object_tracker.hpp"

#include <ppd/ppdmeta.h>

#include <gst/gst.h>

#include <vector>

/* GST_CLOCK_TIME_NONE is the diary's kNoTime. */
gint64 ppd_diary_ns (GstClockTime t);

/* Seconds as a GstClockTime: GST_CLOCK_TIME_NONE before 0 (a track's times). */
GstClockTime ppd_clock_time (double seconds);

/* The road of the ego-motion meta mapped to a `w` x `h` frame; false
 * without a meta or without its homography. */
bool ppd_lib_road (const PpdEgoMotionMeta * ego, int w, int h, ppd::GroundPlane & road);

/* Ego motion: ppdodometry writes it (the homography apart, which needs
 * the frame's size). */
void ppd_meta_set_ego_motion (PpdEgoMotionMeta * m, const ppd::odo::EgoMotion & e);

/* Objects: ppddetect writes them, ppdtrack reads them. */
ppd::det::Detection ppd_lib_detection (const PpdObject & o);
PpdObject ppd_meta_object (const ppd::det::Detection & d, guint id, GQuark detector);

/* Tracks: ppdtrack writes them (its ids start above `id_base`), ppdevents
 * and ppddiarysink read them. */
ppd::track::EgoPose ppd_lib_ego_pose (const PpdEgoMotionMeta & ego);
PpdTrack ppd_meta_track (const ppd::track::TrackedObject & o, guint64 id_base);
ppd::ev::TrackObs ppd_lib_track_obs (const PpdTrack & t);
/* Every track of the meta; none without one. */
std::vector < ppd::diary::TrackObservation > ppd_diary_tracks (const PpdTracksMeta * tm);

/* The recogniser's frame `index` at `t` seconds: the ego motion, and every
 * track that is not tentative. */
ppd::ev::FrameObs ppd_lib_frame_obs (int64_t index, double t, const PpdEgoMotionMeta & ego,
    const PpdTracksMeta * tracks);
ppd::diary::Pose ppd_diary_pose (const PpdEgoMotionMeta & ego);

/* Events: ppdevents writes them (times in running time, stream times
 * through `segment`), ppddiarysink reads them. */
PpdEvent ppd_meta_event (const ppd::ev::Detection & d, const GstSegment * segment);
/* An event of the metas, or of ppdevents' `ppd-event` structure as the
 * metadata library reads it. */
ppd::diary::Event ppd_diary_event (const PpdEvent & p);
