// The JSON API of `ppd-diary serve` (docs/diary.md), over lib/diary's
// queries. No HTTP here: a path and its decoded query parameters in, JSON
// text out, so that the routes are plain functions of the diary.
#pragma once

#include "clip_files.hpp"

#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"

#include <map>
#include <stdexcept>
#include <string>

namespace ppd::serve {

// A request the API cannot answer: the HTTP status and why.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, const std::string& what) : std::runtime_error(what), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

using QueryParams = std::map<std::string, std::string>;

class DiaryApi {
 public:
  // `diary_dir` is where relative clip paths in the diary are resolved from.
  DiaryApi(const diary::Diary& diary, const ClipFolder& clips, std::string diary_dir);

  // `path` is what follows "/api" ("/events", "/drives/3/trajectory", ...).
  // Throws ApiError (404 for an unknown path or row, 400 for a bad
  // parameter); DiaryError from the diary passes through.
  std::string get(const std::string& path, const QueryParams& query) const;

  // The one write: "/marks" with a JSON body (docs/diary.md), answered with
  // the mark as stored (or {"removed": ...}). Opens its own short read-write
  // connection to the diary, so that the server's stays read-only. Throws
  // ApiError 400 for a body it cannot take, 404 for an event or drive the
  // diary does not have.
  std::string postMark(const std::string& body) const;

 private:
  const diary::Diary& diary_;
  const ClipFolder& clips_;
  std::string diary_dir_;
};

// The filter of `ppd-diary search` from query parameters: type, from and to
// (Unix seconds), min_speed (km/h), drive, near ("x,z") with radius (m).
diary::EventFilter filterFrom(const QueryParams& query);
// A mark as the API answers it.
Json markJson(const diary::Mark& m);
// Case-insensitive: does `text` occur in the event's type, cause, wall-clock
// start (ISO 8601 UTC) or "#id"?
bool matchesText(const diary::Event& e, const std::string& text);

}  // namespace ppd::serve
