// Reading the model file's fields, for lib/events only: each names the field
// that is missing or of the wrong type (std::runtime_error; Model::load makes
// it a ModelError with the file's name).
#pragma once

#include "ppd/json.hpp"

#include <stdexcept>
#include <string>

namespace ppd::ev::fields {

inline const Json& need(const Json& j, const char* key) {
  const Json* v = j.find(key);
  if (!v) throw std::runtime_error(std::string("missing \"") + key + "\"");
  return *v;
}

inline double number(const Json& j, const char* key, double lo = -1e300, double hi = 1e300) {
  const Json& v = need(j, key);
  if (!v.isNumber() || !(v.asNumber() >= lo && v.asNumber() <= hi))
    throw std::runtime_error(std::string("\"") + key + "\" is not a number" +
                             (lo > -1e300 ? " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" : ""));
  return v.asNumber();
}

inline std::string text(const Json& j, const char* key) {
  const Json& v = need(j, key);
  if (!v.isString()) throw std::runtime_error(std::string("\"") + key + "\" is not a string");
  return v.asString();
}

}  // namespace ppd::ev::fields
