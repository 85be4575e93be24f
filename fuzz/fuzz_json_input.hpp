// Shared by the fuzz targets of parsers that read JSON first (the event
// model, the scenario): the input as a JSON value, or nothing for bytes that
// are no JSON (the JSON parser's refusal, JsonError, is no finding there:
// fuzz_json.cpp fuzzes that parser itself).
#pragma once

#include "ppd/json.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace ppd::fuzz {

inline std::optional<ppd::Json> jsonInput(const uint8_t* data, std::size_t size) {
  try {
    return ppd::Json::parse(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const ppd::JsonError&) {
    return std::nullopt;
  }
}

}  // namespace ppd::fuzz
