/* The event clips of ppddiarysink: the frames the sink gets go on to a
 * PpdClipRecorder (ppdcliprecorder.h, the recorder ppdeventclips wraps),
 * which gets a request for each event; each clip it finishes is handed
 * back with its path relative to the diary's folder.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 *
 * A GstBaseSink holds no elements, so the recorder's bin runs in a
 * pipeline of its own, fed through a source pad of the feed's linked to
 * the bin's sink pad. The streaming thread pushes frames and events; the
 * recorder's encoder thread (or the one stopping it) hands back clips.
 */
#pragma once

#include "ppdcliprecorder.h"

#include <gst/gst.h>

#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>

class DiaryClipFeed {
 public:
  /* A finished clip, for each of its events: the path to store, its stream times. */
  using Stored = std::function<void (guint64 event_id, const std::string & path,
      GstClockTime stream_start, GstClockTime stream_end)>;

  /* Clips of `sink`'s events into `folder`, for the diary at `diary_location`;
   * NULL (a warning posted) when the recorder cannot be made. */
  static DiaryClipFeed *create (GstElement * sink, const std::string & folder, double pre_roll,
      double post_roll, const std::string & diary_location, Stored stored);
  /* Finishes the clips held (they play, and are handed back) and frees all. */
  ~DiaryClipFeed ();

  /* The caps a sink feeding `feed_pad` (a feed's pad, reffed; NULL when
   * there is no feed) takes: any without clips, raw video with them. Unrefs
   * `feed_pad`. */
  static GstCaps *sink_caps (GstPad * feed_pad, bool want_clips, GstCaps * filter);

  /* Starts the recorder's pipeline (ASYNC until its first frame). */
  void play ();
  GstPad *pad () const { return pad_; }
  void request (guint64 event_id, GstClockTime start, GstClockTime end, gboolean complete);
  /* A frame, from the streaming thread. */
  void push (GstBuffer * buf);
  /* The events that make the recorder's stream (start, caps, segment,
   * flushes, EOS). At EOS, waits until the recorder has finished its clips. */
  void forward (GstEvent * event);
  /* A flush or a state change: the EOS wait ends at once until unlocked again. */
  void set_unlocking (bool unlocking);

 private:
  DiaryClipFeed () = default;
  void failed (const char *why);
  void end_wait ();
  std::string stored_path (const gchar * path) const;
  static void clip_done (const PpdClipInfo * clip, gpointer user_data);
  static GstBusSyncReply bus_message (GstBus * bus, GstMessage * m, gpointer user_data);

  GstElement *sink_ = nullptr;
  Stored stored_;
  PpdClipRecorder *recorder_ = nullptr;
  GstElement *pipeline_ = nullptr;
  GstPad *pad_ = nullptr;
  std::string diary_folder_;    /* clip paths are stored relative to it */
  bool push_failed_ = false;    /* warned once; no more frames go in */

  /* The recorder's pipeline posted EOS or an error, or the sink unlocks. */
  std::mutex lock_;
  std::condition_variable cond_;
  bool done_ = false;
  bool unlocking_ = false;
};
