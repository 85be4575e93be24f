// Text the evaluation tools read: a whole file, a comma-separated list.
#pragma once

#include "ppd/file.hpp"

#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ppd::tools {

// The bytes of `path` (ppd::readFile); throws when it cannot be read.
inline std::string readWholeFile(const std::string& path) {
  std::optional<std::string> text = readFile(path);
  if (!text) throw std::runtime_error("cannot read " + path);
  return std::move(*text);
}

// "a,b,,c" as {"a", "b", "c"}: the items of a command-line list.
inline std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace ppd::tools
