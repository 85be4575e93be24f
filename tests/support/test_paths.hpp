// Where tests find their inputs: the shared data (PPD_SHARED_DATA, set by
// meson to ../shared/data beside the checkout) and the source tree
// (PPD_SOURCE_ROOT: scenarios/, models/).
#pragma once

#include <cstdlib>
#include <string>

namespace ppd::test {

inline std::string sharedData() {
  const char* d = std::getenv("PPD_SHARED_DATA");
  return d ? d : "";
}

inline std::string sourceRoot() {
  const char* d = std::getenv("PPD_SOURCE_ROOT");
  return d ? d : ".";
}

}  // namespace ppd::test
