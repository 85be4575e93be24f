#include "clip_files.hpp"

#include <glib.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <system_error>
#include <vector>

namespace fs = std::filesystem;

namespace ppd::serve {

namespace {

// Component-wise, so that "/srv/clips-old" is not taken as inside "/srv/clips".
bool isInside(const fs::path& file, const fs::path& root) {
  auto f = file.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++f) {
    if (f == file.end() || *f != *r) return false;
  }
  return f != file.end();  // the root itself is not a file inside it
}

}  // namespace

// GLib's: a truncated or non-hex escape, or one that decodes to a NUL
// (which no file name holds), is refused.
std::optional<std::string> percentDecode(const std::string& s) {
  gchar* decoded = g_uri_unescape_segment(s.c_str(), s.c_str() + s.size(), nullptr);
  if (!decoded) return std::nullopt;
  std::string out(decoded);
  g_free(decoded);
  return out;
}

std::string percentEncode(const std::string& s) {
  gchar* encoded = g_uri_escape_string(s.c_str(), nullptr, FALSE);
  std::string out(encoded);
  g_free(encoded);
  return out;
}

std::string videoContentType(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".webm") return "video/webm";
  if (ext == ".mp4" || ext == ".m4v") return "video/mp4";
  if (ext == ".mkv") return "video/x-matroska";
  return "";
}

ClipFolder::ClipFolder(const std::string& folder) {
  std::error_code ec;
  const fs::path resolved = fs::canonical(folder, ec);
  if (!ec && fs::is_directory(resolved, ec)) root_ = resolved.string();
}

ClipLookup ClipFolder::lookup(const std::string& encoded) const {
  ClipLookup out;
  if (root_.empty()) {
    out.refusal = ClipRefusal::NotFound;
    return out;
  }
  fs::path candidate = root_;
  std::size_t begin = 0;
  // Split on the literal slashes only; each segment is then decoded alone.
  while (true) {
    const std::size_t slash = encoded.find('/', begin);
    const std::string raw = encoded.substr(begin, slash == std::string::npos ? std::string::npos : slash - begin);
    const std::optional<std::string> segment = percentDecode(raw);
    if (!segment) {
      out.refusal = ClipRefusal::Malformed;
      return out;
    }
    if (segment->empty() || (*segment)[0] == '.' || segment->find_first_of(std::string("/\\\0", 3)) != std::string::npos) {
      out.refusal = ClipRefusal::Forbidden;
      return out;
    }
    candidate /= *segment;
    if (slash == std::string::npos) break;
    begin = slash + 1;
  }
  out.content_type = videoContentType(candidate.string());
  std::error_code ec;
  // Symlinks followed: a link inside the folder to a file outside resolves
  // outside and is not served.
  const fs::path resolved = fs::canonical(candidate, ec);
  if (ec || out.content_type.empty() || !isInside(resolved, fs::path(root_)) || !fs::is_regular_file(resolved, ec)) {
    out.refusal = ClipRefusal::NotFound;
    return out;
  }
  out.file = resolved.string();
  return out;
}

std::optional<std::string> ClipFolder::urlFor(const std::string& stored, const std::string& diary_dir) const {
  if (root_.empty() || stored.empty()) return std::nullopt;
  fs::path p(stored);
  if (p.is_relative()) p = fs::path(diary_dir) / p;
  // Lexically, without touching the disk: a clip still being written (or
  // gone) keeps its URL and is a 404 when asked for.
  p = p.lexically_normal();
  std::error_code ec;
  // The folder's resolved path may differ from how the diary spells it
  // (a symlinked home); resolve what exists of the clip's folder too.
  const fs::path parent = fs::weakly_canonical(p.parent_path(), ec);
  if (ec) return std::nullopt;
  const fs::path full = parent / p.filename();
  if (!isInside(full, fs::path(root_))) return std::nullopt;
  const fs::path rel = full.lexically_relative(fs::path(root_));
  std::string url = "/clips";
  for (const fs::path& part : rel) {
    const std::string s = part.string();
    if (s.empty() || s[0] == '.') return std::nullopt;
    url += "/" + percentEncode(s);
  }
  return url;
}

}  // namespace ppd::serve
