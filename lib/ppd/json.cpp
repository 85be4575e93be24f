#include "ppd/json.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>

namespace ppd {

JsonError::JsonError(const std::string& what, int line, int column)
    : std::runtime_error("line " + std::to_string(line) + ", column " + std::to_string(column) +
                         ": " + what),
      line_(line),
      column_(column) {}

namespace {

constexpr int kMaxDepth = 256;

class Parser {
 public:
  explicit Parser(std::string_view t) : t_(t) {}

  Json document() {
    skipSpace();
    Json v = value(0);
    skipSpace();
    if (p_ != t_.size()) fail("unexpected text after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    int line = 1, col = 1;
    for (std::size_t i = 0; i < p_ && i < t_.size(); i++) {
      if (t_[i] == '\n') {
        line++;
        col = 1;
      } else {
        col++;
      }
    }
    throw JsonError(what, line, col);
  }

  void skipSpace() {
    while (p_ < t_.size() && (t_[p_] == ' ' || t_[p_] == '\t' || t_[p_] == '\n' || t_[p_] == '\r'))
      p_++;
  }

  bool consume(std::string_view word) {
    if (t_.substr(p_, word.size()) != word) return false;
    p_ += word.size();
    return true;
  }

  Json value(int depth) {
    if (depth > kMaxDepth) fail("nested deeper than 256 levels");
    if (p_ >= t_.size()) fail("unexpected end of text, a value was expected");
    switch (t_[p_]) {
      case '{': return object(depth);
      case '[': return array(depth);
      case '"': return Json(string());
      case 't':
        if (consume("true")) return Json(true);
        break;
      case 'f':
        if (consume("false")) return Json(false);
        break;
      case 'n':
        if (consume("null")) return Json();
        break;
      default:
        if (t_[p_] == '-' || (t_[p_] >= '0' && t_[p_] <= '9')) return Json(number());
    }
    fail(std::string("unexpected character '") + t_[p_] + "', a value was expected");
  }

  Json object(int depth) {
    Json::Object members;
    p_++;  // {
    skipSpace();
    if (p_ < t_.size() && t_[p_] == '}') {
      p_++;
      return Json(std::move(members));
    }
    for (;;) {
      skipSpace();
      if (p_ >= t_.size() || t_[p_] != '"') fail("a member name in double quotes was expected");
      std::string key = string();
      skipSpace();
      if (p_ >= t_.size() || t_[p_] != ':') fail("':' was expected after a member name");
      p_++;
      skipSpace();
      Json v = value(depth + 1);
      for (const auto& m : members)
        if (m.first == key) fail("duplicate member \"" + key + "\"");
      members.emplace_back(std::move(key), std::move(v));
      skipSpace();
      if (p_ < t_.size() && t_[p_] == ',') {
        p_++;
        continue;
      }
      if (p_ < t_.size() && t_[p_] == '}') {
        p_++;
        return Json(std::move(members));
      }
      fail("',' or '}' was expected in an object");
    }
  }

  Json array(int depth) {
    Json::Array items;
    p_++;  // [
    skipSpace();
    if (p_ < t_.size() && t_[p_] == ']') {
      p_++;
      return Json(std::move(items));
    }
    for (;;) {
      skipSpace();
      items.push_back(value(depth + 1));
      skipSpace();
      if (p_ < t_.size() && t_[p_] == ',') {
        p_++;
        continue;
      }
      if (p_ < t_.size() && t_[p_] == ']') {
        p_++;
        return Json(std::move(items));
      }
      fail("',' or ']' was expected in an array");
    }
  }

  static void appendUtf8(std::string& s, uint32_t c) {
    if (c < 0x80) {
      s += char(c);
    } else if (c < 0x800) {
      s += char(0xC0 | (c >> 6));
      s += char(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      s += char(0xE0 | (c >> 12));
      s += char(0x80 | ((c >> 6) & 0x3F));
      s += char(0x80 | (c & 0x3F));
    } else {
      s += char(0xF0 | (c >> 18));
      s += char(0x80 | ((c >> 12) & 0x3F));
      s += char(0x80 | ((c >> 6) & 0x3F));
      s += char(0x80 | (c & 0x3F));
    }
  }

  uint32_t hex4() {
    if (p_ + 4 > t_.size()) fail("a \\u escape needs four hex digits");
    uint32_t v = 0;
    for (int i = 0; i < 4; i++) {
      char c = t_[p_++];
      v <<= 4;
      if (c >= '0' && c <= '9') v |= uint32_t(c - '0');
      else if (c >= 'a' && c <= 'f') v |= uint32_t(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') v |= uint32_t(c - 'A' + 10);
      else fail("a \\u escape needs four hex digits");
    }
    return v;
  }

  std::string string() {
    std::string s;
    p_++;  // opening quote
    for (;;) {
      if (p_ >= t_.size()) fail("unterminated string");
      const unsigned char c = static_cast<unsigned char>(t_[p_]);
      if (c == '"') {
        p_++;
        return s;
      }
      if (c < 0x20) fail("control character in a string (escape it)");
      if (c != '\\') {
        s += char(c);
        p_++;
        continue;
      }
      p_++;
      if (p_ >= t_.size()) fail("unterminated escape");
      const char e = t_[p_++];
      switch (e) {
        case '"': s += '"'; break;
        case '\\': s += '\\'; break;
        case '/': s += '/'; break;
        case 'b': s += '\b'; break;
        case 'f': s += '\f'; break;
        case 'n': s += '\n'; break;
        case 'r': s += '\r'; break;
        case 't': s += '\t'; break;
        case 'u': {
          uint32_t cp = hex4();
          if (cp >= 0xD800 && cp < 0xDC00) {
            if (!consume("\\u")) fail("a high surrogate must be followed by a low one");
            const uint32_t lo = hex4();
            if (lo < 0xDC00 || lo >= 0xE000) fail("invalid low surrogate");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          } else if (cp >= 0xDC00 && cp < 0xE000) {
            fail("a lone low surrogate");
          }
          appendUtf8(s, cp);
          break;
        }
        default:
          fail(std::string("unknown escape '\\") + e + "'");
      }
    }
  }

  double number() {
    const std::size_t start = p_;
    if (t_[p_] == '-') p_++;
    if (p_ >= t_.size()) fail("a digit was expected");
    if (t_[p_] == '0') {
      p_++;
    } else if (t_[p_] >= '1' && t_[p_] <= '9') {
      while (p_ < t_.size() && t_[p_] >= '0' && t_[p_] <= '9') p_++;
    } else {
      fail("a digit was expected");
    }
    if (p_ < t_.size() && t_[p_] == '.') {
      p_++;
      if (p_ >= t_.size() || t_[p_] < '0' || t_[p_] > '9') fail("a digit was expected after '.'");
      while (p_ < t_.size() && t_[p_] >= '0' && t_[p_] <= '9') p_++;
    }
    if (p_ < t_.size() && (t_[p_] == 'e' || t_[p_] == 'E')) {
      p_++;
      if (p_ < t_.size() && (t_[p_] == '+' || t_[p_] == '-')) p_++;
      if (p_ >= t_.size() || t_[p_] < '0' || t_[p_] > '9') fail("a digit was expected in the exponent");
      while (p_ < t_.size() && t_[p_] >= '0' && t_[p_] <= '9') p_++;
    }
    double v = 0;
    const auto r = std::from_chars(t_.data() + start, t_.data() + p_, v);
    if (r.ec == std::errc::result_out_of_range) {
      p_ = start;
      fail("number out of range");
    }
    return v;
  }

  std::string_view t_;
  std::size_t p_ = 0;
};

void dumpString(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          static const char* hex = "0123456789abcdef";
          out += "\\u00";
          out += hex[c >> 4];
          out += hex[c & 15];
        } else {
          out += char(c);
        }
    }
  }
  out += '"';
}

void dumpNumber(std::string& out, double d) {
  if (!std::isfinite(d)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, d);  // shortest round trip
  out.append(buf, r.ptr);
}

}  // namespace

Json Json::parse(std::string_view text) { return Parser(text).document(); }

std::string Json::dump() const {
  std::string out;
  dumpTo(out);
  return out;
}

void Json::dumpTo(std::string& out) const {
  switch (type()) {
    case Type::Null: out += "null"; break;
    case Type::Bool: out += std::get<bool>(v_) ? "true" : "false"; break;
    case Type::Number: dumpNumber(out, std::get<double>(v_)); break;
    case Type::String: dumpString(out, std::get<std::string>(v_)); break;
    case Type::Array: {
      out += '[';
      bool first = true;
      for (const Json& j : std::get<Array>(v_)) {
        if (!first) out += ',';
        first = false;
        j.dumpTo(out);
      }
      out += ']';
      break;
    }
    case Type::Object: {
      out += '{';
      bool first = true;
      for (const Member& m : std::get<Object>(v_)) {
        if (!first) out += ',';
        first = false;
        dumpString(out, m.first);
        out += ':';
        m.second.dumpTo(out);
      }
      out += '}';
      break;
    }
  }
}

const char* Json::typeName(Type t) {
  switch (t) {
    case Type::Null: return "null";
    case Type::Bool: return "a boolean";
    case Type::Number: return "a number";
    case Type::String: return "a string";
    case Type::Array: return "an array";
    case Type::Object: return "an object";
  }
  return "?";
}

namespace {
[[noreturn]] void wrongType(Json::Type want, Json::Type have) {
  throw std::logic_error(std::string("JSON value is ") + Json::typeName(have) + ", not " +
                         Json::typeName(want));
}
}  // namespace

bool Json::asBool() const {
  if (!isBool()) wrongType(Type::Bool, type());
  return std::get<bool>(v_);
}
double Json::asNumber() const {
  if (!isNumber()) wrongType(Type::Number, type());
  return std::get<double>(v_);
}
const std::string& Json::asString() const {
  if (!isString()) wrongType(Type::String, type());
  return std::get<std::string>(v_);
}
const Json::Array& Json::asArray() const {
  if (!isArray()) wrongType(Type::Array, type());
  return std::get<Array>(v_);
}
Json::Array& Json::asArray() {
  if (!isArray()) wrongType(Type::Array, type());
  return std::get<Array>(v_);
}
const Json::Object& Json::asObject() const {
  if (!isObject()) wrongType(Type::Object, type());
  return std::get<Object>(v_);
}
Json::Object& Json::asObject() {
  if (!isObject()) wrongType(Type::Object, type());
  return std::get<Object>(v_);
}

const Json* Json::find(std::string_view key) const {
  if (!isObject()) return nullptr;
  for (const Member& m : std::get<Object>(v_))
    if (m.first == key) return &m.second;
  return nullptr;
}

Json& Json::operator[](std::string_view key) {
  if (isNull()) v_ = Object{};
  Object& o = asObject();
  for (Member& m : o)
    if (m.first == key) return m.second;
  o.emplace_back(std::string(key), Json());
  return o.back().second;
}

void Json::push(Json v) {
  if (isNull()) v_ = Array{};
  asArray().push_back(std::move(v));
}

std::size_t Json::size() const {
  if (isArray()) return std::get<Array>(v_).size();
  if (isObject()) return std::get<Object>(v_).size();
  return 0;
}

}  // namespace ppd
