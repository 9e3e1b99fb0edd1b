// The BVH reader's number parser (src/io/decimal.hpp): the same double as std::from_chars, bit for
// bit, on every token, and the same verdict on what is not a number.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "io/decimal.hpp"

namespace {

// from_chars' answer for the whole token (false: not entirely a number).
bool reference(const std::string& tok, double& v) {
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return ec == std::errc() && ptr == tok.data() + tok.size();
}

std::uint64_t bits(double x) {
  std::uint64_t b = 0;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// Fails the test unless parse_decimal agrees with from_chars on `tok`.
void expect_same(const std::string& tok) {
  double want = 0.0, got = 0.0;
  const bool ok_want = reference(tok, want);
  const bool ok_got = mamm::io::parse_decimal(tok, got);
  ASSERT_EQ(ok_got, ok_want) << "'" << tok << "'";
  if (ok_want && !std::isnan(want)) {
    ASSERT_EQ(bits(got), bits(want)) << "'" << tok << "': " << got << " vs " << want;
  }
}

}  // namespace

TEST(ParseDecimal, AgreesWithFromCharsOnEdgeCases) {
  for (const char* t : {"0",
                        "-0",
                        "0.0",
                        "-0.000000",
                        "1",
                        "-1",
                        "1.",
                        "-1.",
                        ".5",
                        "-.5",
                        ".",
                        "-",
                        "-.",
                        "",
                        "1.5.2",
                        "1e5",
                        "1E-5",
                        "-2.5e+3",
                        "inf",
                        "-inf",
                        "nan",
                        "NaN",
                        "0x10",
                        "1,5",
                        "1 ",
                        " 1",
                        "--1",
                        "12a",
                        "9007199254740991",
                        "9007199254740992",
                        "9007199254740993",
                        "0.9007199254740993",
                        "18446744073709551615",
                        "18446744073709551616",
                        "1234567890123456789",
                        "12345678901234567890",
                        "0.0000000000000000000001",
                        "0.00000000000000000000001",
                        "123.4567890123456789012",
                        "4503599627370496.5",
                        "0.1",
                        "0.2",
                        "0.3",
                        "2.2250738585072014",
                        "179769313486231570.0",
                        "00000000000000000001",
                        "-00000.00000000000000000009",
                        "1e22",
                        "1e23",
                        "1e-22",
                        "1e-23",
                        "12.5e-20",
                        "3E+0",
                        "7.800000000000003e-05",
                        "-1.6e-05",
                        "1e",
                        "1e+",
                        "1e-",
                        "e5",
                        ".e5",
                        "1.e5",
                        ".5e1",
                        "1e00001",
                        "1e0001",
                        "1e-0022",
                        "5e-324",
                        "1.7976931348623157e308",
                        "2e308"}) {
    expect_same(t);
  }
}

TEST(ParseDecimal, AgreesWithFromCharsOnBvhLikeAndRandomDecimals) {
  std::mt19937_64 rng(20261218);
  std::uniform_real_distribution<double> angle(-360.0, 360.0);
  std::uniform_int_distribution<int> precision(0, 17), exponent(-30, 30), digits(1, 24);
  char buf[64];
  for (int i = 0; i < 200000; ++i) {
    // As BVH writers print: %f / %.Nf of angles and positions.
    std::snprintf(buf, sizeof buf, "%.*f", precision(rng), angle(rng));
    expect_same(buf);
    // Any magnitude, printed with a fixed number of decimals.
    const double x = angle(rng) * std::pow(10.0, exponent(rng));
    std::snprintf(buf, sizeof buf, "%.*f", precision(rng), x);
    expect_same(buf);
    // Random digit strings with a point somewhere (long ones take the from_chars path).
    std::string s = (rng() & 1) ? "-" : "";
    const int n = digits(rng);
    const int point = static_cast<int>(rng() % static_cast<std::uint64_t>(n + 1));
    for (int k = 0; k < n; ++k) {
      if (k == point) s += '.';
      s += static_cast<char>('0' + rng() % 10);
    }
    expect_same(s);
    // With an exponent, as shortest round-trip writers print small numbers.
    std::snprintf(buf, sizeof buf, "%.*e", precision(rng), x);
    expect_same(buf);
    std::snprintf(buf, sizeof buf, "%.17g", angle(rng) * std::pow(10.0, exponent(rng)));
    expect_same(buf);
  }
}
