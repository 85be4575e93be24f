// Which files `ppd-diary serve` may send as clips, and under which URLs.
//
// Only regular files with a video extension inside one folder (the clip
// folder) are served. A request names a file by its path relative to that
// folder; every segment is percent-decoded on its own, so that an encoded
// slash or dot ("%2f", "%2e%2e") can never become a separator or a parent,
// and a segment that is empty or starts with a dot ("..", ".", ".hidden")
// is refused outright. What is left is resolved with symlinks followed and
// must still lie inside the folder's own resolved path.
#pragma once

#include <optional>
#include <string>

namespace ppd::serve {

// Why a clip request was not answered with the file.
enum class ClipRefusal {
  None,
  Malformed,  // bad percent-encoding: 400
  Forbidden,  // a segment that could climb out or hide (.., ., empty, %2f, NUL, backslash): 403
  NotFound,   // not there, not a regular file, outside the folder once resolved, not a video: 404
};

struct ClipLookup {
  ClipRefusal refusal = ClipRefusal::None;
  std::string file;          // the resolved file when refusal is None
  std::string content_type;  // video/webm, video/mp4, video/x-matroska
};

class ClipFolder {
 public:
  // `folder` may be missing: then nothing is served (and exists() is false).
  explicit ClipFolder(const std::string& folder);
  bool exists() const { return !root_.empty(); }
  const std::string& root() const { return root_; }

  // `encoded` is the request path after "/clips/", as it came (still
  // percent-encoded).
  ClipLookup lookup(const std::string& encoded) const;

  // The URL path ("/clips/...", percent-encoded) of a clip the diary records
  // at `stored` (absolute, or relative to `diary_dir`), or nothing when it is
  // not inside the folder.
  std::optional<std::string> urlFor(const std::string& stored, const std::string& diary_dir) const;

 private:
  std::string root_;  // resolved (no symlinks), "" when the folder is missing
};

// "%41b" -> "Ab"; nothing for a truncated or non-hex escape, or for %00.
std::optional<std::string> percentDecode(const std::string& s);
// Everything but unreserved characters escaped (RFC 3986 section 2.3).
std::string percentEncode(const std::string& s);
// By extension, case-insensitive; "" when not a video we serve.
std::string videoContentType(const std::string& path);

}  // namespace ppd::serve
