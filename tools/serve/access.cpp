#include "access.hpp"

#include <sys/random.h>

#include <algorithm>
#include <cctype>
#include <stdexcept>

namespace ppd::serve {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return out;
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

}  // namespace

std::string hostWithoutPort(std::string_view host) {
  host = trimmed(host);
  if (!host.empty() && host.front() == '[') {
    const std::size_t close = host.find(']');
    if (close != std::string_view::npos) host = host.substr(0, close + 1);
  } else if (const std::size_t colon = host.rfind(':'); colon != std::string_view::npos) {
    host = host.substr(0, colon);
  }
  std::string name = lower(host);
  if (!name.empty() && name.back() == '.') name.pop_back();  // "localhost." is localhost
  return name;
}

void AccessPolicy::allowHost(std::string name) {
  name = lower(name);
  if (!name.empty() && std::find(hosts_.begin(), hosts_.end(), name) == hosts_.end()) hosts_.push_back(name);
}

bool AccessPolicy::hostAllowed(const char* host_header) const {
  if (!host_header) return true;
  const std::string name = hostWithoutPort(host_header);
  return std::find(hosts_.begin(), hosts_.end(), name) != hosts_.end();
}

bool AccessPolicy::tokenAccepted(const char* query_token, const char* authorization, const char* cookie) const {
  if (token_.empty()) return true;
  if (query_token && sameSecret(query_token, token_)) return true;
  if (authorization) {
    std::string_view a = trimmed(authorization);
    constexpr std::string_view kBearer = "bearer ";
    if (a.size() > kBearer.size() && lower(a.substr(0, kBearer.size())) == kBearer &&
        sameSecret(trimmed(a.substr(kBearer.size())), token_))
      return true;
  }
  return cookie && sameSecret(cookieValue(cookie, kCookie), token_);
}

std::string cookieValue(std::string_view header, std::string_view name) {
  while (!header.empty()) {
    const std::size_t semi = header.find(';');
    const std::string_view pair = trimmed(header.substr(0, semi));
    const std::size_t eq = pair.find('=');
    if (eq != std::string_view::npos && trimmed(pair.substr(0, eq)) == name)
      return std::string(trimmed(pair.substr(eq + 1)));
    if (semi == std::string_view::npos) break;
    header.remove_prefix(semi + 1);
  }
  return "";
}

std::string newToken() {
  unsigned char bytes[16];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
    if (n <= 0) throw std::runtime_error("no random bytes for the access token");
    got += std::size_t(n);
  }
  static const char* const kHex = "0123456789abcdef";
  std::string out;
  for (const unsigned char b : bytes) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

bool sameSecret(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); i++) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace ppd::serve
