// A library original read file by file, and its prepared features cached in one binary file next
// to it, so that a second alignment against the same files and options skips parsing and
// preparing them (issue 19, item 4; docs/libraries.md).
//
// The cache holds exactly what prepare_library produced (the working-rate motion, X, contacts,
// swing clearance, floor, clip table) and the BVH reader's warnings, keyed by what shaped them:
// the preparation options, the mamm version and the preparation code's hash (preparation_key), each
// source file's name as given, size, modification time and content hash (hash_bytes of its bytes),
// and the first clip's skeleton hash. A cache is used only when every one of these matches;
// anything else is a miss, and the library is prepared from the files and the cache rewritten.
//
// File format (version kLibraryCacheVersion), little-endian throughout:
//   bytes 0-7    magic "MAMMLIBC"
//   bytes 8-11   u32 format version
//   bytes 12-15  u32 0 (reserved)
//   bytes 16-23  u64 payload length P; the file is exactly 32 + P bytes
//   bytes 24-31  u64 hash_bytes of the payload
//   bytes 32-    the payload: key text, skeleton hash, file table, warnings, then the prepared
//                original field by field (strings and arrays as a u64 count then the items;
//                matrices as u64 rows, u64 cols, then the doubles column-major; doubles as their
//                IEEE-754 bits, so a cached value is bit-identical to the prepared one)
// Every count is checked against the bytes left before anything is allocated.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "mamm/motion/skeleton.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::pipeline {

/// The format version written in the header; a cache of any other version is rebuilt.
inline constexpr std::uint32_t kLibraryCacheVersion = 2;

/// One source file as the cache knows it.
struct CachedFile {
  std::string name;           ///< the path as given (clip names and messages use it)
  std::uint64_t size = 0;     ///< bytes
  std::int64_t mtime_ns = 0;  ///< modification time, nanoseconds since the file clock's epoch
  std::uint64_t hash = 0;     ///< hash_bytes of the file's bytes
};

/// What a cache file holds.
struct LibraryCache {
  std::string key;                    ///< preparation_key of the options it was prepared with
  std::uint64_t skeleton_hash = 0;    ///< skeleton_hash of the first clip's skeleton
  std::vector<CachedFile> files;      ///< one per clip, in the library's order
  std::vector<std::string> warnings;  ///< the BVH reader's warnings while preparing, in order
  PreparedOriginal original;          ///< prepare_library's result
};

/// A 64-bit hash of `bytes`, continuing from `hash` (FNV's offset basis by default): FNV-1a on
/// 8-byte little-endian words (each word xored in, times the FNV prime, then the high half xored
/// into the low) and on the trailing bytes one at a time. Every step is a bijection of the state,
/// so a change of any one word always changes the hash; about 8 times FNV-1a's byte-wise speed.
/// Detects changed files and damaged caches; not meant to resist a chosen collision.
std::uint64_t hash_bytes(std::string_view bytes, std::uint64_t hash = 0xcbf29ce484222325ULL);

/// A hash of what makes two skeletons share one layout and one output: joint names, parents,
/// channels, OFFSETs and end sites.
std::uint64_t skeleton_hash(const motion::Skeleton& skeleton);

/// The options that shape preparation, as one line: the mamm version, the preparation revision
/// and the preparation code's hash (its sources, compiler and flags, taken at build time), then
/// fps, trim, range, up axis and patch length ("mamm 0.1.0 prep 1 code 3f2a...; fps 30; trim
/// auto; ..."). Two runs whose keys are equal prepare the same files to the same bits.
std::string preparation_key(const RunOptions& options);

/// The cache file's bytes (header and payload).
std::string format_library_cache(const LibraryCache& cache);

/// Reads a cache file's bytes; throws io::IoError naming `name` for anything but a complete,
/// consistent cache of this version: a wrong magic or version, a length that does not match the
/// file, a checksum that does not, a count past the end, an inconsistent original (frames, shapes,
/// joint indices, clip table).
LibraryCache parse_library_cache(std::string_view bytes, const std::string& name);

/// How a library's cache is chosen (`--cache`, Python `cache=`).
struct CacheChoice {
  /// "auto": `<FOLDER>/.mamm-cache/library.mammcache` when the motion is one folder, no cache
  /// otherwise; "off": none; anything else: that file.
  std::string mode = "auto";
};

/// The cache file for `motion_args` (the motion paths as given, before expand_motion_paths)
/// under `choice`, or empty for none.
std::string library_cache_path(const CacheChoice& choice,
                               const std::vector<std::string>& motion_args);

/// A library read from its files (or its cache).
struct LibraryRead {
  PreparedOriginal original;
  /// What happened with the cache, one line for the front end to print ("read the library's
  /// features from the cache F"), empty without a cache.
  std::string cache_note;
  bool from_cache = false;  ///< true on a hit
};

/// The library of `paths` (expanded, each a BVH file) prepared under `options`: from the cache
/// `cache_path` when it matches the files and options, else read file by file (each file's text
/// parsed, prepared and dropped before the next is read) and, with a cache_path, the cache written
/// atomically. A cache that is unreadable or corrupt adds a warning and is rebuilt; one that
/// cannot be written (a read-only folder) adds a warning and the run goes on without it. Errors
/// in the files are prepare_library's (io::IoError naming the file). `warnings` (when given)
/// receives each warning, one line, as it arises, also when an error follows: the cache's own (an
/// unreadable cache, one that could not be written) and the BVH reader's (replayed from the cache
/// on a hit).
LibraryRead read_library(const std::vector<std::string>& paths, const RunOptions& options,
                         const std::string& cache_path,
                         std::vector<std::string>* warnings = nullptr);

}  // namespace mamm::pipeline
