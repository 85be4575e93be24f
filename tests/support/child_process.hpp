// Child processes for tests: a program started with its output in a log
// file, waited for with a timeout; and the RTSP test server
// (tests/tools/rtsp_server.py) on a free port of 127.0.0.1.
#pragma once

#include "test_paths.hpp"

#include <glib.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace ppd::test {

inline std::string readFile(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Child {
  pid_t pid = -1;
  std::filesystem::path log;  // its stdout and stderr
};

// Starts `argv` with the environment `env` (owned by the caller), stdout
// and stderr into `log`.
inline Child spawn(const std::vector<std::string>& argv, gchar** env, const std::filesystem::path& log) {
  std::vector<std::string> argv_s = argv;
  std::vector<char*> args;
  for (auto& a : argv_s) args.push_back(a.data());
  args.push_back(nullptr);
  Child c;
  c.log = log;
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  c.pid = fork();
  if (c.pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    execve(args[0], args.data(), env);
    _exit(127);
  }
  close(fd);
  return c;
}

// Waits for the child's end: its exit status, 128 + signal, or -1 when it
// was killed after the timeout.
inline int waitChild(Child& c, int timeout_s) {
  const gint64 deadline = g_get_monotonic_time() + gint64(timeout_s) * G_USEC_PER_SEC;
  int status = 0;
  while (g_get_monotonic_time() < deadline) {
    const pid_t r = waitpid(c.pid, &status, WNOHANG);
    if (r == c.pid) {
      c.pid = -1;
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    g_usleep(50000);
  }
  kill(c.pid, SIGKILL);
  waitpid(c.pid, &status, 0);
  c.pid = -1;
  return -1;
}

inline bool exited(Child& c, int* code) {
  int status = 0;
  if (waitpid(c.pid, &status, WNOHANG) != c.pid) return false;
  c.pid = -1;
  *code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return true;
}

// Until `c`'s output has `text`; false if it ended or the time ran out.
inline bool waitForLine(Child& c, const std::string& text, double timeout_s) {
  const gint64 deadline = g_get_monotonic_time() + gint64(timeout_s * G_USEC_PER_SEC);
  int code = 0;
  while (readFile(c.log).find(text) == std::string::npos) {
    if (g_get_monotonic_time() >= deadline || exited(c, &code)) return false;
    g_usleep(50000);
  }
  return true;
}

// SIGTERM and a wait for a child still running when the scope ends.
struct StopOnExit {
  Child& c;
  ~StopOnExit() {
    if (c.pid > 0) {
      kill(c.pid, SIGTERM);
      waitChild(c, 10);
    }
  }
};

// A TCP port on 127.0.0.1 kept bound (not listening: a client is refused)
// until release(), so that no other test's freePort() gets it meanwhile
// (tests run in parallel, and PostgreSQL's and mosquitto's helpers pick
// free ports too).
class HeldPort {
 public:
  HeldPort() : fd_(socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)) {
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof sa;
    if (fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0 &&
        getsockname(fd_, reinterpret_cast<sockaddr*>(&sa), &len) == 0)
      port_ = ntohs(sa.sin_port);
  }
  ~HeldPort() { release(); }
  HeldPort(const HeldPort&) = delete;
  HeldPort& operator=(const HeldPort&) = delete;
  int port() const { return port_; }
  // Frees the port for the server about to take it.
  void release() {
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
  int port_ = 0;
};

// A free TCP port on 127.0.0.1 (the kernel's pick; released for the server).
inline int freePort() { return HeldPort().port(); }

inline bool haveRtspServer() {
  return std::system("/usr/bin/python3 -c \"import gi; gi.require_version('GstRtspServer', '1.0')\" 2>/dev/null") == 0;
}

// tests/tools/rtsp_server.py serving `video` (VP8 in WebM) at
// rtsp://127.0.0.1:`port`/drive; it prints "ready" once listening and
// "playing" when a client's stream starts. It needs none of our plugins:
// kept off the test's registry, plugin path and sanitizer preload, so that
// it never loads the instrumented plugin.
inline Child startRtspServer(int port, const std::filesystem::path& video, const std::filesystem::path& log) {
  gchar** env = g_get_environ();
  env = g_environ_unsetenv(env, "GST_PLUGIN_PATH");
  env = g_environ_setenv(env, "GST_REGISTRY", (log.parent_path() / "server-registry.bin").c_str(), TRUE);
  env = g_environ_unsetenv(env, "LD_PRELOAD");
  Child server = spawn({"/usr/bin/python3", sourceRoot() + "/tests/tools/rtsp_server.py", std::to_string(port),
                        video.string()},
                       env, log);
  g_strfreev(env);
  return server;
}

}  // namespace ppd::test
