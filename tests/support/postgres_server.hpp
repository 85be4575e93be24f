// A real PostgreSQL server for tests: Debian's initdb and postgres
// (/usr/lib/postgresql/15/bin) on a free port of 127.0.0.1, its cluster in a
// temporary folder that goes with it. PostgreSQL refuses to run as root:
// when the tests do, the server runs as the `postgres` user (setpriv), in a
// folder that user owns.
#pragma once

#include "child_process.hpp"
#include "temp_dir.hpp"

#include <libpq-fe.h>

#include <pwd.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

namespace ppd::test {

inline constexpr const char* kPostgresBin = "/usr/lib/postgresql/15/bin";

// Empty when a server can be started here, else why not (a test skips with it).
inline std::string whyNoPostgres() {
  for (const char* program : {"initdb", "postgres"})
    if (!std::filesystem::exists(std::string(kPostgresBin) + "/" + program))
      return std::string("no ") + kPostgresBin + "/" + program + " (Debian: postgresql-15)";
  if (geteuid() == 0 && !getpwnam("postgres")) return "running as root and there is no postgres user to run the server";
  // initdb's shell commands write to it; a regular file in its place (root's,
  // 0644) fails them all as any other user.
  struct stat null_dev {};
  if (stat("/dev/null", &null_dev) != 0 || !S_ISCHR(null_dev.st_mode))
    return "/dev/null is not a character device here: PostgreSQL's initdb cannot run";
  return "";
}

class PostgresServer {
 public:
  explicit PostgresServer(int port = freePort()) : port_(port) {
    if (folder_.path().empty()) return;
    dir_ = folder_.path();
    if (geteuid() == 0) {
      const passwd* pw = getpwnam("postgres");
      if (!pw || chown(dir_.c_str(), pw->pw_uid, pw->pw_gid) != 0) return;
    }
    Child initdb = spawn(asServerUser({std::string(kPostgresBin) + "/initdb", "-D", (dir_ / "data").string(), "-U",
                                       "ppd", "-A", "trust", "-E", "UTF8", "--locale=C", "--no-sync",
                                       "--no-instructions"}),
                         nullptr, dir_ / "initdb.log");
    if (waitChild(initdb, 120) != 0) return;
    started_ = start();
  }
  ~PostgresServer() { stop(); }
  PostgresServer(const PostgresServer&) = delete;
  PostgresServer& operator=(const PostgresServer&) = delete;

  // Whether initdb and the first start worked (else see log()).
  bool started() const { return started_; }
  int port() const { return port_; }
  std::string log() const { return readFile(dir_ / "initdb.log") + readFile(dir_ / "postgres.log"); }
  std::string uri(const std::string& database) const {
    return "postgresql://ppd@127.0.0.1:" + std::to_string(port_) + "/" + database;
  }

  // A new empty database (its name: letters, digits, _); its URI.
  std::string freshDatabase(const std::string& name) {
    PGconn* c = PQconnectdb(uri("postgres").c_str());
    PQclear(PQexec(c, ("CREATE DATABASE " + name).c_str()));
    PQfinish(c);
    return uri(name);
  }

  // One statement on `database` as the superuser; "" or the error.
  std::string exec(const std::string& database, const std::string& sql) {
    PGconn* c = PQconnectdb(uri(database).c_str());
    PGresult* r = PQexec(c, sql.c_str());
    const ExecStatusType st = PQresultStatus(r);
    const std::string err = st == PGRES_COMMAND_OK || st == PGRES_TUPLES_OK ? "" : PQerrorMessage(c);
    PQclear(r);
    PQfinish(c);
    return err;
  }

  // Started (again: a server back after an outage) on the same port and
  // cluster; true once it accepts connections.
  bool start() {
    child_ = spawn(asServerUser({std::string(kPostgresBin) + "/postgres", "-D", (dir_ / "data").string(), "-p",
                                 std::to_string(port_), "-k", dir_.string(), "-c", "listen_addresses=127.0.0.1",
                                 "-c", "fsync=off", "-c", "max_connections=40"}),
                   nullptr, dir_ / "postgres.log");
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    int code = 0;
    while (PQping(uri("postgres").c_str()) != PQPING_OK) {
      if (std::chrono::steady_clock::now() > until || exited(child_, &code)) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return true;
  }
  // The server stops answering without closing anything (a machine that
  // hangs, a network gone silent): the postmaster and every process of
  // its (SIGSTOP); its kernel still accepts connections and data, so a
  // client waits for answers that do not come. thaw() lets it go on.
  void freeze() { signalAll(SIGSTOP); }
  void thaw() { signalAll(SIGCONT); }
  // A fast shutdown: the clients' connections are cut, as when the
  // server's machine goes down cleanly.
  void stop() {
    if (child_.pid <= 0) return;
    kill(child_.pid, SIGINT);
    waitChild(child_, 30);
  }

 private:
  // The postmaster and its children (the backends, checkpointer, ...).
  void signalAll(int sig) {
    if (child_.pid <= 0) return;
    kill(child_.pid, sig);
    std::error_code ec;  // processes come and go while this reads /proc
    for (auto it = std::filesystem::directory_iterator("/proc", ec); !ec && it != std::filesystem::directory_iterator();
         it.increment(ec)) {
      const std::filesystem::directory_entry& entry = *it;
      const std::string name = entry.path().filename().string();
      if (name.find_first_not_of("0123456789") != std::string::npos) continue;
      // /proc/PID/stat: "pid (comm) state ppid ..."; comm may hold spaces.
      const std::string stat = readFile(entry.path() / "stat");
      const std::size_t close = stat.rfind(')');
      if (close == std::string::npos) continue;
      int ppid = 0;
      char state = 0;
      if (std::sscanf(stat.c_str() + close + 1, " %c %d", &state, &ppid) == 2 && ppid == child_.pid)
        kill(pid_t(std::stoi(name)), sig);
    }
  }

  static std::vector<std::string> asServerUser(std::vector<std::string> argv) {
    if (geteuid() != 0) return argv;
    std::vector<std::string> out = {"/usr/bin/setpriv", "--reuid=postgres", "--regid=postgres", "--clear-groups", "--"};
    out.insert(out.end(), argv.begin(), argv.end());
    return out;
  }

  int port_;
  TempDir folder_{"ppd-postgres"};  // removed after the destructor stopped the server
  std::filesystem::path dir_;
  Child child_;
  bool started_ = false;
};

}  // namespace ppd::test
