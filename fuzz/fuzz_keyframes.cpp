// control::load_keyframes ({"soft", "hard", "negative"}) on arbitrary bytes: constraints, or
// io::IoError naming the field. A 120 fps original with 3 trimmed frames exercises the time maths.
#include "fuzz_util.hpp"
#include "mamm/control/keyframes.hpp"

using namespace mamm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static fuzz::ScratchFile file("keyframes", ".json");
  const std::string& path = file.write(data, size);
  control::KeyframeTiming timing;
  timing.fps = 30.0;
  timing.original_fps = 120.0;
  timing.trimmed = 3;
  fuzz::expect_success_or_io_error([&] { (void)control::load_keyframes(path, timing); });
  return 0;
}
