/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppddiaryclips.h"

#include <chrono>

GST_DEBUG_CATEGORY_EXTERN (gst_ppd_diary_sink_debug);
#define GST_CAT_DEFAULT gst_ppd_diary_sink_debug

/* At EOS the sink waits for the recorder to finish its clips (the frames
 * still queued in it are encoded first): seconds, not minutes, on any
 * machine; beyond this something is stuck, and the drive must still end. */
#define CLIP_EOS_TIMEOUT_S 120

DiaryClipFeed *
DiaryClipFeed::create (GstElement * sink, const std::string & folder, double pre_roll,
    double post_roll, const std::string & diary_location, Stored stored)
{
  /* Each lost clip is a warning of its own later. */
  ppd_clip_recorder_check_folder (sink, folder.c_str ());
  PpdClipRecorderSettings settings;
  ppd_clip_recorder_settings_init (&settings);
  settings.pre_roll = pre_roll;
  settings.post_roll = post_roll;
  settings.folder = folder.c_str ();
  /* One folder may take the clips of many drives, as one diary does. */
  gchar *prefix = ppd_clip_recorder_drive_prefix ();
  settings.file_prefix = prefix;

  auto *feed = new DiaryClipFeed ();
  feed->sink_ = sink;
  feed->stored_ = std::move (stored);
  gchar *diary_path = g_canonicalize_filename (diary_location.empty ()? "." :
      diary_location.c_str (), NULL);
  gchar *diary_folder = g_path_get_dirname (diary_path);
  feed->diary_folder_ = diary_folder;
  g_free (diary_folder);
  g_free (diary_path);
  feed->recorder_ = ppd_clip_recorder_new (&settings, clip_done, feed);
  g_free (prefix);
  if (!feed->recorder_) {
    GST_ELEMENT_WARNING (sink, CORE, MISSING_PLUGIN,
        ("Event clips are not being recorded: they need " PPD_CLIP_RECORDER_NEEDS "."), (NULL));
    delete feed;
    return NULL;
  }
  feed->pipeline_ = gst_pipeline_new (NULL);
  GstElement *bin = ppd_clip_recorder_get_bin (feed->recorder_);
  gst_bin_add (GST_BIN (feed->pipeline_), bin);
  feed->pad_ = gst_pad_new ("clips", GST_PAD_SRC);
  GstPad *bin_sink = gst_element_get_static_pad (bin, "sink");
  gst_pad_link (feed->pad_, bin_sink);
  gst_object_unref (bin_sink);
  gst_pad_set_active (feed->pad_, TRUE);
  GstBus *bus = gst_element_get_bus (feed->pipeline_);
  gst_bus_set_sync_handler (bus, bus_message, feed, NULL);
  gst_object_unref (bus);
  GST_INFO_OBJECT (sink, "clips into %s, stored relative to %s", folder.c_str (),
      feed->diary_folder_.c_str ());
  return feed;
}

GstCaps *
DiaryClipFeed::sink_caps (GstPad * feed_pad, bool want_clips, GstCaps * filter)
{
  if (feed_pad) {
    GstCaps *caps = gst_pad_peer_query_caps (feed_pad, filter);
    gst_object_unref (feed_pad);
    return caps;
  }
  GstCaps *caps = want_clips ? gst_caps_new_empty_simple ("video/x-raw") : gst_caps_new_any ();
  if (filter) {
    GstCaps *both = gst_caps_intersect_full (filter, caps, GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref (caps);
    caps = both;
  }
  return caps;
}

void
DiaryClipFeed::play ()
{
  if (gst_element_set_state (pipeline_, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE)
    failed ("the recorder does not start");
}

DiaryClipFeed::~DiaryClipFeed ()
{
  if (!recorder_)
    return;
  gst_element_set_state (pipeline_, GST_STATE_NULL);
  /* Stopped before the recorder saw EOS: the clips it holds are finished
   * with what there is, so that they play, and handed back. */
  ppd_clip_recorder_finish (recorder_);
  ppd_clip_recorder_free (recorder_);
  GstBus *bus = gst_element_get_bus (pipeline_);
  gst_bus_set_sync_handler (bus, NULL, NULL, NULL);
  gst_object_unref (bus);
  gst_pad_set_active (pad_, FALSE);
  GstPad *peer = gst_pad_get_peer (pad_);
  if (peer) {
    gst_pad_unlink (pad_, peer);
    gst_object_unref (peer);
  }
  gst_object_unref (pad_);
  gst_object_unref (pipeline_);
}

void
DiaryClipFeed::request (guint64 event_id, GstClockTime start, GstClockTime end, gboolean complete)
{
  ppd_clip_recorder_request (recorder_, event_id, start, end, complete);
}

/* The recorder does not take our frames: the diary goes on without clips. */
void
DiaryClipFeed::failed (const char *why)
{
  push_failed_ = true;
  GST_ELEMENT_WARNING (sink_, STREAM, FAILED, ("Event clips are not being recorded: %s.", why),
      (NULL));
}

void
DiaryClipFeed::end_wait ()
{
  std::lock_guard < std::mutex > g (lock_);
  done_ = true;
  cond_.notify_all ();
}

void
DiaryClipFeed::set_unlocking (bool unlocking)
{
  std::lock_guard < std::mutex > g (lock_);
  unlocking_ = unlocking;
  cond_.notify_all ();
}

/* Relative to the diary's folder when the clip is inside it, so that the
 * diary and its clips move together and the viewer serves them from
 * there; absolute otherwise. */
std::string
DiaryClipFeed::stored_path (const gchar * path) const
{
  gchar *canonical = g_canonicalize_filename (path, NULL);
  std::string p = canonical;
  g_free (canonical);
  std::string base = diary_folder_;
  if (base.empty () || base.back () != G_DIR_SEPARATOR)
    base += G_DIR_SEPARATOR;
  if (p.size () > base.size () && p.compare (0, base.size (), base) == 0)
    return p.substr (base.size ());
  return p;
}

/* From the recorder's encoder thread (or the one stopping the sink), outside
 * the recorder's lock. A rewritten clip (`replaces`) has the same path,
 * which the diary updates per event rather than adding a second row. */
void
DiaryClipFeed::clip_done (const PpdClipInfo * clip, gpointer user_data)
{
  auto *feed = static_cast < DiaryClipFeed * >(user_data);
  GString *ids = g_string_new (NULL);
  for (guint i = 0; i < clip->n_events; i++)
    g_string_append_printf (ids, "%s%" G_GUINT64_FORMAT, i ? ", " : "", clip->event_ids[i]);
  if (clip->error) {
    /* The partial file is gone: a full disk keeps its space for the diary. */
    GST_ELEMENT_WARNING (feed->sink_, RESOURCE, WRITE,
        ("Could not write the clip \"%s\" of events %s: %s.",
            clip->clip.path ? clip->clip.path : "(no file)", ids->str, clip->error->message),
        (NULL));
    g_string_free (ids, TRUE);
    return;
  }
  const std::string path = feed->stored_path (clip->clip.path);
  GST_INFO_OBJECT (feed->sink_, "clip %s of events %s%s", path.c_str (), ids->str,
      clip->clip.replaces ? " (rewritten)" : "");
  g_string_free (ids, TRUE);
  for (guint i = 0; i < clip->n_events; i++)
    feed->stored_ (clip->event_ids[i], path, clip->clip.start_stream_time, clip->clip.end_stream_time);
}

/* No one reads the recorder pipeline's bus: every message is handled here,
 * in the thread posting it, and dropped, so none pile up over a long drive. */
GstBusSyncReply
DiaryClipFeed::bus_message (GstBus *, GstMessage * m, gpointer user_data)
{
  auto *feed = static_cast < DiaryClipFeed * >(user_data);
  if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR) {
    GError *err = NULL;
    gchar *dbg = NULL;
    gst_message_parse_error (m, &err, &dbg);
    GST_ELEMENT_WARNING (feed->sink_, STREAM, FAILED,
        ("The event clip recorder failed: %s", err->message), ("%s", dbg ? dbg : ""));
    g_clear_error (&err);
    g_free (dbg);
    feed->end_wait ();
  } else if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_EOS) {
    feed->end_wait ();
  }
  /* A sync handler that drops a message owns it (and the message holds the
   * recorder's elements: without this the whole recorder bin leaked). */
  gst_message_unref (m);
  return GST_BUS_DROP;
}

void
DiaryClipFeed::push (GstBuffer * buf)
{
  if (push_failed_)
    return;
  const GstFlowReturn ret = gst_pad_push (pad_, gst_buffer_ref (buf));
  if (ret != GST_FLOW_OK && ret != GST_FLOW_FLUSHING)
    failed (gst_flow_get_name (ret));
}

/* At EOS the sink waits until the recorder's pipeline posts EOS: by then
 * every clip is written and handed back, before the application hears of
 * the end. */
void
DiaryClipFeed::forward (GstEvent * event)
{
  const GstEventType type = GST_EVENT_TYPE (event);
  if (type != GST_EVENT_STREAM_START && type != GST_EVENT_CAPS && type != GST_EVENT_SEGMENT
      && type != GST_EVENT_FLUSH_START && type != GST_EVENT_FLUSH_STOP && type != GST_EVENT_EOS)
    return;
  if (type == GST_EVENT_FLUSH_STOP) {
    std::lock_guard < std::mutex > g (lock_);
    done_ = false;
  }
  if (push_failed_)
    return;
  const gboolean pushed = gst_pad_push_event (pad_, gst_event_ref (event));
  if (!pushed && type == GST_EVENT_CAPS) {
    failed ("the recorder does not take the video's format");
    return;
  }
  if (type != GST_EVENT_EOS || !pushed)
    return;
  std::unique_lock < std::mutex > g (lock_);
  if (!cond_.wait_for (g, std::chrono::seconds (CLIP_EOS_TIMEOUT_S),
          [this] { return done_ || unlocking_; }))
    GST_ELEMENT_WARNING (sink_, RESOURCE, WRITE,
        ("The event clips were not finished within %d s of the end of the drive.",
            CLIP_EOS_TIMEOUT_S), (NULL));
}
