// pipeline::parse_library_cache on arbitrary bytes, twice: as a whole cache file, and as the
// payload under a header made valid for it (the right length and checksum), so that the fuzzer
// reaches the field reader behind the checksum. Rules: it returns a cache or throws io::IoError
// (never std::bad_alloc: counts are checked against the bytes left first); a cache it returns is
// consistent (every clip's frames inside X, rotations and translations for every frame and joint)
// and what format_library_cache writes for it parses back to the same bytes.
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "fuzz_util.hpp"
#include "mamm/pipeline/library_cache.hpp"

using namespace mamm;

namespace {

void check(std::string_view bytes) {
  pipeline::LibraryCache c;
  const bool ok = fuzz::expect_success_or_io_error(
      [&] { c = pipeline::parse_library_cache(bytes, "fuzz.mammcache"); });
  if (!ok) return;
  const pipeline::PreparedOriginal& o = c.original;
  if (o.clips.empty() || o.clips.size() != c.files.size())
    fuzz::fail("parse_library_cache returned a clip table unlike its file table");
  int at = 0;
  for (const pipeline::OriginalClip& clip : o.clips) {
    if (clip.first != at || clip.frames < 1) fuzz::fail("clips that do not tile X");
    at += clip.frames;
  }
  if (at != o.frames()) fuzz::fail("clips that do not cover X");
  if (o.motion.translations.rows() != o.frames() ||
      o.motion.rotations.size() !=
          static_cast<size_t>(o.frames()) * static_cast<size_t>(o.motion.joints()))
    fuzz::fail("a motion of another length than X");
  (void)o.clip_of(o.frames() - 1);
  const std::string again = pipeline::format_library_cache(c);
  pipeline::LibraryCache back;
  try {
    back = pipeline::parse_library_cache(again, "again.mammcache");
  } catch (const io::IoError& e) {
    fuzz::fail(std::string("format_library_cache wrote a cache parse_library_cache refuses: ") +
               e.what());
  }
  if (pipeline::format_library_cache(back) != again)
    fuzz::fail("a cache does not round-trip to the same bytes");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  check(in);
  // The same bytes as a payload (past a header of their own, when they carry one).
  const std::string_view payload =
      in.size() >= 32 && in.substr(0, 8) == "MAMMLIBC" ? in.substr(32) : in;
  std::string file = "MAMMLIBC";
  const std::uint32_t version = pipeline::kLibraryCacheVersion, reserved = 0;
  const std::uint64_t length = payload.size(), hash = pipeline::hash_bytes(payload);
  file.append(reinterpret_cast<const char*>(&version), sizeof version);
  file.append(reinterpret_cast<const char*>(&reserved), sizeof reserved);
  file.append(reinterpret_cast<const char*>(&length), sizeof length);
  file.append(reinterpret_cast<const char*>(&hash), sizeof hash);
  file.append(payload);
  check(file);
  return 0;
}
