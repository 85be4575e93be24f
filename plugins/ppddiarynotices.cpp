/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppddiarynotices.h"

#include "ppd/diary/recorder.hpp"

GST_DEBUG_CATEGORY_EXTERN (gst_ppd_diary_sink_debug);
#define GST_CAT_DEFAULT gst_ppd_diary_sink_debug

namespace diary = ppd::diary;

/* Worded by lib/diary, with the GStreamer error code of its kind. */
void
ppd_diary_storage_failed (GstElement * sink, const std::string & location,
    diary::DiaryError::Kind kind, const char *what, const char *doing)
{
  using Kind = diary::DiaryError::Kind;
  const gint code = kind == Kind::Full ? GST_RESOURCE_ERROR_NO_SPACE_LEFT :
      kind == Kind::Busy ? GST_RESOURCE_ERROR_BUSY :
      kind == Kind::ReadOnly || kind == Kind::CannotOpen ? GST_RESOURCE_ERROR_OPEN_WRITE :
      kind == Kind::Corrupt || kind == Kind::NewerSchema ? GST_RESOURCE_ERROR_OPEN_READ_WRITE :
      GST_RESOURCE_ERROR_WRITE;
  const std::string text = diary::failureText (kind, location, doing);
  GST_WARNING_OBJECT (sink, "%s (%s)", text.c_str (), what);
  gst_element_message_full (sink, GST_MESSAGE_WARNING, GST_RESOURCE_ERROR, code,
      g_strdup (text.c_str ()), g_strdup (what), __FILE__, GST_FUNCTION, __LINE__);
}

void
ppd_diary_refused (GstElement * sink, const std::string & location, const char *why)
{
  GST_ELEMENT_ERROR (sink, RESOURCE, OPEN_READ_WRITE, ("Cannot record into the diary \"%s\": %s.",
          location.c_str (), why), ("the file was not changed"));
}

void
ppd_diary_writer_notice (GstElement * sink, const std::string & location,
    const diary::WriterNotice & n)
{
  using What = diary::WriterNotice::What;
  const char *file = location.c_str ();
  if (n.what == What::Failed && n.fatal && (n.kind == diary::DiaryError::Kind::Corrupt
          || n.kind == diary::DiaryError::Kind::NewerSchema))
    ppd_diary_refused (sink, location, n.message.c_str ());     /* opened late, and not a diary */
  else if (n.what == What::Failed)
    ppd_diary_storage_failed (sink, location, n.kind, n.message.c_str (), n.doing.c_str ());
  else if (n.what == What::Recovered)
    GST_INFO_OBJECT (sink, "the diary takes writes again");
  else if (n.kind == diary::DiaryError::Kind::Other && !n.message.empty ())
    GST_WARNING_OBJECT (sink, "%s dropped: %s", n.doing.c_str (), n.message.c_str ());
  else
    GST_ELEMENT_WARNING (sink, RESOURCE, WRITE, ("The diary \"%s\" has not taken writes for too "
            "long: %zu of the oldest rows waiting for it (%s) were dropped.", file, n.count,
            n.doing.c_str ()), (NULL));
}

void
ppd_diary_end_late (GstElement * sink, const std::string & location, double timeout,
    const diary::WriterCounts & c)
{
  GST_ELEMENT_WARNING (sink, RESOURCE, WRITE,
      ("The diary \"%s\" has not taken the end of the drive within %.0f s: %zu events and "
          "%zu trajectory samples still wait (tried until the sink stops).", location.c_str (),
          timeout, c.events_waiting, c.samples_waiting), (NULL));
}

void
ppd_diary_unsaved (GstElement * sink, const std::string & location, const diary::WriterCounts & c)
{
  const size_t events = c.events_waiting + c.events_dropped;
  if (events > 0)
    GST_ELEMENT_WARNING (sink, RESOURCE, WRITE,
        ("%zu events of the drive could not be saved in the diary \"%s\".", events,
            location.c_str ()), (NULL));
  if (c.events_late > 0)
    GST_INFO_OBJECT (sink, "%" G_GUINT64_FORMAT " events were stored by a retry",
        (guint64) c.events_late);
  if (c.samples_waiting + c.samples_dropped > 0)
    GST_WARNING_OBJECT (sink, "%zu trajectory samples not stored",
        (size_t) (c.samples_waiting + c.samples_dropped));
  if (c.clips_waiting + c.clips_dropped > 0)
    GST_WARNING_OBJECT (sink, "%zu clips of events never stored were dropped",
        (size_t) (c.clips_waiting + c.clips_dropped));
}
