#include "server.hpp"

#include "access.hpp"
#include "api.hpp"
#include "clip_files.hpp"
#include "http_range.hpp"

#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"

#include <glib-unix.h>
#include <libsoup/soup.h>

#include <fcntl.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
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
  AccessPolicy access;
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
  // The range is answered here, and the header taken away so that libsoup
  // does not answer it again from the whole body.
  SoupMessageHeaders* request = soup_server_message_get_request_headers(msg);
  const std::string range_header = soup_message_headers_get_one(request, "Range")
                                       ? soup_message_headers_get_one(request, "Range") : "";
  soup_message_headers_remove(request, "Range");
  const std::uint64_t size = g_bytes_get_size(body);
  const RangeAnswer range = answerRange(range_header.empty() ? nullptr : range_header.c_str(), size);
  switch (range.kind) {
    case RangeAnswer::Kind::Whole:
      soup_message_body_append_bytes(soup_server_message_get_response_body(msg), body);
      soup_server_message_set_status(msg, SOUP_STATUS_OK, nullptr);
      break;
    case RangeAnswer::Kind::Partial: {
      GBytes* part = g_bytes_new_from_bytes(body, gsize(range.first), gsize(range.last - range.first + 1));
      soup_message_body_append_bytes(soup_server_message_get_response_body(msg), part);
      g_bytes_unref(part);
      soup_message_headers_set_content_range(headers, goffset(range.first), goffset(range.last), goffset(size));
      soup_server_message_set_status(msg, SOUP_STATUS_PARTIAL_CONTENT, nullptr);
      break;
    }
    case RangeAnswer::Kind::Unsatisfiable:
      soup_message_headers_replace(headers, "Content-Range", ("bytes */" + std::to_string(size)).c_str());
      setError(msg, SOUP_STATUS_REQUESTED_RANGE_NOT_SATISFIABLE,
               "one byte range within the clip's " + std::to_string(size) + " bytes");
      break;
  }
  g_bytes_unref(body);
}

// The API's parameters: everything but the access token.
QueryParams queryParams(GHashTable* query) {
  QueryParams out;
  if (!query) return out;
  GHashTableIter it;
  gpointer key, value;
  g_hash_table_iter_init(&it, query);
  while (g_hash_table_iter_next(&it, &key, &value))
    if (std::string(static_cast<const char*>(key)) != "token")
      out[static_cast<const char*>(key)] = value ? static_cast<const char*>(value) : "";
  return out;
}

// Host and token, as access.hpp says. False when the request was answered
// (refused, or sent on to the same page without the token in its URL).
bool admitted(const Context& ctx, SoupServerMessage* msg, GHashTable* query, const std::string& path) {
  SoupMessageHeaders* request = soup_server_message_get_request_headers(msg);
  if (!ctx.access.hostAllowed(soup_message_headers_get_one(request, "Host"))) {
    setError(msg, SOUP_STATUS_FORBIDDEN, "this server answers requests addressed to its own names only");
    return false;
  }
  if (!ctx.access.needsToken()) return true;
  const char* query_token = query ? static_cast<const char*>(g_hash_table_lookup(query, "token")) : nullptr;
  if (!ctx.access.tokenAccepted(query_token, soup_message_headers_get_one(request, "Authorization"),
                                soup_message_headers_get_one(request, "Cookie"))) {
    soup_message_headers_replace(soup_server_message_get_response_headers(msg), "WWW-Authenticate", "Bearer");
    setError(msg, SOUP_STATUS_UNAUTHORIZED,
             "this diary needs its access token: open the address ppd-diary serve printed (…/?token=…)");
    return false;
  }
  if (!query_token) return true;
  // The token came in the URL: from now on the cookie carries it, and the
  // page is shown at its address without it (out of the history and of
  // anything shared from the address bar).
  SoupMessageHeaders* headers = soup_server_message_get_response_headers(msg);
  soup_message_headers_append(headers, "Set-Cookie",
                              (std::string(AccessPolicy::kCookie) + "=" + ctx.access.token() +
                               "; Path=/; HttpOnly; SameSite=Strict").c_str());
  if (path == "/" || path == "/index.html") {
    soup_message_headers_replace(headers, "Location", "/");
    setText(msg, SOUP_STATUS_SEE_OTHER, "text/plain; charset=utf-8", "see /\n");
    return false;
  }
  return true;
}

constexpr const char* kMarksPath = "/api/marks";
constexpr std::size_t kMaxMarkBytes = 4096;

// Why a write must be refused as another site's, or "". A page elsewhere
// can make the browser POST here (a form, or fetch in no-cors mode) with
// the user's cookie, but it cannot add a header of its own without a CORS
// preflight this server never answers, and the browser says where the
// request comes from: the page's own header is required, and an Origin or
// Sec-Fetch-Site that names another site refuses it.
std::string crossSiteRefusal(const Context& ctx, SoupServerMessage* msg) {
  SoupMessageHeaders* request = soup_server_message_get_request_headers(msg);
  const char* fetch_site = soup_message_headers_get_one(request, "Sec-Fetch-Site");
  if (fetch_site && std::string(fetch_site) != "same-origin")
    return "a mark comes from the viewer's own page (Sec-Fetch-Site: " + std::string(fetch_site) + ")";
  const char* origin = soup_message_headers_get_one(request, "Origin");
  if (origin) {
    // "http://HOST[:PORT]": the Host the request was sent to (already checked).
    const char* host = soup_message_headers_get_one(request, "Host");
    if (!host || g_ascii_strcasecmp(origin, ("http://" + std::string(host)).c_str()) != 0)
      return "a mark comes from the viewer's own page, not from " + std::string(origin);
  }
  const char* mine = soup_message_headers_get_one(request, "X-PPD-Viewer");
  if (!mine || std::string(mine) != "mark")
    return "a mark needs the viewer's header (X-PPD-Viewer: mark)";
  const char* type = soup_message_headers_get_one(request, "Content-Type");
  if (!type || std::string(type).rfind("application/json", 0) != 0) return "a mark is sent as application/json";
  return "";
}

void handle(SoupServer*, SoupServerMessage* msg, const char*, GHashTable* query, gpointer data) {
  const Context& ctx = *static_cast<const Context*>(data);
  SoupMessageHeaders* headers = soup_server_message_get_response_headers(msg);
  soup_message_headers_replace(headers, "X-Content-Type-Options", "nosniff");
  soup_message_headers_replace(headers, "Referrer-Policy", "no-referrer");
  soup_message_headers_replace(headers, "Cross-Origin-Resource-Policy", "same-origin");
  // One request a connection. libsoup 3.2 never notices a keep-alive
  // connection that the client closed (it stays in CLOSE-WAIT, a descriptor
  // lost each time, fixed in 3.3); closing after every answer costs a local
  // viewer one handshake a request and can never run out of descriptors.
  soup_message_headers_replace(headers, "Connection", "close");

  const std::string method = soup_server_message_get_method(msg);
  // As it came, percent-encoded: decoding is the clip lookup's, per segment.
  const std::string path = g_uri_get_path(soup_server_message_get_uri(msg));
  // The driver's marks are the one thing the page writes, and only there.
  const bool marks = path == kMarksPath;
  if (method != "GET" && method != "HEAD" && !(marks && method == "POST")) {
    soup_message_headers_replace(headers, "Allow", marks ? "GET, HEAD, POST" : "GET, HEAD");
    setError(msg, SOUP_STATUS_METHOD_NOT_ALLOWED,
             marks ? "marks are read with GET and written with POST"
                   : "the diary is read-only here: GET and HEAD only (marks: POST /api/marks)");
    return;
  }
  if (!admitted(ctx, msg, query, path)) return;
  try {
    if (method == "POST") {
      const std::string why = crossSiteRefusal(ctx, msg);
      if (!why.empty()) {
        setError(msg, SOUP_STATUS_FORBIDDEN, why);
        return;
      }
      SoupMessageBody* request_body = soup_server_message_get_request_body(msg);
      if (request_body->length > gint64(kMaxMarkBytes)) {
        setError(msg, SOUP_STATUS_REQUEST_ENTITY_TOO_LARGE, "a mark is a small JSON object");
        return;
      }
      GBytes* bytes = soup_message_body_flatten(request_body);
      gsize size = 0;
      const char* data = static_cast<const char*>(g_bytes_get_data(bytes, &size));
      const std::string text(data ? data : "", size);
      g_bytes_unref(bytes);
      const std::string answer = ctx.api->postMark(text);
      soup_message_headers_replace(headers, "Cache-Control", "no-store");
      setText(msg, SOUP_STATUS_OK, "application/json; charset=utf-8", answer);
    } else if (path == "/" || path == "/index.html") {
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
    const diary::DiaryError::Kind kind = e.kind();
    setError(msg, kind == diary::DiaryError::Kind::Busy       ? SOUP_STATUS_SERVICE_UNAVAILABLE
                  : kind == diary::DiaryError::Kind::ReadOnly ? SOUP_STATUS_FORBIDDEN
                                                              : SOUP_STATUS_INTERNAL_SERVER_ERROR,
             kind == diary::DiaryError::Kind::ReadOnly
                 ? std::string("this server may not write the diary (a read-only file or folder), so marks "
                               "cannot be kept: ") + e.what()
                 : std::string(e.what()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-diary serve: %s\n", e.what());
    setError(msg, SOUP_STATUS_INTERNAL_SERVER_ERROR, e.what());
  }
}

gboolean quit(gpointer loop) {
  g_main_loop_quit(static_cast<GMainLoop*>(loop));
  return G_SOURCE_CONTINUE;
}

// As a Host header spells an address: IPv6 in brackets.
std::string hostSpelling(GInetAddress* address) {
  gchar* text = g_inet_address_to_string(address);
  std::string out = text;
  g_free(text);
  return g_inet_address_get_family(address) == G_SOCKET_FAMILY_IPV6 ? "[" + out + "]" : out;
}

// The names a request to this server may carry in Host: loopback's, the
// address it listens on (every interface's when it listens on all), this
// machine's name, and what the user added.
void allowOwnNames(AccessPolicy& access, GInetAddress* bound, const std::vector<std::string>& extra) {
  for (const char* name : {"localhost", "127.0.0.1", "[::1]"}) access.allowHost(name);
  access.allowHost(hostSpelling(bound));
  for (const std::string& name : extra) access.allowHost(name);
  if (g_inet_address_get_is_loopback(bound)) return;
  const std::string host = g_get_host_name();
  access.allowHost(host);
  access.allowHost(host + ".local");
  if (!g_inet_address_get_is_any(bound)) return;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return;
  for (const ifaddrs* a = list; a; a = a->ifa_next) {
    if (!a->ifa_addr || (a->ifa_addr->sa_family != AF_INET && a->ifa_addr->sa_family != AF_INET6)) continue;
    GSocketAddress* sa = g_socket_address_new_from_native(a->ifa_addr,
        a->ifa_addr->sa_family == AF_INET ? sizeof(sockaddr_in) : sizeof(sockaddr_in6));
    if (!sa) continue;
    access.allowHost(hostSpelling(g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(sa))));
    g_object_unref(sa);
  }
  freeifaddrs(list);
}

// The token a server off loopback asks for: the one kept in `file` (made
// there, readable by its owner only, when it does not exist yet), or a new
// one for this run. "" and an error message when the file cannot serve.
std::string accessToken(const std::string& file, std::string* error) {
  if (file.empty()) return newToken();
  if (fs::exists(file)) {
    std::ifstream in(file);
    std::string token;
    std::getline(in, token);
    while (!token.empty() && (token.back() == '\r' || token.back() == ' ')) token.pop_back();
    if (token.size() < 16 || token.find_first_of(" ;,\t") != std::string::npos) {
      *error = "the token in " + file + " is shorter than 16 characters or has spaces, ';' or ','";
      return "";
    }
    return token;
  }
  const std::string token = newToken();
  const int fd = open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  const std::string line = token + "\n";
  if (fd < 0 || write(fd, line.data(), line.size()) != ssize_t(line.size())) {
    if (fd >= 0) close(fd);
    *error = "cannot write the token to " + file;
    return "";
  }
  close(fd);
  return token;
}

// A listening socket with room for a burst of connections: GSocket's own
// backlog is 10, and a page that opens many at once (or many pages) then
// sees connections time out.
GSocket* listeningSocket(GInetAddress* address, int port, GError** error) {
  GSocket* socket = g_socket_new(g_inet_address_get_family(address), G_SOCKET_TYPE_STREAM,
                                 G_SOCKET_PROTOCOL_TCP, error);
  if (!socket) return nullptr;
  g_socket_set_listen_backlog(socket, 4096);  // the kernel caps it at net.core.somaxconn
  GSocketAddress* socket_address = g_inet_socket_address_new(address, guint16(port));
  const gboolean ok = g_socket_bind(socket, socket_address, TRUE, error) && g_socket_listen(socket, error);
  g_object_unref(socket_address);
  if (!ok) {
    g_object_unref(socket);
    return nullptr;
  }
  return socket;
}

// Every open connection is a descriptor: take all the system allows.
void raiseDescriptorLimit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    setrlimit(RLIMIT_NOFILE, &limit);
  }
}

}  // namespace

int serveDiary(const ServeOptions& o) {
  if (!diary::Diary::isServerLocation(o.diary) && !fs::exists(o.diary)) {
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
  const bool every_interface = g_inet_address_get_is_any(address);

  const diary::Diary diary(o.diary, diary::Diary::Mode::ReadOnly);
  // A diary on a server has no folder: its clips are under the current one.
  const fs::path diary_dir =
      diary::Diary::isServerLocation(o.diary) ? fs::current_path() : fs::absolute(o.diary).parent_path();
  const std::string clips_dir = o.clips.empty() ? (diary_dir / "clips").string() : o.clips;
  const ClipFolder clips(clips_dir);
  const DiaryApi api(diary, clips, diary_dir.string());

  Context ctx;
  ctx.diary = &diary;
  ctx.clips = &clips;
  ctx.api = &api;
  allowOwnNames(ctx.access, address, o.allow_hosts);
  if (!loopback || !o.token_file.empty()) {
    std::string error;
    const std::string token = accessToken(o.token_file, &error);
    if (token.empty()) {
      std::fprintf(stderr, "ppd-diary: %s\n", error.c_str());
      g_object_unref(address);
      return 1;
    }
    ctx.access.requireToken(token);
  }
  raiseDescriptorLimit();

  SoupServer* server = soup_server_new("server-header", "ppd-diary", nullptr);
  soup_server_add_handler(server, nullptr, handle, &ctx, nullptr);
  GError* error = nullptr;
  GSocket* socket = listeningSocket(address, o.port, &error);
  const std::string bound_host = hostSpelling(address);
  g_object_unref(address);
  const gboolean listening = socket && soup_server_listen_socket(server, socket, SoupServerListenOptions(0), &error);
  if (socket) g_object_unref(socket);
  if (!listening) {
    std::fprintf(stderr, "ppd-diary: cannot listen on %s port %d: %s\n", o.address.c_str(), o.port,
                 error ? error->message : "unknown error");
    if (error) g_error_free(error);
    g_object_unref(server);
    return 1;
  }
  // The port actually bound (--port 0 asks the system for a free one).
  guint port = guint(o.port);
  GSList* uris = soup_server_get_uris(server);
  if (uris) port = guint(g_uri_get_port(static_cast<GUri*>(uris->data)));
  g_slist_free_full(uris, reinterpret_cast<GDestroyNotify>(g_uri_unref));

  std::printf("serving %s at http://%s:%u/\n", o.diary.c_str(), bound_host.c_str(), port);
  if (clips.exists())
    std::printf("clips from %s\n", clips.root().c_str());
  else
    std::printf("no clip folder at %s: events play no video (--clips DIR)\n", clips_dir.c_str());
  if (ctx.access.needsToken()) {
    const std::string host = every_interface ? g_get_host_name() : bound_host;
    std::printf("open http://%s:%u/?token=%s\n", host.c_str(), port, ctx.access.token().c_str());
    if (o.token_file.empty())
      std::printf("(every request needs that token; a new one each run, --token-file FILE keeps one)\n");
    else
      std::printf("(every request needs that token, kept in %s)\n", o.token_file.c_str());
  }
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
