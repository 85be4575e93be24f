#include "ppd/file.hpp"

#include <fstream>
#include <sstream>

namespace ppd {

std::optional<std::string> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream bytes;
  bytes << in.rdbuf();
  // An empty file leaves rdbuf()'s copy failed but is read all the same.
  if (in.bad()) return std::nullopt;
  return bytes.str();
}

}  // namespace ppd
