#include "access.hpp"

#include <algorithm>
#include <cctype>
#include <initializer_list>
#include <random>

namespace mamm::studio {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::string make_token() {
  std::random_device rd;
  std::string t;
  static constexpr char kHex[] = "0123456789abcdef";
  for (int i = 0; i < 4; ++i) {
    const unsigned v = rd();  // 32 bits each
    for (int k = 0; k < 8; ++k) t += kHex[(v >> (4 * k)) & 0xf];
  }
  return t;
}

// True when `s` is one of `names` followed by ":PORT".
bool is_name_and_port(const std::string& s, std::initializer_list<std::string_view> names,
                      int port) {
  const size_t colon = s.rfind(':');
  if (colon == std::string::npos || s.substr(colon + 1) != std::to_string(port)) return false;
  const std::string_view name = std::string_view(s).substr(0, colon);
  return std::find(names.begin(), names.end(), name) != names.end();
}

bool host_allowed(std::string_view host, int port) {
  return is_name_and_port(lower(trim(host)), {"127.0.0.1", "localhost", "[::1]"}, port);
}

bool origin_allowed(std::string_view origin, int port) {
  return is_name_and_port(lower(trim(origin)),
                          {"http://127.0.0.1", "http://localhost", "http://[::1]"}, port);
}

bool token_equal(std::string_view a, std::string_view b) {
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  for (size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i]) ^
            static_cast<unsigned char>(i < b.size() ? b[i] : static_cast<char>(~a[i]));
  }
  return diff == 0;
}

std::string token_cookie_name(int port) { return "mamm-token-" + std::to_string(port); }

std::optional<std::string> request_token(std::string_view authorization, std::string_view cookie,
                                         int port) {
  const std::string_view auth = trim(authorization);
  if (auth.size() > 7 && lower(auth.substr(0, 7)) == "bearer ")
    return std::string(trim(auth.substr(7)));
  const std::string name = token_cookie_name(port) + "=";
  while (!cookie.empty()) {
    const size_t semi = cookie.find(';');
    const std::string_view pair = trim(cookie.substr(0, semi));
    if (pair.substr(0, name.size()) == name) return std::string(pair.substr(name.size()));
    if (semi == std::string_view::npos) break;
    cookie.remove_prefix(semi + 1);
  }
  return std::nullopt;
}

std::string media_type(std::string_view content_type) {
  return lower(trim(content_type.substr(0, content_type.find(';'))));
}

}  // namespace mamm::studio
