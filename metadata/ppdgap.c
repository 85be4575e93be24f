/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:ppdgap
 * @title: ppd-gap
 * @short_description: the structure of a gap in the video
 */
#include "ppd/ppdgap.h"

/**
 * ppd_gap_structure_new:
 * @lost: running time of the last buffer before the gap
 * @resumed: running time of the first buffer after it
 * @reason: (nullable): why the video stopped, or %PPD_GAP_REASON_SCENE_CUT
 *
 * Returns: (transfer full): a `ppd-gap` structure with the fields `lost`,
 *   `resumed` (guint64) and `reason` (string, "" without one)
 */
GstStructure *
ppd_gap_structure_new (GstClockTime lost, GstClockTime resumed, const gchar * reason)
{
  return gst_structure_new (PPD_GAP_EVENT_NAME, "lost", G_TYPE_UINT64, (guint64) lost,
      "resumed", G_TYPE_UINT64, (guint64) resumed, "reason", G_TYPE_STRING,
      reason ? reason : "", NULL);
}

/**
 * ppd_gap_from_structure:
 * @structure: a structure, of an event or a message
 * @lost: (out) (optional): the `lost` time, %GST_CLOCK_TIME_NONE when absent
 * @resumed: (out) (optional): the `resumed` time, %GST_CLOCK_TIME_NONE when absent
 * @reason: (out) (optional) (transfer none): the reason, %NULL when absent
 *
 * Returns: %TRUE when @structure is a `ppd-gap`
 */
gboolean
ppd_gap_from_structure (const GstStructure * structure, GstClockTime * lost,
    GstClockTime * resumed, const gchar ** reason)
{
  guint64 v;
  if (!structure || !gst_structure_has_name (structure, PPD_GAP_EVENT_NAME))
    return FALSE;
  if (lost)
    *lost = gst_structure_get_uint64 (structure, "lost", &v) ? v : GST_CLOCK_TIME_NONE;
  if (resumed)
    *resumed = gst_structure_get_uint64 (structure, "resumed", &v) ? v : GST_CLOCK_TIME_NONE;
  if (reason)
    *reason = gst_structure_get_string (structure, "reason");
  return TRUE;
}

/**
 * ppd_gap_event_parse:
 * @event: an event
 * @lost: (out) (optional): as ppd_gap_from_structure()
 * @resumed: (out) (optional): as ppd_gap_from_structure()
 * @reason: (out) (optional) (transfer none): as ppd_gap_from_structure()
 *
 * Returns: %TRUE when @event is a custom downstream `ppd-gap` event
 */
gboolean
ppd_gap_event_parse (GstEvent * event, GstClockTime * lost, GstClockTime * resumed,
    const gchar ** reason)
{
  if (GST_EVENT_TYPE (event) != GST_EVENT_CUSTOM_DOWNSTREAM)
    return FALSE;
  return ppd_gap_from_structure (gst_event_get_structure (event), lost, resumed, reason);
}
