// ppd-diary serve over real HTTP: the process is started as a user would
// (PPD_DIARY), and every request is written byte for byte on a raw socket,
// so that no client library tidies a hostile path ("..", "%2e%2e", "%2f")
// before the server sees it. What is checked: loopback binding, the page
// from the binary, the API against lib/diary's own queries, hostile names
// returned verbatim and inert SQL, clips with Range and their types, and
// every way out of the clip folder refused; and what an attacker or a busy
// page throws at it: thousands of ranges, numbers past 2^64, connections
// opened and dropped by the thousand, a foreign Host, no access token. The
// server runs with G_DEBUG=fatal-criticals, so a GLib critical is a crash.
#include "serve/access.hpp"
#include "serve/clip_files.hpp"
#include "serve/http_range.hpp"

#include "diary_samples.hpp"
#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

using namespace ppd;
using namespace ppd::diary;
namespace fs = std::filesystem;

namespace {

using ppd::test::kSecond;
using ppd::test::kStart;
const char* const kScriptName = "<script>window.__ppdInjected=1</script>";
const char* const kQuoteName = "x' OR '1'='1";
const std::string kSecret = "SECRET-OUTSIDE-THE-CLIP-FOLDER";

struct Response {
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
  bool connected = false;
};

// One request on a fresh connection; `raw` is sent as it is.
Response rawRequest(const std::string& address, int port, const std::string& raw) {
  Response r;
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(uint16_t(port));
  inet_pton(AF_INET, address.c_str(), &sa.sin_addr);
  if (connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0) {
    close(fd);
    return r;
  }
  r.connected = true;
  std::size_t sent = 0;
  while (sent < raw.size()) {
    const ssize_t n = send(fd, raw.data() + sent, raw.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += std::size_t(n);
  }
  std::string text;
  char buf[65536];
  // "Connection: close": the server ends the response by closing.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    text.append(buf, std::size_t(n));
  }
  close(fd);
  const std::size_t end = text.find("\r\n\r\n");
  if (end == std::string::npos) return r;
  const std::string head = text.substr(0, end);
  r.body = text.substr(end + 4);
  std::size_t line_end = head.find("\r\n");
  const std::string status_line = head.substr(0, line_end);
  if (status_line.size() >= 12) r.status = std::atoi(status_line.substr(9, 3).c_str());
  while (line_end != std::string::npos) {
    const std::size_t next = head.find("\r\n", line_end + 2);
    const std::string line = head.substr(line_end + 2, next == std::string::npos ? std::string::npos : next - line_end - 2);
    const std::size_t colon = line.find(':');
    if (colon != std::string::npos) {
      std::string name = line.substr(0, colon);
      for (char& c : name) c = char(std::tolower(static_cast<unsigned char>(c)));
      std::string value = line.substr(colon + 1);
      value.erase(0, value.find_first_not_of(' '));
      r.headers[name] = value;
    }
    line_end = next;
  }
  return r;
}

Response get(int port, const std::string& target, const std::string& extra_headers = "",
             const std::string& method = "GET", const std::string& address = "127.0.0.1") {
  return rawRequest(address, port,
                    method + " " + target + " HTTP/1.1\r\nHost: " + address + ":" + std::to_string(port) +
                        "\r\nConnection: close\r\n" + extra_headers + "\r\n");
}

void writeFile(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << bytes;
}

// Bytes that differ at every offset, so a wrong range shows.
std::string pattern(std::size_t n) {
  std::string s(n, '\0');
  for (std::size_t i = 0; i < n; i++) s[i] = char((i * 7 + i / 256) & 0xff);
  return s;
}

Event makeEvent(int64_t drive, uint64_t id, const std::string& type, double start, double end, double speed,
                double x, double z) {
  Event e = ppd::test::makeEvent(drive, id, type, start, end, speed, x, z);
  e.confidence = 0.8;
  return e;
}

// A diary with two drives, hostile names, clips inside and outside the clip
// folder, and the traps: a secret beside the folder, symlinks out of it.
class ServeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new ppd::test::TempDir("ppd-serve-test");
    dir_ = new fs::path(folder_->path());
    const fs::path& d = *dir_;
    {
      Diary diary((d / "diary.db").string());
      DriveInfo info;
      info.source_uri = "file:///drive.mp4";
      info.start_wall_ns = kStart;
      info.wall_clock = "reference";
      const int64_t one = diary.beginDrive(info);
      for (int i = 0; i <= 120; i++)
        diary.addSample(one, {i * 0.5, 0, i * 0.5 * 10, 0, 10, i * 0.5 * 10, 0});
      diary.setTotals(one, {60, 600, 0});
      diary.putEvent(makeEvent(one, 1, "overtake", 10, 16, 15, 0, 100));
      Event stop = makeEvent(one, 2, "sudden-stop-pedestrian", 30, 33, 8, 0, 300);
      stop.cause = "pedestrian";
      stop.stop_distance = 9.5;
      stop.actors = {7};
      Track walker;
      walker.track_id = 7;
      walker.object_class = "pedestrian";
      walker.vehicle_type = "none";
      walker.samples = {{29, 3, 310}, {30, 2, 310}, {31, 1, 310}};
      diary.putEvent(stop, {walker});
      diary.putEvent(makeEvent(one, 3, kScriptName, 40, 42, 20, 0, 400));
      diary.putEvent(makeEvent(one, 4, kQuoteName, 44, 46, 5, 0, 440));
      diary.addClip(one, 1, {"clips/event-1.webm", 5 * kSecond, 21 * kSecond});
      diary.addClip(one, 2, {(d / "clips" / "sub" / "event 2.mp4").string(), 25 * kSecond, 38 * kSecond});
      diary.addClip(one, 3, {"secret.webm", 35 * kSecond, 45 * kSecond});  // beside the folder: not served
      info.start_wall_ns = kStart + 3600 * kSecond;
      info.vehicle = "van-7";  // a fleet's car; the first drive names none
      const int64_t two = diary.beginDrive(info);
      diary.addSample(two, {0, 0, 0, 0, 0, 0, 0});
      diary.setTotals(two, {30, 100, 10});
      diary.putEvent(makeEvent(two, 1, "overtake", 5, 9, 25, 0, 50));
      diary.putEvent(makeEvent(two, 2, "sudden-stop-vehicle", 20, 24, 12, 0, 80));
    }
    webm_ = new std::string(pattern(10000));
    writeFile(d / "clips" / "event-1.webm", *webm_);
    writeFile(d / "clips" / "sub" / "event 2.mp4", pattern(3000));
    writeFile(d / "clips" / ".hidden.webm", kSecret);
    writeFile(d / "clips" / "notes.txt", kSecret);
    writeFile(d / "secret.webm", kSecret);
    fs::create_symlink(d / "secret.webm", d / "clips" / "escape.webm");
    fs::create_symlink(d, d / "clips" / "escape-dir");
    fs::create_symlink("event-1.webm", d / "clips" / "alias.webm");  // inside: fine
    // A GLib critical (libsoup's, on a range it cannot represent) aborts.
    setenv("G_DEBUG", "fatal-criticals", 1);
    server_ = new Server(start({"--clips", (d / "clips").string()}));
  }

  static void TearDownTestSuite() {
    stop(*server_);
    EXPECT_EQ(server_->exit_status, 0) << "the server should stop cleanly on SIGTERM";
    delete server_;
    delete dir_;
    delete folder_;
    delete webm_;
  }

  struct Server {
    pid_t pid = -1;
    int port = 0;
    std::string url;
    std::string token;  // from "open http://...?token=T", when it asks for one
    int exit_status = -1;
  };

  // Starts `ppd-diary serve DIARY --port 0 ARGS...` and reads where it
  // listens (and, with `wants_token`, the token it prints).
  static Server start(const std::vector<std::string>& args, bool wants_token = false) {
    Server s;
    const char* tool = std::getenv("PPD_DIARY");
    EXPECT_NE(tool, nullptr) << "PPD_DIARY (the ppd-diary tool) is not set";
    if (!tool) return s;
    int out[2];
    EXPECT_EQ(pipe2(out, O_CLOEXEC), 0);
    std::vector<std::string> argv = {tool, "serve", (*dir_ / "diary.db").string(), "--port", "0"};
    argv.insert(argv.end(), args.begin(), args.end());
    s.pid = fork();
    if (s.pid == 0) {
      dup2(out[1], 1);
      std::vector<char*> cargv;
      for (std::string& a : argv) cargv.push_back(a.data());
      cargv.push_back(nullptr);
      execv(tool, cargv.data());
      _exit(127);
    }
    close(out[1]);
    std::string text;
    // "... at http://ADDRESS:PORT/" once it listens.
    auto parsed = [&text, &s, wants_token]() {
      if (wants_token) {
        const std::size_t t = text.find("?token=");
        const std::size_t end = t == std::string::npos ? t : text.find('\n', t);
        if (end == std::string::npos) return false;
        s.token = text.substr(t + 7, end - t - 7);
      }
      const std::size_t at = text.find("at http://");
      if (at == std::string::npos) return false;
      const std::size_t colon = text.find(':', at + 10), slash = text.find('/', at + 10);
      if (colon == std::string::npos || slash == std::string::npos || slash < colon) return false;
      s.url = text.substr(at, slash + 1 - at);
      s.port = std::atoi(text.substr(colon + 1, slash - colon - 1).c_str());
      return s.port > 0;
    };
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!parsed() && std::chrono::steady_clock::now() < deadline) {
      pollfd p{out[0], POLLIN, 0};
      if (poll(&p, 1, 200) <= 0) continue;
      char buf[512];
      const ssize_t n = read(out[0], buf, sizeof buf);
      if (n <= 0) break;
      text.append(buf, std::size_t(n));
    }
    close(out[0]);
    EXPECT_GT(s.port, 0) << "ppd-diary serve printed: " << text;
    return s;
  }

  static bool running(const Server& s) { return s.pid > 0 && waitpid(s.pid, nullptr, WNOHANG) == 0; }

  // The server process's descriptors and its peak resident memory.
  static int descriptors(const Server& s) {
    const fs::directory_iterator fds("/proc/" + std::to_string(s.pid) + "/fd");
    return int(std::distance(fs::begin(fds), fs::end(fds)));
  }
  static long peakKiB(const Server& s) {
    std::ifstream status("/proc/" + std::to_string(s.pid) + "/status");
    std::string line;
    while (std::getline(status, line))
      if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
    return -1;
  }

  static void stop(Server& s) {
    if (s.pid <= 0) return;
    kill(s.pid, SIGTERM);
    int status = 0;
    waitpid(s.pid, &status, 0);
    s.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    s.pid = -1;
  }

  static int port() { return server_->port; }
  static Diary diary() { return Diary((*dir_ / "diary.db").string(), Diary::Mode::ReadOnly); }

  static ppd::test::TempDir* folder_;
  static fs::path* dir_;
  static std::string* webm_;
  static Server* server_;
};

ppd::test::TempDir* ServeTest::folder_ = nullptr;
fs::path* ServeTest::dir_ = nullptr;
std::string* ServeTest::webm_ = nullptr;
ServeTest::Server* ServeTest::server_ = nullptr;

std::vector<std::pair<int64_t, uint64_t>> eventKeys(const Json& list) {
  std::vector<std::pair<int64_t, uint64_t>> out;
  for (const Json& e : list.asArray())
    out.emplace_back(int64_t(e.find("drive")->asNumber()), uint64_t(e.find("id")->asNumber()));
  return out;
}

std::vector<std::pair<int64_t, uint64_t>> eventKeys(const std::vector<Event>& list) {
  std::vector<std::pair<int64_t, uint64_t>> out;
  for (const Event& e : list) out.emplace_back(e.drive_id, e.event_id);
  return out;
}

// Is the socket listening on exactly this IPv4 address and port?
bool listeningOn(const std::string& hex_address, int port) {
  std::ifstream tcp("/proc/net/tcp");
  char want[32];
  std::snprintf(want, sizeof want, "%s:%04X", hex_address.c_str(), port);
  std::string line;
  while (std::getline(tcp, line))
    if (line.find(want) != std::string::npos && line.find(" 0A ") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_F(ServeTest, ListensOnLoopbackOnlyUnlessTold) {
  EXPECT_EQ(server_->url.rfind("at http://127.0.0.1:", 0), 0u) << server_->url;
  EXPECT_TRUE(listeningOn("0100007F", port())) << "not listening on 127.0.0.1:" << port();
  EXPECT_FALSE(listeningOn("00000000", port())) << "listening on every interface";
  // Another loopback address of this machine does not reach it.
  EXPECT_FALSE(get(port(), "/api/drives", "", "GET", "127.0.0.2").connected);
  EXPECT_EQ(get(port(), "/api/drives").status, 200);

  Server other = start({"--address", "127.0.0.2", "--clips", (*dir_ / "clips").string()});
  ASSERT_GT(other.port, 0);
  EXPECT_NE(other.url.find("127.0.0.2"), std::string::npos);
  EXPECT_EQ(get(other.port, "/api/drives", "", "GET", "127.0.0.2").status, 200);
  EXPECT_FALSE(get(other.port, "/api/drives").connected);
  stop(other);
  EXPECT_EQ(other.exit_status, 0);
}

TEST_F(ServeTest, ThePageComesFromTheBinaryWithAStrictPolicy) {
  Response page = get(port(), "/");
  ASSERT_EQ(page.status, 200);
  EXPECT_EQ(page.headers.at("content-type"), "text/html; charset=utf-8");
  EXPECT_NE(page.body.find("viewer.js"), std::string::npos);
  const std::string policy = page.headers["content-security-policy"];
  EXPECT_NE(policy.find("script-src 'self'"), std::string::npos) << policy;
  EXPECT_EQ(policy.find("unsafe-inline"), std::string::npos) << policy;
  EXPECT_EQ(page.headers["x-content-type-options"], "nosniff");
  Response script = get(port(), "/viewer.js");
  ASSERT_EQ(script.status, 200);
  EXPECT_EQ(script.headers.at("content-type"), "text/javascript; charset=utf-8");
  // The page writes data as text only: none of the ways to parse it as markup.
  for (const char* sink : {"innerHTML", "outerHTML", "insertAdjacentHTML", "document.write", "eval("})
    EXPECT_EQ(script.body.find(sink), std::string::npos) << "viewer.js uses " << sink;
  EXPECT_EQ(get(port(), "/viewer.css").headers["content-type"], "text/css; charset=utf-8");
  EXPECT_EQ(get(port(), "/missing.js").status, 404);
  EXPECT_EQ(get(port(), "/viewer.gresource.xml").status, 404);
}

TEST_F(ServeTest, EventsApiAppliesTheSearchFiltersAsTheLibraryDoes) {
  const Diary d = diary();
  auto api = [](const std::string& query) {
    Response r = get(port(), "/api/events" + query);
    EXPECT_EQ(r.status, 200) << query << ": " << r.body;
    EXPECT_EQ(r.headers["content-type"], "application/json; charset=utf-8");
    return Json::parse(r.body);
  };
  EXPECT_EQ(eventKeys(api("")), eventKeys(d.events()));
  EventFilter type;
  type.type = "overtake";
  EXPECT_EQ(eventKeys(api("?type=overtake")), eventKeys(d.events(type)));
  EXPECT_EQ(eventKeys(api("?type=overtake")).size(), 2u);
  EventFilter speed;
  speed.min_speed = 50 / 3.6;
  EXPECT_EQ(eventKeys(api("?min_speed=50")), eventKeys(d.events(speed)));
  EventFilter drive;
  drive.drive_id = 2;
  EXPECT_EQ(eventKeys(api("?drive=2")), eventKeys(d.events(drive)));
  EventFilter vehicle;
  vehicle.vehicle = "van-7";
  EXPECT_EQ(eventKeys(api("?vehicle=van-7")), eventKeys(d.events(vehicle)));
  EXPECT_EQ(eventKeys(api("?vehicle=van-7")).size(), 2u);
  EXPECT_TRUE(eventKeys(api("?vehicle=van-8")).empty());
  EventFilter time;
  time.from_wall_ns = kStart + 3000 * kSecond;
  time.to_wall_ns = kStart + 3610 * kSecond;
  EXPECT_EQ(eventKeys(api("?from=" + std::to_string(kStart / kSecond + 3000) +
                          "&to=" + std::to_string(kStart / kSecond + 3610))),
            eventKeys(d.events(time)));
  EXPECT_EQ(eventKeys(api("?from=" + std::to_string(kStart / kSecond + 3000))).size(), 2u);
  EventFilter near;
  near.near = Place{0, 300, 5};
  EXPECT_EQ(eventKeys(api("?near=0,300&radius=5")), eventKeys(d.events(near)));
  // Empty form fields are no filter.
  EXPECT_EQ(eventKeys(api("?type=&min_speed=&drive=&vehicle=&from=&to=&q=")), eventKeys(d.events()));
  // Text search: type, cause, id.
  EXPECT_EQ(eventKeys(api("?q=PEDESTRIAN")), (std::vector<std::pair<int64_t, uint64_t>>{{1, 2}}));
  EXPECT_EQ(eventKeys(api("?q=stop&drive=2")), (std::vector<std::pair<int64_t, uint64_t>>{{2, 2}}));
  EXPECT_EQ(eventKeys(api("?q=%231&type=overtake")).size(), 2u);

  EXPECT_EQ(get(port(), "/api/events?min_speed=fast").status, 400);
  EXPECT_EQ(get(port(), "/api/events?radius=5").status, 400);
  EXPECT_EQ(get(port(), "/api/nothing").status, 404);
  EXPECT_EQ(get(port(), "/api/drives/9/trajectory").status, 404);
  EXPECT_EQ(get(port(), "/api/drives/1/events/99").status, 404);
}

TEST_F(ServeTest, DrivesTrajectorySummaryAndOneEventsDetails) {
  const Json drives = Json::parse(get(port(), "/api/drives").body);
  ASSERT_EQ(drives.asArray().size(), 2u);
  EXPECT_EQ(drives.asArray()[0].find("events")->asNumber(), 4);
  EXPECT_EQ(drives.asArray()[0].find("wall_start")->asString(), isoUtc(kStart));
  EXPECT_TRUE(drives.asArray()[0].find("vehicle")->isNull());
  EXPECT_EQ(drives.asArray()[1].find("vehicle")->asString(), "van-7");
  EXPECT_TRUE(drives.asArray()[1].find("driver")->isNull());

  const Json traj = Json::parse(get(port(), "/api/drives/1/trajectory").body);
  ASSERT_EQ(traj.find("t")->asArray().size(), 121u);
  EXPECT_DOUBLE_EQ(traj.find("t")->asArray()[10].asNumber(), 5.0);
  EXPECT_DOUBLE_EQ(traj.find("z")->asArray()[10].asNumber(), 50.0);
  EXPECT_DOUBLE_EQ(traj.find("speed")->asArray()[10].asNumber(), 10.0);

  const Json summary = Json::parse(get(port(), "/api/summary?drive=2").body);
  EXPECT_EQ(summary.find("events")->asNumber(), 2);
  EXPECT_DOUBLE_EQ(summary.find("driving")->asNumber(), 20.0);
  EXPECT_DOUBLE_EQ(summary.find("per_100km")->asNumber(), 2 / (100 / 100000.0));
  EXPECT_EQ(Json::parse(get(port(), "/api/summary").body).find("events")->asNumber(), 6);

  Response one = get(port(), "/api/drives/1/events/2");
  ASSERT_EQ(one.status, 200) << one.body;
  const Json e = Json::parse(one.body);
  EXPECT_EQ(e.find("cause")->asString(), "pedestrian");
  EXPECT_DOUBLE_EQ(e.find("stop_distance")->asNumber(), 9.5);
  ASSERT_EQ(e.find("tracks")->asArray().size(), 1u);
  EXPECT_EQ(e.find("tracks")->asArray()[0].find("class")->asString(), "pedestrian");
  // The absolute clip path inside the folder, as a URL under /clips/.
  EXPECT_EQ(e.find("clips")->asArray()[0].find("url")->asString(), "/clips/sub/event%202.mp4");
  const Json first = Json::parse(get(port(), "/api/drives/1/events/1").body);
  EXPECT_EQ(first.find("clips")->asArray()[0].find("url")->asString(), "/clips/event-1.webm");
  // A clip recorded outside the clip folder has no URL.
  const Json outside = Json::parse(get(port(), "/api/drives/1/events/3").body);
  EXPECT_TRUE(outside.find("clips")->asArray()[0].find("url")->isNull());
}

TEST_F(ServeTest, HostileNamesComeBackVerbatimAndParametersStayData) {
  Response script = get(port(), "/api/events?type=%3Cscript%3Ewindow.__ppdInjected%3D1%3C%2Fscript%3E");
  ASSERT_EQ(script.status, 200);
  const Json list = Json::parse(script.body);
  ASSERT_EQ(list.asArray().size(), 1u);
  EXPECT_EQ(list.asArray()[0].find("type")->asString(), kScriptName);
  // SQL in a parameter matches only the event literally named so.
  const Json quote = Json::parse(get(port(), "/api/events?type=x%27%20OR%20%271%27%3D%271").body);
  ASSERT_EQ(quote.asArray().size(), 1u);
  EXPECT_EQ(quote.asArray()[0].find("type")->asString(), kQuoteName);
  EXPECT_EQ(Json::parse(get(port(), "/api/events?type=overtake%27%20OR%201%3D1--").body).asArray().size(), 0u);
  EXPECT_EQ(get(port(), "/api/drives/1%20OR%201=1/trajectory").status, 404);
  EXPECT_EQ(get(port(), "/api/events?drive=1%20OR%201").status, 400);
  EXPECT_EQ(diary().check(), "ok");
}

TEST_F(ServeTest, ClipsAreServedWithRangesAndTheirVideoTypes) {
  const std::string& file = *webm_;
  Response whole = get(port(), "/clips/event-1.webm");
  ASSERT_EQ(whole.status, 200);
  EXPECT_EQ(whole.headers["content-type"], "video/webm");
  EXPECT_EQ(whole.headers["accept-ranges"], "bytes");
  EXPECT_EQ(whole.headers["content-length"], std::to_string(file.size()));
  EXPECT_EQ(whole.body, file);

  Response part = get(port(), "/clips/event-1.webm", "Range: bytes=100-1099\r\n");
  ASSERT_EQ(part.status, 206);
  EXPECT_EQ(part.headers["content-range"], "bytes 100-1099/" + std::to_string(file.size()));
  EXPECT_EQ(part.body, file.substr(100, 1000));
  EXPECT_EQ(part.headers["content-type"], "video/webm");

  Response open = get(port(), "/clips/event-1.webm", "Range: bytes=9000-\r\n");
  ASSERT_EQ(open.status, 206);
  EXPECT_EQ(open.body, file.substr(9000));
  Response suffix = get(port(), "/clips/event-1.webm", "Range: bytes=-16\r\n");
  ASSERT_EQ(suffix.status, 206);
  EXPECT_EQ(suffix.body, file.substr(file.size() - 16));
  EXPECT_EQ(get(port(), "/clips/event-1.webm", "Range: bytes=20000-\r\n").status, 416);

  Response head = get(port(), "/clips/event-1.webm", "", "HEAD");
  EXPECT_EQ(head.status, 200);
  EXPECT_EQ(head.headers["content-length"], std::to_string(file.size()));
  EXPECT_TRUE(head.body.empty());

  Response mp4 = get(port(), "/clips/sub/event%202.mp4", "Range: bytes=0-9\r\n");
  EXPECT_EQ(mp4.status, 206);
  EXPECT_EQ(mp4.headers["content-type"], "video/mp4");
  // A symlink whose target is inside the folder is the same file.
  EXPECT_EQ(get(port(), "/clips/alias.webm").body, file);
}

TEST_F(ServeTest, NothingOutsideTheClipFolderIsServed) {
  const std::vector<std::string> attempts = {
      "/clips/../secret.webm",
      "/clips/../diary.db",
      "/clips/%2e%2e/secret.webm",
      "/clips/%2E%2E/secret.webm",
      "/clips/.%2e/secret.webm",
      "/clips/..%2fsecret.webm",
      "/clips/..%2Fsecret.webm",
      "/clips/%2e%2e%2fsecret.webm",
      "/clips/sub/..%2f..%2fsecret.webm",
      "/clips/sub/%2e%2e/%2e%2e/secret.webm",
      "/clips/%252e%252e/secret.webm",
      "/clips//etc/passwd",
      "/clips/%2fetc%2fpasswd",
      "/clips/%2F" + (*dir_ / "secret.webm").relative_path().string(),
      "/clips" + (*dir_ / "secret.webm").string(),
      "/clips/..%5csecret.webm",
      "/clips/escape.webm",
      "/clips/escape-dir/secret.webm",
      "/clips/.hidden.webm",
      "/clips/notes.txt",
      "/clips/event-1.webm%00.txt",
      "/clips/%zz.webm",
      "/clips/",
      "/../secret.webm",
      "/%2e%2e/secret.webm",
      "/secret.webm",
      "/diary.db",
      "http://127.0.0.1/clips/../secret.webm",
  };
  for (const std::string& target : attempts) {
    Response r = get(port(), target);
    EXPECT_TRUE(r.status == 400 || r.status == 403 || r.status == 404) << target << " -> " << r.status;
    EXPECT_EQ(r.body.find(kSecret), std::string::npos) << target << " served the secret";
    EXPECT_EQ(r.body.find("SQLite format"), std::string::npos) << target << " served the diary";
  }
  EXPECT_EQ(get(port(), "/clips/escape.webm").status, 404);
  EXPECT_EQ(get(port(), "/clips/escape-dir/secret.webm").status, 404);
  // The server is still there and still serves what it should.
  EXPECT_EQ(get(port(), "/clips/event-1.webm").status, 200);
}

// GLib's URI parser already drops some of these before the handler sees
// them (a dot segment, "%2e%2e"); the clip folder refuses them on its own.
TEST_F(ServeTest, TheClipFolderRefusesEveryWayOutByItself) {
  const serve::ClipFolder folder((*dir_ / "clips").string());
  ASSERT_TRUE(folder.exists());
  for (const char* forbidden : {"..", "../secret.webm", "%2e%2e/secret.webm", "%2E%2E/secret.webm", ".%2e/secret.webm",
                                "..%2fsecret.webm", "%2e%2e%2fsecret.webm", "sub/..%2f..%2fsecret.webm",
                                "%2fetc%2fpasswd", "/etc/passwd", "..%5csecret.webm",
                                ".hidden.webm", "sub//event%202.mp4", ""})
    EXPECT_EQ(folder.lookup(forbidden).refusal, serve::ClipRefusal::Forbidden) << forbidden;
  // A NUL is in no file name: an escape of one is malformed (GLib's decoder).
  for (const char* malformed : {"%zz.webm", "event-1.webm%2", "%", "event-1.webm%00.txt"})
    EXPECT_EQ(folder.lookup(malformed).refusal, serve::ClipRefusal::Malformed) << malformed;
  for (const char* missing : {"escape.webm", "escape-dir/secret.webm", "notes.txt", "none.webm", "sub"})
    EXPECT_EQ(folder.lookup(missing).refusal, serve::ClipRefusal::NotFound) << missing;
  const serve::ClipLookup ok = folder.lookup("sub/event%202.mp4");
  EXPECT_EQ(ok.refusal, serve::ClipRefusal::None);
  EXPECT_EQ(ok.content_type, "video/mp4");
  EXPECT_EQ(folder.lookup("alias.webm").file, fs::canonical(*dir_ / "clips" / "event-1.webm").string());
  // URLs of stored paths: relative to the diary's folder, or absolute.
  EXPECT_EQ(folder.urlFor("clips/event-1.webm", dir_->string()).value_or(""), "/clips/event-1.webm");
  EXPECT_EQ(folder.urlFor((*dir_ / "clips/sub/event 2.mp4").string(), "/elsewhere").value_or(""),
            "/clips/sub/event%202.mp4");
  EXPECT_FALSE(folder.urlFor("clips/../secret.webm", dir_->string()));
  EXPECT_FALSE(folder.urlFor("/etc/passwd", dir_->string()));
  EXPECT_FALSE(folder.urlFor("clips", dir_->string()));
  // A folder beside it whose name starts the same is not inside it.
  EXPECT_FALSE(folder.urlFor("clips-old/a.webm", dir_->string()));
}

TEST_F(ServeTest, ReadOnlyMethodsAndLoopbackHostNamesOnly) {
  Response post = get(port(), "/api/events", "Content-Length: 0\r\n", "POST");
  EXPECT_EQ(post.status, 405);
  EXPECT_EQ(post.headers["allow"], "GET, HEAD");
  EXPECT_EQ(get(port(), "/clips/event-1.webm", "Content-Length: 0\r\n", "DELETE").status, 405);
  // A page on another site rebinding its name to 127.0.0.1 is refused.
  Response rebound = rawRequest("127.0.0.1", port(),
                                      "GET /api/events HTTP/1.1\r\nHost: attacker.example:" +
                                          std::to_string(port()) + "\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(rebound.status, 403);
  Response local = rawRequest("127.0.0.1", port(),
                                    "GET /api/drives HTTP/1.1\r\nHost: localhost:" + std::to_string(port()) +
                                        "\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(local.status, 200);
  // Host names are case-insensitive.
  EXPECT_EQ(rawRequest("127.0.0.1", port(),
                       "GET /api/drives HTTP/1.1\r\nHost: LOCALHOST:" + std::to_string(port()) + "\r\n\r\n")
                .status,
            200);
}

TEST(ServeRange, OneByteRangeIsAnsweredAndEverythingElseRefusedOrIgnored) {
  using Kind = serve::RangeAnswer::Kind;
  auto kind = [](const char* h, std::uint64_t size) { return serve::answerRange(h, size).kind; };
  serve::RangeAnswer a = serve::answerRange("bytes=100-1099", 10000);
  EXPECT_EQ(a.kind, Kind::Partial);
  EXPECT_EQ(a.first, 100u);
  EXPECT_EQ(a.last, 1099u);
  a = serve::answerRange("bytes=9000-99999", 10000);  // a last byte past the end means the end
  EXPECT_EQ(a.last, 9999u);
  a = serve::answerRange("bytes=-16", 10000);
  EXPECT_EQ(a.first, 9984u);
  a = serve::answerRange("bytes=-20000", 10000);  // more than there is: all of it
  EXPECT_EQ(a.first, 0u);
  EXPECT_EQ(a.last, 9999u);
  a = serve::answerRange("BYTES = 5-", 10000);
  EXPECT_EQ(a.kind, Kind::Whole) << "the unit is \"bytes=\" without spaces";
  a = serve::answerRange("Bytes=5-", 10000);
  EXPECT_EQ(a.kind, Kind::Partial);
  // Past 2^64 saturates: a first byte that far is past the end, a last one is the end.
  EXPECT_EQ(kind("bytes=99999999999999999999-", 10000), Kind::Unsatisfiable);
  a = serve::answerRange("bytes=0-99999999999999999999", 10000);
  EXPECT_EQ(a.kind, Kind::Partial);
  EXPECT_EQ(a.last, 9999u);
  EXPECT_EQ(kind("bytes=-99999999999999999999", 10000), Kind::Partial);
  EXPECT_EQ(kind("bytes=10000-", 10000), Kind::Unsatisfiable);
  EXPECT_EQ(kind("bytes=0-", 0), Kind::Unsatisfiable);
  EXPECT_EQ(kind("bytes=-0", 10000), Kind::Unsatisfiable);
  EXPECT_EQ(kind("bytes=0-1,5-6", 10000), Kind::Unsatisfiable) << "one range only";
  EXPECT_EQ(kind("bytes=0-,", 10000), Kind::Unsatisfiable);
  // Not a byte range: ignored, the whole file (RFC 9110 14.2).
  EXPECT_EQ(kind(nullptr, 10000), Kind::Whole);
  EXPECT_EQ(kind("items=0-5", 10000), Kind::Whole);
  EXPECT_EQ(kind("bytes=5-2", 10000), Kind::Whole);
  EXPECT_EQ(kind("bytes=a-5", 10000), Kind::Whole);
  EXPECT_EQ(kind("bytes=5-x", 10000), Kind::Whole);
  EXPECT_EQ(kind("bytes=-", 10000), Kind::Whole);
  EXPECT_EQ(kind("bytes=+5-9", 10000), Kind::Whole);
}

TEST_F(ServeTest, ThousandsOfRangesOrHugeOnesAreOneSmallRefusal) {
  const std::string size = std::to_string(webm_->size());
  std::string many = "bytes=0-";
  for (int i = 1; i < 5000; i++) many += ",0-";
  ASSERT_GT(many.size(), 15000u);
  Response r = get(port(), "/clips/event-1.webm", "Range: " + many + "\r\n");
  EXPECT_EQ(r.status, 416);
  EXPECT_EQ(r.headers["content-range"], "bytes */" + size);
  EXPECT_LT(r.body.size(), 1000u) << "a multipart answer of every range";
  Response huge = get(port(), "/clips/event-1.webm", "Range: bytes=99999999999999999999-\r\n");
  EXPECT_EQ(huge.status, 416);
  EXPECT_EQ(huge.headers["content-range"], "bytes */" + size);
  Response to_end = get(port(), "/clips/event-1.webm", "Range: bytes=9990-99999999999999999999\r\n");
  EXPECT_EQ(to_end.status, 206);
  EXPECT_EQ(to_end.headers["content-range"], "bytes 9990-9999/" + size);
  EXPECT_TRUE(to_end.body == webm_->substr(9990));
  EXPECT_TRUE(get(port(), "/clips/event-1.webm", "Range: bytes=9-3\r\n").body == *webm_)
      << "an invalid range is ignored: the whole clip";
  EXPECT_TRUE(running(*server_)) << "the server died (a GLib critical is fatal here)";
  // What libsoup used to build for those 5000 ranges was 3.7 GB.
  EXPECT_LT(peakKiB(*server_), 200 * 1024) << "the server's peak resident memory";
}

TEST_F(ServeTest, ConnectionsTheClientDropsGiveTheirDescriptorsBack) {
  const int before = descriptors(*server_);
  for (int i = 0; i < 2000; i++) {
    // Keep-alive, as a browser asks; the client reads the answer and hangs up.
    const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_port = htons(uint16_t(port()));
    inet_pton(AF_INET, "127.0.0.1", &sa.sin_addr);
    ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa), 0);
    const std::string req = "GET /api/drives HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    ASSERT_EQ(send(fd, req.data(), req.size(), MSG_NOSIGNAL), ssize_t(req.size()));
    std::string head;
    char buf[4096];
    while (head.find("\r\n\r\n") == std::string::npos) {
      pollfd p{fd, POLLIN, 0};
      ASSERT_GT(poll(&p, 1, 10000), 0) << "no answer to request " << i;
      const ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      head.append(buf, std::size_t(n));
    }
    ASSERT_EQ(head.rfind("HTTP/1.1 200", 0), 0u) << head;
    close(fd);
  }
  // The server closes its side once it has answered; give it a moment to see the last ones.
  int after = descriptors(*server_);
  for (int i = 0; i < 50 && after > before + 5; i++) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    after = descriptors(*server_);
  }
  EXPECT_LE(after, before + 5) << "descriptors " << before << " before 2000 connections, " << after << " after";
}

TEST_F(ServeTest, ABurstOfAThousandConnectionsIsAllAnswered) {
  constexpr int kConnections = 1000;
  rlimit limit{};
  getrlimit(RLIMIT_NOFILE, &limit);
  if (limit.rlim_cur < kConnections + 100) {
    limit.rlim_cur = std::min<rlim_t>(limit.rlim_max, kConnections + 100);
    setrlimit(RLIMIT_NOFILE, &limit);
  }
  if (limit.rlim_cur < kConnections + 100) GTEST_SKIP() << "this process may open only " << limit.rlim_cur << " files";
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(uint16_t(port()));
  inet_pton(AF_INET, "127.0.0.1", &sa.sin_addr);
  std::vector<pollfd> fds;
  std::vector<std::string> answers(kConnections);
  std::vector<bool> sent(kConnections, false);
  // All connecting at once, as many tabs or a page with many clips would.
  for (int i = 0; i < kConnections; i++) {
    const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    ASSERT_GE(fd, 0);
    connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa);
    fds.push_back({fd, POLLOUT, 0});
  }
  const std::string req = "GET /api/drives HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  int open = kConnections;
  // A hang guard, not a timing: the old server's backlog of 10 lost 292 of them.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (open > 0 && std::chrono::steady_clock::now() < deadline) {
    if (poll(fds.data(), fds.size(), 500) <= 0) continue;
    for (int i = 0; i < kConnections; i++) {
      pollfd& p = fds[std::size_t(i)];
      if (p.fd < 0 || !p.revents) continue;
      if (!sent[std::size_t(i)] && (p.revents & POLLOUT)) {
        sent[std::size_t(i)] = send(p.fd, req.data(), req.size(), MSG_NOSIGNAL) == ssize_t(req.size());
        p.events = POLLIN;
        continue;
      }
      char buf[4096];
      const ssize_t n = recv(p.fd, buf, sizeof buf, 0);
      if (n > 0) {
        answers[std::size_t(i)].append(buf, std::size_t(n));
        continue;
      }
      close(p.fd);
      p.fd = -1;
      open--;
    }
  }
  int answered = 0;
  for (pollfd& p : fds)
    if (p.fd >= 0) close(p.fd);
  for (const std::string& a : answers) answered += a.rfind("HTTP/1.1 200", 0) == 0;
  EXPECT_EQ(answered, kConnections);
}

TEST_F(ServeTest, OffLoopbackTheHostCheckStaysAndEveryRequestNeedsTheToken) {
  const fs::path token_file = *dir_ / "serve.token";
  Server open = start({"--address", "0.0.0.0", "--clips", (*dir_ / "clips").string(), "--token-file",
                       token_file.string(), "--allow-host", "diary.example"},
                      true);
  ASSERT_GT(open.port, 0);
  ASSERT_GE(open.token.size(), 16u);
  const std::string p = std::to_string(open.port);
  auto request = [&](const std::string& target, const std::string& host, const std::string& extra = "") {
    return rawRequest("127.0.0.1", open.port,
                      "GET " + target + " HTTP/1.1\r\nHost: " + host + ":" + p + "\r\nConnection: close\r\n" +
                          extra + "\r\n");
  };
  // Another site's name rebound to this machine is refused, token or not.
  EXPECT_EQ(request("/api/drives", "evil.com").status, 403);
  EXPECT_EQ(request("/api/drives?token=" + open.token, "evil.com").status, 403);
  // This machine's names, without the token: 401; with it: the diary.
  EXPECT_EQ(request("/api/drives", "LOCALHOST").status, 401);
  EXPECT_EQ(request("/api/drives", "diary.example").status, 401);
  EXPECT_EQ(request("/clips/event-1.webm", "127.0.0.1").status, 401);
  EXPECT_EQ(request("/api/drives", "diary.example", "Cookie: ppd_token=" + open.token + "x\r\n").status, 401);
  EXPECT_EQ(request("/api/drives", "diary.example", "Authorization: Bearer " + open.token + "\r\n").status, 200);
  EXPECT_TRUE(request("/clips/event-1.webm", "127.0.0.1", "Cookie: a=1; ppd_token=" + open.token + "\r\n").body ==
              *webm_);
  // The printed address: the cookie is set and the page shown without the token in its URL.
  Response first = request("/?token=" + open.token, "diary.example");
  EXPECT_EQ(first.status, 303);
  EXPECT_EQ(first.headers["location"], "/");
  EXPECT_EQ(first.headers["set-cookie"], "ppd_token=" + open.token + "; Path=/; HttpOnly; SameSite=Strict");
  Response api = request("/api/drives?token=" + open.token, "localhost");
  EXPECT_EQ(api.status, 200) << "the token is no API parameter";
  stop(open);
  EXPECT_EQ(open.exit_status, 0);

  // The token file is the owner's alone, and the next run keeps its token.
  struct stat st {};
  ASSERT_EQ(stat(token_file.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  Server again = start({"--address", "0.0.0.0", "--token-file", token_file.string()}, true);
  EXPECT_EQ(again.token, open.token);
  stop(again);
}

namespace {

// A POST of `body` to /api/marks with `extra` headers, as raw bytes.
Response postMark(int port, const std::string& body, const std::string& extra,
                  const std::string& type = "application/json", const std::string& target = "/api/marks",
                  const std::string& method = "POST") {
  const std::string host = "127.0.0.1:" + std::to_string(port);
  return rawRequest("127.0.0.1", port,
                    method + " " + target + " HTTP/1.1\r\nHost: " + host + "\r\nConnection: close\r\n" +
                        (type.empty() ? "" : "Content-Type: " + type + "\r\n") +
                        "Content-Length: " + std::to_string(body.size()) + "\r\n" + extra + "\r\n" + body);
}

// What the viewer's own fetch sends.
std::string viewerHeaders(int port) {
  return "Origin: http://127.0.0.1:" + std::to_string(port) +
         "\r\nSec-Fetch-Site: same-origin\r\nX-PPD-Viewer: mark\r\n";
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace

// The one route that writes: the viewer's marks. Only a POST from the
// viewer's own page (its header, its origin) is taken; another site's form
// or script is refused whatever cookie the browser adds, a body that is no
// mark is a 400 and leaves the diary as it was, and every other route still
// answers a write with 405.
TEST_F(ServeTest, MarksAreTheOneWriteAndOnlyFromTheViewersOwnPage) {
  const int p = port();
  const std::string alarm = R"({"drive": 2, "event": 1, "mark": "false-alarm"})";
  auto marks = [] { return diary().marks(); };
  ASSERT_TRUE(marks().empty());

  // Another site's requests: a form post, a script without the header, an
  // Origin or a Sec-Fetch-Site that is not this page's.
  const std::vector<std::pair<std::string, std::string>> foreign = {
      {"", "application/x-www-form-urlencoded"},
      {"", "text/plain"},
      {"Origin: http://127.0.0.1:" + std::to_string(p) + "\r\n", "application/json"},
      {"Origin: http://evil.example\r\nX-PPD-Viewer: mark\r\n", "application/json"},
      {"Origin: null\r\nX-PPD-Viewer: mark\r\n", "application/json"},
      {"Origin: http://127.0.0.1:" + std::to_string(p + 1) + "\r\nX-PPD-Viewer: mark\r\n", "application/json"},
      {"Sec-Fetch-Site: cross-site\r\nX-PPD-Viewer: mark\r\n", "application/json"},
      {"Sec-Fetch-Site: same-site\r\nX-PPD-Viewer: mark\r\n", "application/json"},
      {viewerHeaders(p), "text/plain"},
  };
  for (const auto& [headers, type] : foreign) {
    Response r = postMark(p, alarm, headers, type);
    EXPECT_EQ(r.status, 403) << headers << type << ": " << r.body;
  }
  EXPECT_TRUE(marks().empty()) << "a cross-site request wrote a mark";

  // The viewer's own request.
  Response ok = postMark(p, alarm, viewerHeaders(p));
  ASSERT_EQ(ok.status, 200) << ok.body;
  EXPECT_EQ(ok.headers["content-type"], "application/json; charset=utf-8");
  const Json stored = Json::parse(ok.body);
  EXPECT_EQ(stored.find("mark")->asString(), "false-alarm");
  EXPECT_EQ(stored.find("name")->asString(), "overtake");
  ASSERT_EQ(marks().size(), 1u);
  EXPECT_EQ(marks()[0].kind, "false-alarm");
  // The events say so, in the list and alone.
  const Json drive_two = Json::parse(get(p, "/api/events?drive=2").body);
  for (const Json& e : drive_two.asArray()) {
    const Json* m = e.find("mark");
    ASSERT_NE(m, nullptr);
    if (e.find("id")->asNumber() == 1)
      EXPECT_EQ(m->asString(), "false-alarm");
    else
      EXPECT_TRUE(m->isNull());
  }
  EXPECT_EQ(Json::parse(get(p, "/api/drives/2/events/1").body).find("mark")->asString(), "false-alarm");
  // How far into the drive an event starts, from the trajectory: 10 m/s from 0 s.
  EXPECT_NEAR(Json::parse(get(p, "/api/drives/1/events/1").body).find("into_drive")->asNumber(), 100, 1e-6);

  // Bodies that are no mark: 400 (404 for what the diary does not have), nothing written.
  const std::vector<std::pair<std::string, int>> bad = {
      {"", 400},
      {"not json", 400},
      {"[]", 400},
      {R"({"drive": 2, "event": 1})", 400},
      {R"({"drive": 2, "event": 1, "mark": "maybe"})", 400},
      {R"({"drive": 2, "event": 1, "mark": "event"})", 400},
      {R"({"drive": "2", "event": 1, "mark": "reviewed"})", 400},
      {R"({"drive": 2.5, "event": 1, "mark": "reviewed"})", 400},
      {R"({"drive": -1, "event": 1, "mark": "reviewed"})", 400},
      {R"({"drive": 2, "event": 1, "mark": "reviewed", "sql": "DROP TABLE marks"})", 400},
      {R"({"drive": 2, "event": 1, "mark": "reviewed", "start": 3})", 400},
      {R"({"drive": 2, "mark": "event", "name": "pothole", "start": 5, "end": 3})", 400},
      {R"({"drive": 2, "mark": "event", "name": "", "start": 1, "end": 3})", 400},
      {R"({"drive": 2, "mark": "event", "start": 1, "end": 3})", 400},
      {R"({"drive": 2, "mark": "event", "name": "x", "start": -1, "end": 3})", 400},
      {R"({"drive": 2, "mark": "event", "name": "x", "start": 1, "end": 1e300})", 400},
      {R"({"id": 1, "mark": "reviewed"})", 400},
      {R"({"drive": 9, "event": 1, "mark": "reviewed"})", 404},
      {R"({"drive": 2, "event": 99, "mark": "reviewed"})", 404},
      {R"({"id": 12345, "mark": null})", 404},
      {std::string(5000, ' ') + alarm, 413},
  };
  for (const auto& [body, status] : bad) {
    Response r = postMark(p, body, viewerHeaders(p));
    EXPECT_EQ(r.status, status) << body.substr(0, 80) << ": " << r.body;
    EXPECT_NE(r.body.find("\"error\""), std::string::npos) << body.substr(0, 80);
  }
  ASSERT_EQ(marks().size(), 1u);
  EXPECT_EQ(marks()[0].kind, "false-alarm");

  // Other methods on the marks, and writes anywhere else: 405 as before.
  Response put = postMark(p, alarm, viewerHeaders(p), "application/json", "/api/marks", "PUT");
  EXPECT_EQ(put.status, 405);
  EXPECT_EQ(put.headers["allow"], "GET, HEAD, POST");
  EXPECT_EQ(postMark(p, alarm, viewerHeaders(p), "application/json", "/api/marks", "DELETE").status, 405);
  for (const char* target : {"/api/events", "/api/marks/1", "/api/drives/2/events/1", "/", "/clips/event-1.webm"}) {
    Response r = postMark(p, alarm, viewerHeaders(p), "application/json", target);
    EXPECT_EQ(r.status, 405) << target;
    EXPECT_EQ(r.headers["allow"], "GET, HEAD") << target;
  }

  // A stretch the driver marks as an event, listed, and taken away by its id.
  Response stretch =
      postMark(p, R"({"drive": 1, "mark": "event", "name": "<b>pothole</b>", "start": 20.5, "end": 22})", viewerHeaders(p));
  ASSERT_EQ(stretch.status, 200) << stretch.body;
  const int64_t stretch_id = int64_t(Json::parse(stretch.body).find("id")->asNumber());
  const Json listed = Json::parse(get(p, "/api/marks").body);
  ASSERT_EQ(listed.asArray().size(), 2u);
  bool seen = false;
  for (const Json& m : listed.asArray())
    if (m.find("event")->isNull()) {
      seen = true;
      EXPECT_EQ(m.find("name")->asString(), "<b>pothole</b>");
      EXPECT_DOUBLE_EQ(m.find("start")->asNumber(), 20.5);
    }
  EXPECT_TRUE(seen);

  // The marks become labels ppd-train takes: the false alarm a "not-event",
  // the stretch and the drive's other events positives (drive 2 has one
  // trajectory sample: its marks teach nothing and are counted as skipped).
  Response review = postMark(p, R"({"drive": 1, "event": 2, "mark": "false-alarm"})", viewerHeaders(p));
  ASSERT_EQ(review.status, 200) << review.body;
  const fs::path labels = *dir_ / "marks" / "labels.json";
  fs::create_directories(labels.parent_path());
  const std::string teach = std::string(std::getenv("PPD_DIARY")) + " teach " + (*dir_ / "diary.db").string() +
                            " --from-marks --margin 5 --output " + labels.string() + " 2>&1";
  FILE* pipe = popen(teach.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string said;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) said += buf;
  ASSERT_EQ(pclose(pipe), 0) << said;
  EXPECT_NE(said.find("1 false alarm"), std::string::npos) << said;
  const Json taught = Json::parse(readFile(labels));
  std::map<std::string, std::string> entries;  // "start" -> what it says
  for (const Json& l : taught.asArray()) {
    const Json* no = l.find("not-event");
    const std::string what = no ? "not " + no->asString() : l.find("event")->asString();
    char at[32];
    std::snprintf(at, sizeof at, "%.1f", l.find("start")->asNumber());
    entries[at] = what;
    EXPECT_TRUE(fs::exists(labels.parent_path() / l.find("trajectories")->asString()));
  }
  // Windows of 5 s around 20.5-22 and 30-33 are joined: 15.5-38 s holds the
  // overtake (10-16), the false alarm and the stretch, not the events at 40 s.
  EXPECT_EQ(entries, (std::map<std::string, std::string>{
                         {"10.0", "overtake"}, {"30.0", "not sudden-stop-pedestrian"}, {"20.5", "<b>pothole</b>"}}))
      << readFile(labels);
  EXPECT_EQ(std::distance(fs::directory_iterator(labels.parent_path()), fs::directory_iterator()), 2)
      << "one trajectory file for the joined window";

  // Taken away: the stretch by its id, the events' marks by a null mark.
  EXPECT_EQ(postMark(p, "{\"id\": " + std::to_string(stretch_id) + ", \"mark\": null}", viewerHeaders(p)).status, 200);
  EXPECT_EQ(postMark(p, R"({"drive": 2, "event": 1, "mark": null})", viewerHeaders(p)).status, 200);
  EXPECT_EQ(postMark(p, R"({"drive": 1, "event": 2, "mark": null})", viewerHeaders(p)).status, 200);
  EXPECT_TRUE(marks().empty());
  EXPECT_EQ(diary().check(), "ok");
  EXPECT_TRUE(running(*server_));
}

// Off loopback a mark needs the token like every other request, and the
// same-origin checks hold on top of it.
TEST_F(ServeTest, OffLoopbackAMarkNeedsTheToken) {
  Server open = start({"--address", "0.0.0.0", "--clips", (*dir_ / "clips").string()}, true);
  ASSERT_GT(open.port, 0);
  const std::string body = R"({"drive": 1, "event": 1, "mark": "reviewed"})";
  EXPECT_EQ(postMark(open.port, body, viewerHeaders(open.port)).status, 401);
  EXPECT_EQ(postMark(open.port, body, viewerHeaders(open.port) + "Cookie: ppd_token=wrong\r\n").status, 401);
  EXPECT_TRUE(diary().marks().empty());
  EXPECT_EQ(postMark(open.port, body, "Cookie: ppd_token=" + open.token + "\r\nOrigin: http://evil.example\r\n" +
                                          "X-PPD-Viewer: mark\r\n")
                .status,
            403);
  Response ok = postMark(open.port, body, viewerHeaders(open.port) + "Cookie: ppd_token=" + open.token + "\r\n");
  EXPECT_EQ(ok.status, 200) << ok.body;
  ASSERT_EQ(diary().marks().size(), 1u);
  EXPECT_EQ(postMark(open.port, R"({"drive": 1, "event": 1, "mark": null})",
                     viewerHeaders(open.port) + "Authorization: Bearer " + open.token + "\r\n")
                .status,
            200);
  EXPECT_TRUE(diary().marks().empty());
  stop(open);
}
