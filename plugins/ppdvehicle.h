/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* The car a recorder runs in, as ppdmqtt (its topics) and ppddiarysink
 * (its drives' `vehicle`) name it: the `vehicle` property when set, else
 * the host name, so that one recorder per car names its car without being
 * told (docs/fleet.md). One rule for both elements, so that a car's events
 * on the broker and its drives in the diary carry the same name. */
#pragma once

#include <glib.h>

#include <string>

static inline std::string
ppd_vehicle_name (const gchar * vehicle)
{
  return vehicle && *vehicle ? vehicle : g_get_host_name ();
}
