// A small JSON value with a strict parser and a compact writer, for the
// files lib/ reads and writes (scenarios, ground truth, models). No GLib here.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace ppd {

// Why a text is not JSON, with where (1-based line and column).
class JsonError : public std::runtime_error {
 public:
  JsonError(const std::string& what, int line, int column);
  int line() const { return line_; }
  int column() const { return column_; }

 private:
  int line_, column_;
};

class Json {
 public:
  enum class Type { Null, Bool, Number, String, Array, Object };
  using Array = std::vector<Json>;
  using Member = std::pair<std::string, Json>;
  using Object = std::vector<Member>;  // keeps the order of the text

  Json() = default;
  Json(std::nullptr_t) {}
  Json(bool b) : v_(b) {}
  Json(double d) : v_(d) {}
  Json(int i) : v_(double(i)) {}
  Json(long i) : v_(double(i)) {}
  Json(long long i) : v_(double(i)) {}
  Json(unsigned i) : v_(double(i)) {}
  Json(unsigned long i) : v_(double(i)) {}
  Json(unsigned long long i) : v_(double(i)) {}
  Json(const char* s) : v_(std::string(s)) {}
  Json(std::string s) : v_(std::move(s)) {}
  Json(Array a) : v_(std::move(a)) {}
  Json(Object o) : v_(std::move(o)) {}
  static Json array() { return Json(Array{}); }
  static Json object() { return Json(Object{}); }

  // Parses a whole text; throws JsonError. Nesting deeper than 256 is refused.
  static Json parse(std::string_view text);
  // Compact text; doubles in their shortest round-trip form, NaN/inf as null.
  std::string dump() const;
  void dumpTo(std::string& out) const;

  Type type() const { return Type(v_.index()); }
  bool isNull() const { return type() == Type::Null; }
  bool isBool() const { return type() == Type::Bool; }
  bool isNumber() const { return type() == Type::Number; }
  bool isString() const { return type() == Type::String; }
  bool isArray() const { return type() == Type::Array; }
  bool isObject() const { return type() == Type::Object; }
  static const char* typeName(Type t);

  // Typed access; throws std::logic_error on the wrong type.
  bool asBool() const;
  double asNumber() const;
  const std::string& asString() const;
  const Array& asArray() const;
  Array& asArray();
  const Object& asObject() const;
  Object& asObject();

  // Object member by key, or nullptr (also when this is not an object).
  const Json* find(std::string_view key) const;
  // Object member by key, inserted as null when missing (this must be an object or null).
  Json& operator[](std::string_view key);
  // Appends to an array (this must be an array or null).
  void push(Json v);
  std::size_t size() const;

  bool operator==(const Json& o) const { return v_ == o.v_; }
  bool operator!=(const Json& o) const { return !(*this == o); }

 private:
  std::variant<std::nullptr_t, bool, double, std::string, Array, Object> v_;
};

}  // namespace ppd
