/* The ppd metadata library: what the ppd elements attach to buffers.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <ppd/ppdmetatypes.h>
#include <ppd/ppdmeta-enumtypes.h>
#include <ppd/ppdegomotionmeta.h>
#include <ppd/ppdobjectsmeta.h>
#include <ppd/ppdtracksmeta.h>
#include <ppd/ppdeventmeta.h>
#include <ppd/ppdgap.h>
#include <ppd/ppdclip.h>
#include <ppd/ppdmetajson.h>
