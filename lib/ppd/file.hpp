// A whole file's bytes, for the readers of JSON and text files in lib/ and
// its tools. Each caller says what a missing file is in its own error type
// (a ScenarioError, a ModelError), so this says only whether it could read.
#pragma once

#include <optional>
#include <string>

namespace ppd {

// The file's bytes as they are (binary: no line-end translation); nothing
// when it cannot be opened or read to its end.
std::optional<std::string> readFile(const std::string& path);

}  // namespace ppd
