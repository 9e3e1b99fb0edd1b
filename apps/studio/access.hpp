// Who may talk to the studio (docs/studio.md, "Access"): the checks a local server needs so that
// other web sites cannot drive it. HTTP-free: the server (server.cpp) applies them to each request
// before routing.
//  - Host: only the studio's own address (127.0.0.1:PORT, localhost:PORT, [::1]:PORT), which
//    defeats DNS rebinding (a hostile name that resolves to 127.0.0.1 arrives with its own Host).
//  - Origin: a request that carries one must come from the studio's own page.
//  - Token: a per-launch secret (as Jupyter's) in "Authorization: Bearer TOKEN" or the cookie the
//    page gets when it is opened with ?token=TOKEN.
//  - Content types: JSON endpoints take application/json, the BVH upload its own types; the form
//    types that browsers may send across sites are refused.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace mamm::studio {

/// 32 hex digits (128 bits) from std::random_device (the kernel's generator on Linux).
std::string make_token();

/// True when `host` (a Host header) is the studio's own address on `port`.
bool host_allowed(std::string_view host, int port);

/// True when `origin` (an Origin header) is the studio's own page on `port`.
bool origin_allowed(std::string_view origin, int port);

/// Compares two tokens in time independent of where they differ.
bool token_equal(std::string_view a, std::string_view b);

/// The name of the cookie that carries the token for the studio on `port` (browsers share
/// cookies between the ports of one host, so the name holds the port).
std::string token_cookie_name(int port);

/// The token in "Authorization: Bearer T", or in the Cookie header's token cookie; nothing when
/// neither holds one.
std::optional<std::string> request_token(std::string_view authorization, std::string_view cookie,
                                         int port);

/// "type/subtype" of a Content-Type header, lower case, without parameters ("" when empty).
std::string media_type(std::string_view content_type);

}  // namespace mamm::studio
