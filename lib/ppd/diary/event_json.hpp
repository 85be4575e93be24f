// One event as the JSON export writes it (docs/diary.md), as a value the
// caller can extend: `ppd-diary serve` adds what the viewer needs (clip
// URLs) to the same fields the export has, so that the two never disagree.
#pragma once

#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"

namespace ppd::diary {

Json eventToJson(const Event& e);
// A wall-clock time as every export writes it: ISO 8601 UTC, null when unknown.
Json wallTimeJson(int64_t wall_ns);

}  // namespace ppd::diary
