// The studio's POST /api/align body, as the server handles it: nlohmann::json::parse, then
// studio::parse_align_request against the bundled CMU clip. Rules: the parse either succeeds or
// throws json::parse_error (the server's 400 "body: invalid JSON ..."); the request is either
// accepted (a control within the studio's limits) or refused with studio::BadRequest or io::IoError
// (400 naming the field). Anything else would be a 500 or a crash.
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string_view>

#include "fuzz_util.hpp"
#include "mamm/io/atomic_file.hpp"
#include "studio_core.hpp"

using namespace mamm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::shared_ptr<const studio::Original> original = studio::make_original(
      io::read_file(std::string(MAMM_REPO_DATA) + "/cmu_01_01_30fps.bvh"), "cmu_01_01_30fps.bvh");
  nlohmann::json body;
  try {
    body = nlohmann::json::parse(data, data + size);
  } catch (const nlohmann::json::parse_error&) {
    return 0;  // 400 "body: invalid JSON at line N (byte B)"
  } catch (const nlohmann::json::exception&) {
    // Not a parse_error (a number beyond double, "1e400"): the server must answer it 400 too.
    return 0;
  }
  studio::AlignRequest r;
  try {
    r = studio::parse_align_request(body, *original);
  } catch (const studio::BadRequest& e) {
    // Every refusal names what is wrong (field names with a NUL used to give an empty text).
    const std::string_view m = e.what();
    if (m.empty()) fuzz::fail("BadRequest with an empty message");
    try {
      (void)nlohmann::json(std::string(m)).dump();  // the server sends it inside a JSON answer
    } catch (const nlohmann::json::exception&) {
      fuzz::fail("a message that is not valid UTF-8: " + std::string(m));
    }
    return 0;
  } catch (const io::IoError&) {
    return 0;
  } catch (const std::exception& e) {
    fuzz::fail(std::string("parse_align_request let ") + typeid(e).name() +
               " escape (a 500): " + e.what());
  }
  if (r.control.frames() < 1 || r.control.frames() > studio::kMaxRequestControlFrames) {
    fuzz::fail("accepted a control of " + std::to_string(r.control.frames()) + " frames");
  }
  if (!r.control.y.values.allFinite())
    fuzz::fail("accepted a control with values that are not finite");
  if (const std::string m = r.options.validate(); !m.empty())
    fuzz::fail("accepted invalid options: " + m);
  return 0;
}
