// control::load_wave (CSV/text, or JSON {"fps", "values"}) on arbitrary bytes: a sequence of one
// finite column, or io::IoError.
#include <cmath>

#include "fuzz_util.hpp"
#include "mamm/control/load.hpp"

using namespace mamm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static fuzz::ScratchFile file("wave", ".wave");  // content decides: '{' is JSON, else CSV
  const std::string& path = file.write(data, size);
  control::Sequence s;
  if (!fuzz::expect_success_or_io_error([&] { s = control::load_wave(path, 30.0); })) return 0;
  if (s.values.rows() < 1 || s.values.cols() != 1) fuzz::fail("load_wave returned a bad shape");
  if (s.values.rows() > control::kMaxControlFrames)
    fuzz::fail("load_wave exceeded kMaxControlFrames");
  if (!s.values.allFinite()) fuzz::fail("load_wave returned a value that is not finite");
  if (!(s.fps > 0.0) || !std::isfinite(s.fps)) fuzz::fail("load_wave returned a bad rate");
  return 0;
}
