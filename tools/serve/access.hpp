// Who `ppd-diary serve` answers. Two checks, both on every request:
// - the Host header must name this server (a loopback name, an address it
//   listens on, or a name the user gave with --allow-host), so that a page
//   elsewhere whose DNS name was rebound to this machine is refused;
// - off loopback (or with --token-file), the request must carry the
//   server's secret token: once in the URL the server printed (?token=),
//   after which a cookie carries it, or as "Authorization: Bearer TOKEN"
//   from a script. Anyone on the network could otherwise read the diary.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace ppd::serve {

class AccessPolicy {
 public:
  // Host names are compared lower-case, without the port; IPv6 literals
  // are spelt with brackets ("[::1]") as a Host header has them.
  void allowHost(std::string name);
  void requireToken(std::string token) { token_ = std::move(token); }
  const std::string& token() const { return token_; }
  bool needsToken() const { return !token_.empty(); }

  // A request without Host (HTTP/1.0) is no browser's and is let through.
  bool hostAllowed(const char* host_header) const;
  // The token from a query's "token", an Authorization or a Cookie header;
  // true when none is needed.
  bool tokenAccepted(const char* query_token, const char* authorization, const char* cookie) const;

  static constexpr const char* kCookie = "ppd_token";

 private:
  std::vector<std::string> hosts_;
  std::string token_;
};

// "Example.COM:8470" -> "example.com"; "[::1]:80" -> "[::1]".
std::string hostWithoutPort(std::string_view host_header);
// The value of one cookie in a Cookie header, or "".
std::string cookieValue(std::string_view cookie_header, std::string_view name);
// 32 hex digits from the kernel's random source.
std::string newToken();
// Equal strings, in a time that does not say how much of them matched.
bool sameSecret(std::string_view a, std::string_view b);

}  // namespace ppd::serve
