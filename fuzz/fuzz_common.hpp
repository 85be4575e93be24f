// Shared by the fuzz targets (docs/fuzzing.md): how a broken invariant is
// reported, and the one scratch file a target that can only read files uses.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <fcntl.h>
#include <unistd.h>

// A broken invariant is a finding like a crash: libFuzzer keeps the input
// when the process aborts, and the replay test fails.
#define FUZZ_CHECK(cond, ...)                                             \
  do {                                                                    \
    if (!(cond)) {                                                        \
      std::fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__,     \
                   __LINE__, #cond);                                      \
      std::fprintf(stderr, __VA_ARGS__);                                  \
      std::fputc('\n', stderr);                                           \
      std::abort();                                                       \
    }                                                                     \
  } while (0)

namespace ppd::fuzz {

// A file in $TMPDIR (or /tmp) made once per process and overwritten with
// each input, removed when the process exits normally. Rewriting one file
// keeps a run of millions of inputs from leaving files or descriptors behind.
class ScratchFile {
 public:
  explicit ScratchFile(const char* tag) {
    const char* dir = std::getenv("TMPDIR");
    path_ = std::string(dir && *dir ? dir : "/tmp") + "/ppd-fuzz-" + tag + "-XXXXXX";
    const int fd = mkstemp(path_.data());
    if (fd < 0) {
      std::perror("ppd fuzz: mkstemp");
      std::abort();
    }
    close(fd);
  }
  ~ScratchFile() { unlink(path_.c_str()); }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  // Replaces the contents with `size` bytes; returns the path.
  const std::string& write(const uint8_t* data, std::size_t size) {
    const int fd = open(path_.c_str(), O_WRONLY | O_TRUNC);
    bool ok = fd >= 0;
    for (std::size_t done = 0; ok && done < size;) {
      const ssize_t n = ::write(fd, data + done, size - done);
      ok = n > 0;
      if (ok) done += std::size_t(n);
    }
    if (fd >= 0) close(fd);
    if (!ok) {
      std::perror("ppd fuzz: writing the scratch file");
      std::abort();
    }
    return path_;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace ppd::fuzz
