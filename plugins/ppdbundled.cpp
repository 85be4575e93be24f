/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppdbundled.h"

#include <glib.h>

std::string
ppd_bundled_model (const char *name)
{
  for (const char *dir : { PPD_BUNDLED_MODEL_DIRS }) {
    gchar *path = g_build_filename (dir, name, NULL);
    const bool found = g_file_test (path, G_FILE_TEST_EXISTS);
    std::string out = found ? path : "";
    g_free (path);
    if (found)
      return out;
  }
  return "";
}
