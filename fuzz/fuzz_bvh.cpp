// io::parse_bvh on arbitrary text. Rules: it returns a motion or throws io::IoError; a motion it
// returns is consistent, encodes to features, and what format_bvh writes for it reads back with the
// same joints, frames and rate (the writer's "safe subset" must stay readable).
#include <cmath>
#include <string>
#include <string_view>

#include "fuzz_util.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/motion/features.hpp"

using namespace mamm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  motion::Motion m;
  const bool ok = fuzz::expect_success_or_io_error([&] { m = io::parse_bvh(text, "fuzz.bvh"); });
  if (!ok) return 0;
  if (m.frames() < 1 || m.joints() < 1) fuzz::fail("parse_bvh returned an empty motion");
  if (!(m.fps > 0.0) || !std::isfinite(m.fps))
    fuzz::fail("parse_bvh returned a motion without a finite rate");
  // What the motion control loader (control::load_motion) does with a parsed file.
  fuzz::expect_success_or_io_error([&] { (void)motion::encode(m, motion::feature_layout(m)); },
                                   fuzz::Allow::IoErrorOrInvalidArgument);
  std::string written;
  fuzz::expect_success_or_io_error([&] { written = io::format_bvh(m); });
  if (written.empty()) return 0;
  motion::Motion back;
  try {
    back = io::parse_bvh(written, "rewritten.bvh");
  } catch (const io::IoError& e) {
    fuzz::fail(std::string("format_bvh wrote a file parse_bvh refuses: ") + e.what());
  }
  if (back.frames() != m.frames() || back.joints() != m.joints()) {
    fuzz::fail("format_bvh round trip changed the frame or joint count: " +
               std::to_string(m.frames()) + "x" + std::to_string(m.joints()) + " -> " +
               std::to_string(back.frames()) + "x" + std::to_string(back.joints()));
  }
  // The Frame Time is written with at least 8 significant digits; reading it back may snap the rate
  // to a whole one within 0.01 % (parse_bvh's rule for rounded exporters' values).
  if (!(std::abs(back.fps - m.fps) <= 2e-4 * m.fps)) {
    fuzz::fail("format_bvh round trip changed the rate: " + std::to_string(m.fps) + " fps -> " +
               std::to_string(back.fps));
  }
  return 0;
}
