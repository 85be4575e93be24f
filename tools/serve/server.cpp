#include "server.hpp"

#include "api.hpp"
#include "clip_files.hpp"

#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"

#include <glib-unix.h>
#include <libsoup/soup.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace fs = std::filesystem;

namespace ppd::serve {

namespace {

constexpr const char* kResourcePrefix = "/org/ppd/viewer/";

// The page runs only its own script and style and talks only to this
// server: a name that slipped through as markup still could not run.
constexpr const char* kPagePolicy =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; media-src 'self'; "
    "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

struct Context {
  const diary::Diary* diary = nullptr;
  const ClipFolder* clips = nullptr;
  const DiaryApi* api = nullptr;
  bool loopback_only = false;  // bound to a loopback address: Host must say so too
  std::string bound_host;      // as a Host header spells it ("127.0.0.1", "[::1]")
};

void setText(SoupServerMessage* msg, guint status, const char* type, const std::string& body) {
  soup_server_message_set_status(msg, status, nullptr);
  soup_server_message_set_response(msg, type, SOUP_MEMORY_COPY, body.data(), body.size());
}

void setError(SoupServerMessage* msg, guint status, const std::string& why) {
  Json j = Json::object();
  j["error"] = why;
  setText(msg, status, "application/json; charset=utf-8", j.dump());
}

std::string contentTypeOfResource(const std::string& name) {
  const std::string ext = fs::path(name).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".js") return "text/javascript; charset=utf-8";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  return "application/octet-stream";
}

// A DNS-rebinding page reaches a loopback server under its own host name;
// a server bound to loopback answers only requests addressed to loopback.
bool hostAllowed(const Context& ctx, SoupServerMessage* msg) {
  if (!ctx.loopback_only) return true;
  const char* host = soup_message_headers_get_one(soup_server_message_get_request_headers(msg), "Host");
  if (!host) return true;  // HTTP/1.0 without Host: not a browser's request
  std::string name = host;
  if (!name.empty() && name[0] == '[') {
    const std::size_t close = name.find(']');
    name = close == std::string::npos ? name : name.substr(0, close + 1);
  } else if (const std::size_t colon = name.rfind(':'); colon != std::string::npos) {
    name = name.substr(0, colon);
  }
  return name == "localhost" || name == ctx.bound_host || name == "127.0.0.1" || name == "[::1]";
}

void serveResource(SoupServerMessage* msg, const std::string& name) {
  // One flat folder of known names: anything else is not ours.
  if (name.empty() || name[0] == '.' || name.find_first_not_of(
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-") != std::string::npos) {
    setError(msg, SOUP_STATUS_NOT_FOUND, "not found");
    return;
  }
  GBytes* data = g_resources_lookup_data((kResourcePrefix + name).c_str(), G_RESOURCE_LOOKUP_FLAGS_NONE, nullptr);
  if (!data) {
    setError(msg, SOUP_STATUS_NOT_FOUND, "not found");
    return;
  }
  SoupMessageHeaders* headers = soup_server_message_get_response_headers(msg);
  if (name == "index.html") soup_message_headers_replace(headers, "Content-Security-Policy", kPagePolicy);
  soup_message_headers_replace(headers, "Cache-Control", "no-cache");
  soup_message_headers_set_content_type(headers, contentTypeOfResource(name).c_str(), nullptr);
  soup_message_body_append_bytes(soup_server_message_get_response_body(msg), data);
  g_bytes_unref(data);
  soup_server_message_set_status(msg, SOUP_STATUS_OK, nullptr);
}

void serveClip(const Context& ctx, SoupServerMessage* msg, const std::string& encoded) {
  const ClipLookup found = ctx.clips->lookup(encoded);
  switch (found.refusal) {
    case ClipRefusal::Malformed:
      setError(msg, SOUP_STATUS_BAD_REQUEST, "bad percent-encoding in the clip's path");
      return;
    case ClipRefusal::Forbidden:
      setError(msg, SOUP_STATUS_FORBIDDEN, "a clip's path may not climb out of the clip folder");
      return;
    case ClipRefusal::NotFound:
      setError(msg, SOUP_STATUS_NOT_FOUND, "no such clip");
      return;
    case ClipRefusal::None:
      break;
  }
  // Opened without following a last symlink: the resolved path has none, so
  // one swapped in since the check is refused rather than followed.
  const int fd = open(found.file.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  struct stat st {};
  if (fd < 0 || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    if (fd >= 0) close(fd);
    setError(msg, SOUP_STATUS_NOT_FOUND, "no such clip");
    return;
  }
  GBytes* body = nullptr;
  if (st.st_size > 0) {
    // Mapped, not read: a clip costs address space, not memory.
    GMappedFile* mapped = g_mapped_file_new_from_fd(fd, FALSE, nullptr);
    if (mapped) {
      body = g_mapped_file_get_bytes(mapped);
      g_mapped_file_unref(mapped);
    }
  } else {
    body = g_bytes_new(nullptr, 0);
  }
  close(fd);
  if (!body) {
    setError(msg, SOUP_STATUS_INTERNAL_SERVER_ERROR, "cannot read the clip");
    return;
  }
  SoupMessageHeaders* headers = soup_server_message_get_response_headers(msg);
  soup_message_headers_set_content_type(headers, found.content_type.c_str(), nullptr);
  soup_message_headers_replace(headers, "Accept-Ranges", "bytes");
  // The clip recorder may rewrite a clip when a late event overlaps it.
  soup_message_headers_replace(headers, "Cache-Control", "no-cache");
  soup_message_body_append_bytes(soup_server_message_get_response_body(msg), body);
  g_bytes_unref(body);
  // A whole body with 200: libsoup answers a Range request from it with 206
  // (one range or multipart/byteranges) or 416, as browsers need to seek.
  soup_server_message_set_status(msg, SOUP_STATUS_OK, nullptr);
}

QueryParams queryParams(GHashTable* query) {
  QueryParams out;
  if (!query) return out;
  GHashTableIter it;
  gpointer key, value;
  g_hash_table_iter_init(&it, query);
  while (g_hash_table_iter_next(&it, &key, &value))
    out[static_cast<const char*>(key)] = value ? static_cast<const char*>(value) : "";
  return out;
}

void handle(SoupServer*, SoupServerMessage* msg, const char*, GHashTable* query, gpointer data) {
  const Context& ctx = *static_cast<const Context*>(data);
  SoupMessageHeaders* headers = soup_server_message_get_response_headers(msg);
  soup_message_headers_replace(headers, "X-Content-Type-Options", "nosniff");
  soup_message_headers_replace(headers, "Referrer-Policy", "no-referrer");
  soup_message_headers_replace(headers, "Cross-Origin-Resource-Policy", "same-origin");

  const std::string method = soup_server_message_get_method(msg);
  if (method != "GET" && method != "HEAD") {
    soup_message_headers_replace(headers, "Allow", "GET, HEAD");
    setError(msg, SOUP_STATUS_METHOD_NOT_ALLOWED, "the diary is read-only: GET and HEAD only");
    return;
  }
  if (!hostAllowed(ctx, msg)) {
    setError(msg, SOUP_STATUS_FORBIDDEN, "this server answers requests to a loopback address only");
    return;
  }
  // As it came, percent-encoded: decoding is the clip lookup's, per segment.
  const std::string path = g_uri_get_path(soup_server_message_get_uri(msg));
  try {
    if (path == "/" || path == "/index.html") {
      serveResource(msg, "index.html");
    } else if (path.rfind("/api/", 0) == 0) {
      const std::string body = ctx.api->get(path.substr(4), queryParams(query));
      soup_message_headers_replace(headers, "Cache-Control", "no-store");
      setText(msg, SOUP_STATUS_OK, "application/json; charset=utf-8", body);
    } else if (path.rfind("/clips/", 0) == 0) {
      serveClip(ctx, msg, path.substr(7));
    } else {
      serveResource(msg, path.substr(1));
    }
  } catch (const ApiError& e) {
    setError(msg, e.status(), e.what());
  } catch (const diary::DiaryError& e) {
    std::fprintf(stderr, "ppd-diary serve: %s\n", e.what());
    setError(msg, e.kind() == diary::DiaryError::Kind::Busy ? SOUP_STATUS_SERVICE_UNAVAILABLE
                                                            : SOUP_STATUS_INTERNAL_SERVER_ERROR,
             e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-diary serve: %s\n", e.what());
    setError(msg, SOUP_STATUS_INTERNAL_SERVER_ERROR, e.what());
  }
}

gboolean quit(gpointer loop) {
  g_main_loop_quit(static_cast<GMainLoop*>(loop));
  return G_SOURCE_CONTINUE;
}

}  // namespace

int serveDiary(const ServeOptions& o) {
  if (!fs::exists(o.diary)) {
    std::fprintf(stderr, "ppd-diary: no diary at %s\n", o.diary.c_str());
    return 1;
  }
  GInetAddress* address = g_inet_address_new_from_string(o.address.c_str());
  if (!address) {
    std::fprintf(stderr, "ppd-diary: --address takes an IP address (127.0.0.1, ::1, 0.0.0.0), not \"%s\"\n",
                 o.address.c_str());
    return 2;
  }
  const bool loopback = g_inet_address_get_is_loopback(address);
  const bool ipv6 = g_inet_address_get_family(address) == G_SOCKET_FAMILY_IPV6;

  const diary::Diary diary(o.diary, diary::Diary::Mode::ReadOnly);
  const fs::path diary_dir = fs::absolute(o.diary).parent_path();
  const std::string clips_dir = o.clips.empty() ? (diary_dir / "clips").string() : o.clips;
  const ClipFolder clips(clips_dir);
  const DiaryApi api(diary, clips, diary_dir.string());

  Context ctx;
  ctx.diary = &diary;
  ctx.clips = &clips;
  ctx.api = &api;
  ctx.loopback_only = loopback;
  ctx.bound_host = ipv6 ? "[" + o.address + "]" : o.address;

  SoupServer* server = soup_server_new("server-header", "ppd-diary", nullptr);
  soup_server_add_handler(server, nullptr, handle, &ctx, nullptr);
  GSocketAddress* socket_address = g_inet_socket_address_new(address, guint16(o.port));
  g_object_unref(address);
  GError* error = nullptr;
  const gboolean listening = soup_server_listen(server, socket_address, SoupServerListenOptions(0), &error);
  g_object_unref(socket_address);
  if (!listening) {
    std::fprintf(stderr, "ppd-diary: cannot listen on %s port %d: %s\n", o.address.c_str(), o.port, error->message);
    g_error_free(error);
    g_object_unref(server);
    return 1;
  }
  // The port actually bound (--port 0 asks the system for a free one).
  guint port = guint(o.port);
  GSList* uris = soup_server_get_uris(server);
  if (uris) port = guint(g_uri_get_port(static_cast<GUri*>(uris->data)));
  g_slist_free_full(uris, reinterpret_cast<GDestroyNotify>(g_uri_unref));

  std::printf("serving %s at http://%s:%u/\n", o.diary.c_str(), ctx.bound_host.c_str(), port);
  if (clips.exists())
    std::printf("clips from %s\n", clips.root().c_str());
  else
    std::printf("no clip folder at %s: events play no video (--clips DIR)\n", clips_dir.c_str());
  if (!loopback) std::printf("warning: listening on %s, not loopback: anyone who reaches it reads the diary\n",
                             o.address.c_str());
  std::fflush(stdout);

  GMainLoop* loop = g_main_loop_new(nullptr, FALSE);
  const guint sigint = g_unix_signal_add(SIGINT, quit, loop);
  const guint sigterm = g_unix_signal_add(SIGTERM, quit, loop);
  g_main_loop_run(loop);
  g_source_remove(sigint);
  g_source_remove(sigterm);
  soup_server_disconnect(server);
  g_object_unref(server);
  g_main_loop_unref(loop);
  return 0;
}

}  // namespace ppd::serve
