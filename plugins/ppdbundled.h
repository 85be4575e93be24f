/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* The models that come with ppd (models/: the vehicle HOG model, the events
 * model), found in one place: the source tree of an uninstalled build
 * first, then where meson installed them. ppddetect and ppdevents load
 * them when no model is set. */
#pragma once

#include <string>

/* Where ppd_bundled_model() looks, in order (for messages: "%s and %s"). */
#define PPD_BUNDLED_MODEL_DIRS PPD_MODEL_SOURCE_DIR, PPD_MODEL_INSTALL_DIR

/* The path of the bundled model file `name` in the first of those folders
 * that has it; "" when neither does. */
std::string ppd_bundled_model (const char *name);
