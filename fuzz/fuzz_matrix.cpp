// control::load_matrix (CSV rows, commas or white space) on arbitrary bytes: a finite matrix of
// equal rows, or io::IoError.
#include "fuzz_util.hpp"
#include "mamm/control/load.hpp"

using namespace mamm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static fuzz::ScratchFile file("matrix", ".csv");
  const std::string& path = file.write(data, size);
  control::Sequence s;
  if (!fuzz::expect_success_or_io_error([&] { s = control::load_matrix(path, 30.0); })) return 0;
  if (s.values.rows() < 1 || s.values.cols() < 1)
    fuzz::fail("load_matrix returned an empty matrix");
  if (s.values.rows() > control::kMaxControlFrames)
    fuzz::fail("load_matrix exceeded kMaxControlFrames");
  if (!s.values.allFinite()) fuzz::fail("load_matrix returned a value that is not finite");
  return 0;
}
