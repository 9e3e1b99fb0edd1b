// control::parse_labels (segments "walk:60 jump:1.5s" or one label per line) on arbitrary text: a
// one-hot sequence, or io::IoError.
#include <string>

#include "fuzz_util.hpp"
#include "mamm/control/load.hpp"

using namespace mamm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  control::Sequence s;
  if (!fuzz::expect_success_or_io_error(
          [&] { s = control::parse_labels(text, "fuzz.labels", 30.0); }))
    return 0;
  if (s.values.rows() < 1 || s.values.rows() > control::kMaxControlFrames)
    fuzz::fail("parse_labels: bad frame count");
  if (static_cast<size_t>(s.values.cols()) != s.labels.size())
    fuzz::fail("parse_labels: columns != labels");
  if ((s.values.rowwise().sum().array() != 1.0).any())
    fuzz::fail("parse_labels: a frame is not one-hot");
  return 0;
}
