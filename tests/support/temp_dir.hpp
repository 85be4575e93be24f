// Temporary folders for tests, removed with all they hold when they go out
// of scope, so that a run leaves nothing behind in the temporary directory.
// PPD_KEEP_TEST_DIRS=1 keeps them, and names each on stderr, to look at
// what a failing test wrote.
#pragma once

#include <stdlib.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace ppd::test {

inline bool keepTestDirs() {
  const char* keep = std::getenv("PPD_KEEP_TEST_DIRS");
  return keep && *keep && std::strcmp(keep, "0") != 0;
}

class TempDir {
 public:
  // A new folder named `prefix`-XXXXXX in the temporary directory; path()
  // is empty when it could not be made.
  explicit TempDir(const std::string& prefix = "ppd-test") {
    std::error_code ec;
    std::string name = (std::filesystem::temp_directory_path(ec) / (prefix + "-XXXXXX")).string();
    if (!ec && mkdtemp(name.data())) path_ = name;
  }
  ~TempDir() {
    // A forked child that exits does not take its parent's folder with it.
    if (path_.empty() || getpid() != owner_) return;
    if (keepTestDirs()) {
      std::fprintf(stderr, "kept %s (PPD_KEEP_TEST_DIRS)\n", path_.c_str());
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // `name` inside the folder.
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
  pid_t owner_ = getpid();
};

// A new temporary folder that lives as long as the test program, for what
// a suite's set-up writes and its tests read, or a test's output.
inline std::string tempFolder(const std::string& prefix = "ppd-test") {
  static std::mutex lock;
  static std::vector<std::unique_ptr<TempDir>> folders;
  auto dir = std::make_unique<TempDir>(prefix);
  const std::string p = dir->path().string();
  std::lock_guard<std::mutex> hold(lock);
  folders.push_back(std::move(dir));
  return p;
}

// A path named `name` in a new tempFolder(), for a test's output file.
inline std::string tempPath(const std::string& name, const std::string& prefix = "ppd-test") {
  const std::string dir = tempFolder(prefix);
  return dir.empty() ? "" : dir + "/" + name;
}

}  // namespace ppd::test
