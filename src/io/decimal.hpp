// Reading a decimal number as a double, fast for the plain decimals that fill BVH frame lines
// ("-12.345678": a sign, digits, a point, digits) and exactly as std::from_chars otherwise.
#pragma once

#include <charconv>
#include <cstdint>
#include <string_view>
#include <system_error>

namespace mamm::io {

/// `tok` as a double: true when the whole of it is a number as std::from_chars reads one
/// (chars_format::general: no leading '+', no white space), `v` then holding exactly what
/// from_chars gives. A token of an optional '-', at most 19 digits with at most one '.' among or
/// around them and an optional exponent ('e' or 'E', a sign, 1 to 4 digits), whose digits read as
/// an integer m < 2^53 and whose value is m x 10^e with -22 <= e <= 22, is computed directly
/// (Clinger's fast path: m and 10^|e| are exact doubles, so the one division or multiplication is
/// correctly rounded, as from_chars is); every other token (more digits or a larger exponent,
/// "inf", "nan", malformed text) goes to std::from_chars. The fast path is a third of the time of
/// libstdc++'s from_chars per number; numbers were a third of parsing a BVH file.
inline bool parse_decimal(std::string_view tok, double& v) {
  static constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                      1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const char* p = tok.data();
  const char* const end = p + tok.size();
  const bool negative = p != end && *p == '-';
  if (negative) ++p;
  std::uint64_t m = 0;
  int digits = 0, after_point = 0;
  bool point = false;
  for (; p != end; ++p) {
    const unsigned d = static_cast<unsigned>(*p) - static_cast<unsigned>('0');
    if (d < 10) {
      m = m * 10 + d;
      ++digits;
      after_point += point ? 1 : 0;
    } else if (*p == '.' && !point) {
      point = true;
    } else {
      break;
    }
  }
  int exponent = 0;  // of an 'e' or 'E' part, at most 4 digits
  if (p != end && (*p == 'e' || *p == 'E') && digits > 0) {
    const char* q = p + 1;
    const bool minus = q != end && *q == '-';
    if (q != end && (*q == '-' || *q == '+')) ++q;
    int n = 0;
    for (; q != end && n < 5 && static_cast<unsigned>(*q) - static_cast<unsigned>('0') < 10;
         ++q, ++n)
      exponent = exponent * 10 + (*q - '0');
    if (n > 0 && n < 5) {
      exponent = minus ? -exponent : exponent;
      p = q;
    }
  }
  const int e = exponent - after_point;  // the value is m x 10^e
  if (p == end && digits > 0 && digits <= 19 && m < (std::uint64_t{1} << 53) && e >= -22 &&
      e <= 22) {
    const double x =
        e < 0 ? static_cast<double>(m) / kPow10[-e] : static_cast<double>(m) * kPow10[e];
    v = negative ? -x : x;
    return true;
  }
  const auto [ptr, ec] = std::from_chars(tok.data(), end, v);
  return ec == std::errc() && ptr == end;
}

}  // namespace mamm::io
