// A library read file by file and its feature cache (issue 19, item 4; docs/libraries.md): a
// cached library is bit-identical to a fresh prepare_library (X, motion, contacts, swing, floor,
// clips); a file changed (even with its size and time kept), added or removed, or an option that
// shapes preparation, rebuilds it; a truncated or corrupt cache warns once, naming the file, and
// gives the fresh result; a place where no cache can be written warns and still prepares.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/pipeline/library_cache.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "test_data.hpp"

using namespace mamm;
namespace fs = std::filesystem;

namespace {

// Bitwise equality of two matrices (shape and every double's bits).
::testing::AssertionResult same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure()
           << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x" << b.cols();
  }
  if (a.size() > 0 && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) != 0)
    return ::testing::AssertionFailure() << "the values differ";
  return ::testing::AssertionSuccess();
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0);
}

void expect_identical(const pipeline::PreparedOriginal& a, const pipeline::PreparedOriginal& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.source_frames, b.source_frames);
  EXPECT_EQ(a.source_fps, b.source_fps);
  EXPECT_EQ(a.trimmed, b.trimmed);
  EXPECT_EQ(a.trimmed_outliers, b.trimmed_outliers);
  EXPECT_TRUE(same_bits(a.X, b.X)) << "X";
  EXPECT_TRUE(same_bits(a.motion.translations, b.motion.translations)) << "translations";
  EXPECT_TRUE(same_bits(a.motion.rotations, b.motion.rotations)) << "rotations";
  EXPECT_EQ(a.motion.fps, b.motion.fps);
  ASSERT_EQ(a.motion.joints(), b.motion.joints());
  for (int j = 0; j < a.motion.joints(); ++j) {
    const motion::Joint& ja = a.motion.skeleton.joints[static_cast<size_t>(j)];
    const motion::Joint& jb = b.motion.skeleton.joints[static_cast<size_t>(j)];
    EXPECT_EQ(ja.name, jb.name);
    EXPECT_EQ(ja.parent, jb.parent);
    EXPECT_EQ(ja.offset, jb.offset);
    EXPECT_EQ(ja.channels, jb.channels);
    EXPECT_EQ(ja.end_site.has_value(), jb.end_site.has_value());
    if (ja.end_site && jb.end_site) {
      EXPECT_EQ(*ja.end_site, *jb.end_site);
    }
  }
  EXPECT_EQ(a.layout.rotation_joints, b.layout.rotation_joints);
  EXPECT_EQ(a.layout.position_scale, b.layout.position_scale);
  EXPECT_EQ(a.layout.heading_weight, b.layout.heading_weight);
  EXPECT_EQ(a.layout.up.axis, b.layout.up.axis);
  EXPECT_EQ(a.layout.up.positive, b.layout.up.positive);
  EXPECT_EQ(a.layout.start_position, b.layout.start_position);
  EXPECT_EQ(a.layout.start_heading, b.layout.start_heading);
  EXPECT_EQ(a.layout.forward_axis, b.layout.forward_axis);
  ASSERT_EQ(a.feet.legs.size(), b.feet.legs.size());
  for (size_t i = 0; i < a.feet.legs.size(); ++i) {
    EXPECT_EQ(a.feet.legs[i].side, b.feet.legs[i].side);
    EXPECT_EQ(a.feet.legs[i].hip, b.feet.legs[i].hip);
    EXPECT_EQ(a.feet.legs[i].knee, b.feet.legs[i].knee);
    EXPECT_EQ(a.feet.legs[i].ankle, b.feet.legs[i].ankle);
    EXPECT_EQ(a.feet.legs[i].toe, b.feet.legs[i].toe);
  }
  EXPECT_EQ(a.feet.how, b.feet.how);
  EXPECT_EQ(std::memcmp(&a.floor, &b.floor, sizeof a.floor), 0) << a.floor << " vs " << b.floor;
  EXPECT_TRUE(same_bits(a.contacts, b.contacts)) << "contacts";
  EXPECT_EQ(std::memcmp(&a.swing.floor, &b.swing.floor, sizeof(double)), 0);
  EXPECT_TRUE(same_bits(a.swing.min_speed, b.swing.min_speed)) << "swing speeds";
  EXPECT_TRUE(same_bits(a.swing.height, b.swing.height)) << "swing heights";
  EXPECT_EQ(std::memcmp(&a.swing.ground, &b.swing.ground, sizeof(double)), 0) << "ground";
  EXPECT_EQ(std::memcmp(&a.swing.stance_top, &b.swing.stance_top, sizeof(double)), 0)
      << "stance top";
  ASSERT_EQ(a.clips.size(), b.clips.size());
  for (size_t i = 0; i < a.clips.size(); ++i) {
    EXPECT_EQ(a.clips[i].name, b.clips[i].name);
    EXPECT_EQ(a.clips[i].first, b.clips[i].first);
    EXPECT_EQ(a.clips[i].frames, b.clips[i].frames);
    EXPECT_EQ(a.clips[i].source_frames, b.clips[i].source_frames);
    EXPECT_EQ(a.clips[i].source_fps, b.clips[i].source_fps);
    EXPECT_EQ(a.clips[i].trimmed, b.clips[i].trimmed);
    EXPECT_EQ(a.clips[i].trimmed_outliers, b.clips[i].trimmed_outliers);
  }
}

// The repository's two CMU takes copied into a fresh folder of their own.
class LibraryCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("mamm-library-cache-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    for (const char* f : {"cmu_01_01_30fps.bvh", "cmu_01_03_30fps_12s.bvh"})
      fs::copy_file(test::repo_data() / f, dir_ / f);
    options_.fps = 30.0;
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }

  std::vector<std::string> paths() const { return pipeline::expand_motion_paths({dir_.string()}); }
  std::string cache() const { return pipeline::library_cache_path({"auto"}, {dir_.string()}); }
  // prepare_library on the folder's files read the old way, all at once.
  pipeline::PreparedOriginal fresh(const pipeline::RunOptions& o) const {
    std::vector<motion::Motion> sources;
    const std::vector<std::string> names = paths();
    for (const std::string& p : names) sources.push_back(io::read_bvh(p));
    return pipeline::prepare_library(sources, names, o);
  }
  // read_library on the folder with its cache; its warnings into warnings_.
  pipeline::LibraryRead read(const pipeline::RunOptions& o) {
    warnings_.clear();
    return pipeline::read_library(paths(), o, cache(), &warnings_);
  }
  std::string cache_bytes() const { return io::read_file(cache()); }
  void write_cache(const std::string& bytes) const {
    std::ofstream(cache(), std::ios::binary | std::ios::trunc) << bytes;
  }

  fs::path dir_;
  pipeline::RunOptions options_;
  std::vector<std::string> warnings_;
};

}  // namespace

TEST(LibraryCachePath, AutoCachesAFolderOnly) {
  const std::string folder = test::repo_data().string();
  EXPECT_EQ(pipeline::library_cache_path({"auto"}, {folder}),
            (test::repo_data() / ".mamm-cache" / "library.mammcache").string());
  EXPECT_EQ(pipeline::library_cache_path({"auto"}, {folder + "/cmu_01_01_30fps.bvh"}), "");
  EXPECT_EQ(pipeline::library_cache_path({"auto"}, {folder, folder}), "");
  EXPECT_EQ(pipeline::library_cache_path({"off"}, {folder}), "");
  EXPECT_EQ(pipeline::library_cache_path({"my.cache"}, {folder + "/a.bvh"}), "my.cache");
}

TEST(LibraryCacheKey, NamesEveryOptionThatShapesPreparationAndNoOther) {
  const pipeline::RunOptions base;
  const std::string k = pipeline::preparation_key(base);
  auto differs = [&](auto change) {
    pipeline::RunOptions o = base;
    change(o);
    return pipeline::preparation_key(o) != k;
  };
  EXPECT_TRUE(differs([](pipeline::RunOptions& o) { o.fps = 24.0; }));
  EXPECT_TRUE(differs([](pipeline::RunOptions& o) { o.fps = 30.000000000000004; }));
  EXPECT_TRUE(differs([](pipeline::RunOptions& o) { o.trim = 0; }));
  EXPECT_TRUE(differs([](pipeline::RunOptions& o) { o.range = pipeline::SecondsRange{0.0, 5.0}; }));
  EXPECT_TRUE(differs([](pipeline::RunOptions& o) { o.up = motion::UpAxis{2, true}; }));
  EXPECT_TRUE(differs([](pipeline::RunOptions& o) { o.up = motion::UpAxis{1, false}; }));
  EXPECT_TRUE(differs([](pipeline::RunOptions& o) { o.align.patch = 7; }));
  // Options of the alignment itself do not touch the prepared original.
  EXPECT_FALSE(differs([](pipeline::RunOptions& o) { o.align.alpha = 0.25; }));
  EXPECT_FALSE(differs([](pipeline::RunOptions& o) { o.foot_lock = false; }));
  EXPECT_FALSE(differs([](pipeline::RunOptions& o) { o.sigma = 4.0; }));
}

TEST_F(LibraryCacheTest, FormatAndParseRoundTripBitForBit) {
  const pipeline::PreparedOriginal lib = fresh(options_);
  ASSERT_EQ(lib.clips.size(), 2u);
  pipeline::LibraryCache c;
  c.key = pipeline::preparation_key(options_);
  c.skeleton_hash = pipeline::skeleton_hash(lib.motion.skeleton);
  c.files = {{"a.bvh", 1, 2, 3}, {"b.bvh", 4, -5, 6}};
  c.warnings = {"a.bvh:7: a warning"};
  c.original = lib;
  const pipeline::LibraryCache back =
      pipeline::parse_library_cache(pipeline::format_library_cache(c), "x.mammcache");
  EXPECT_EQ(back.key, c.key);
  EXPECT_EQ(back.skeleton_hash, c.skeleton_hash);
  ASSERT_EQ(back.files.size(), 2u);
  EXPECT_EQ(back.files[1].name, "b.bvh");
  EXPECT_EQ(back.files[1].size, 4u);
  EXPECT_EQ(back.files[1].mtime_ns, -5);
  EXPECT_EQ(back.files[1].hash, 6u);
  EXPECT_EQ(back.warnings, c.warnings);
  expect_identical(back.original, lib);
}

TEST_F(LibraryCacheTest, TheSecondReadComesFromTheCacheBitIdentical) {
  const pipeline::PreparedOriginal want = fresh(options_);
  const pipeline::LibraryRead first = read(options_);
  EXPECT_FALSE(first.from_cache);
  EXPECT_TRUE(warnings_.empty()) << warnings_.front();
  EXPECT_EQ(first.cache_note, "wrote the library's features to the cache " + cache());
  ASSERT_TRUE(fs::is_regular_file(cache()));
  expect_identical(first.original, want);  // the streaming read is prepare_library's result

  const pipeline::LibraryRead second = read(options_);
  EXPECT_TRUE(second.from_cache);
  EXPECT_TRUE(warnings_.empty());
  EXPECT_EQ(second.cache_note, "read the library's features from the cache " + cache());
  expect_identical(second.original, want);
}

TEST_F(LibraryCacheTest, AChangedFileRebuildsEvenWithItsSizeAndTimeKept) {
  ASSERT_FALSE(read(options_).from_cache);
  // One digit of the last frame line changed, the size and the modification time put back: only
  // the content hash sees it.
  const std::string p = paths()[1];
  const fs::file_time_type when = fs::last_write_time(p);
  std::string text = io::read_file(p);
  const size_t at = text.find_last_of("123456789");
  ASSERT_NE(at, std::string::npos);
  text[at] = text[at] == '9' ? '8' : static_cast<char>(text[at] + 1);
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
  fs::last_write_time(p, when);

  const pipeline::LibraryRead r = read(options_);
  EXPECT_FALSE(r.from_cache);
  EXPECT_TRUE(warnings_.empty());
  EXPECT_EQ(r.cache_note, "rebuilt the library cache (" + p + " changed): " + cache());
  const pipeline::PreparedOriginal want = fresh(options_);
  expect_identical(r.original, want);
  EXPECT_TRUE(read(options_).from_cache);

  // A plain edit (new time, new size) too.
  std::ofstream(p, std::ios::binary | std::ios::app) << "\n";
  EXPECT_FALSE(read(options_).from_cache);
  EXPECT_TRUE(read(options_).from_cache);
}

TEST_F(LibraryCacheTest, AnAddedOrRemovedFileRebuilds) {
  ASSERT_FALSE(read(options_).from_cache);
  fs::copy_file(dir_ / "cmu_01_01_30fps.bvh", dir_ / "cmu_01_02_copy.bvh");
  const pipeline::LibraryRead added = read(options_);
  EXPECT_FALSE(added.from_cache);
  EXPECT_EQ(added.cache_note,
            "rebuilt the library cache (it holds 2 files, the library 3): " + cache());
  ASSERT_EQ(added.original.clips.size(), 3u);
  expect_identical(added.original, fresh(options_));
  EXPECT_TRUE(read(options_).from_cache);

  fs::remove(dir_ / "cmu_01_01_30fps.bvh");
  const pipeline::LibraryRead removed = read(options_);
  EXPECT_FALSE(removed.from_cache);
  ASSERT_EQ(removed.original.clips.size(), 2u);
  expect_identical(removed.original, fresh(options_));
}

TEST_F(LibraryCacheTest, AnOptionThatShapesPreparationRebuilds) {
  ASSERT_FALSE(read(options_).from_cache);
  for (auto change : std::vector<void (*)(pipeline::RunOptions&)>{
           [](pipeline::RunOptions& o) { o.fps = 24.0; },
           [](pipeline::RunOptions& o) { o.trim = 3; },
           [](pipeline::RunOptions& o) {
             o.up = motion::UpAxis{2, true};
           },
           [](pipeline::RunOptions& o) { o.align.patch = 7; }}) {
    pipeline::RunOptions o = options_;
    change(o);
    const pipeline::LibraryRead r = read(o);
    EXPECT_FALSE(r.from_cache);
    EXPECT_EQ(r.cache_note,
              "rebuilt the library cache (it was prepared with other options or another mamm "
              "version): " +
                  cache());
    expect_identical(r.original, fresh(o));
    EXPECT_TRUE(read(o).from_cache);
  }
  // An alignment option alone keeps the cache.
  pipeline::RunOptions o = options_;
  o.align.patch = 7;
  o.align.alpha = 0.3;
  EXPECT_TRUE(read(o).from_cache);
}

TEST_F(LibraryCacheTest, ATruncatedOrCorruptCacheWarnsOnceAndIsRebuilt) {
  ASSERT_FALSE(read(options_).from_cache);
  const std::string good = cache_bytes();
  const pipeline::PreparedOriginal want = fresh(options_);
  std::vector<std::pair<std::string, std::string>> bad = {
      {"empty", ""},
      {"half a header", good.substr(0, 16)},
      {"a header only", good.substr(0, 32)},
      {"half", good.substr(0, good.size() / 2)},
      {"one byte short", good.substr(0, good.size() - 1)},
      {"one byte more", good + "x"},
  };
  std::string flipped = good;
  flipped[good.size() * 2 / 3] ^= 0x10;
  bad.push_back({"a flipped bit", flipped});
  std::string magic = good;
  magic[0] = 'X';
  bad.push_back({"another magic", magic});
  std::string version = good;
  version[8] = 99;
  bad.push_back({"another version", version});
  const std::string prefix = cache() + ": not a usable library cache: ";
  for (const auto& [what, bytes] : bad) {
    SCOPED_TRACE(what);
    write_cache(bytes);
    const pipeline::LibraryRead r = read(options_);
    EXPECT_FALSE(r.from_cache);
    ASSERT_EQ(warnings_.size(), 1u);
    EXPECT_EQ(warnings_[0].rfind(prefix, 0), 0u) << warnings_[0];
    EXPECT_NE(warnings_[0].find("; rebuilding it"), std::string::npos) << warnings_[0];
    expect_identical(r.original, want);
    EXPECT_EQ(cache_bytes(), good);  // rewritten whole
  }
  write_cache(version);
  (void)read(options_);
  EXPECT_NE(warnings_.at(0).find("format version 99, this mamm reads " +
                                 std::to_string(pipeline::kLibraryCacheVersion)),
            std::string::npos);
}

TEST_F(LibraryCacheTest, APlaceWhereNoCacheCanBeWrittenWarnsAndStillPrepares) {
  const pipeline::PreparedOriginal want = fresh(options_);
  // .mamm-cache taken by a regular file: its folder cannot be made, whoever runs the test.
  std::ofstream(dir_ / ".mamm-cache") << "not a folder\n";
  const pipeline::LibraryRead r = read(options_);
  EXPECT_FALSE(r.from_cache);
  ASSERT_EQ(warnings_.size(), 1u);
  EXPECT_EQ(warnings_[0].rfind("cannot write the library cache: " + cache() + ": ", 0), 0u)
      << warnings_[0];
  EXPECT_NE(warnings_[0].find("; aligning without it"), std::string::npos);
  EXPECT_TRUE(r.cache_note.empty());
  expect_identical(r.original, want);

  // A read-only folder (root writes anyway; then only the result is checked).
  fs::remove(dir_ / ".mamm-cache");
  fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec);
  const bool root = ::access(dir_.c_str(), W_OK) == 0;
  const pipeline::LibraryRead ro = read(options_);
  if (!root) {
    ASSERT_EQ(warnings_.size(), 1u);
    EXPECT_NE(warnings_[0].find("cannot write the library cache"), std::string::npos);
  }
  expect_identical(ro.original, want);
}

TEST(LibraryCacheParse, CountsPastTheEndAreRefusedBeforeAllocating) {
  // A valid header over a payload whose first count (the key's length) is 2^60.
  std::string payload(8, '\0');
  const std::uint64_t huge = 1ULL << 60;
  std::memcpy(payload.data(), &huge, 8);
  std::string file = "MAMMLIBC";
  const std::uint32_t version = pipeline::kLibraryCacheVersion, zero = 0;
  const std::uint64_t length = payload.size(), hash = pipeline::hash_bytes(payload);
  file.append(reinterpret_cast<const char*>(&version), 4);
  file.append(reinterpret_cast<const char*>(&zero), 4);
  file.append(reinterpret_cast<const char*>(&length), 8);
  file.append(reinterpret_cast<const char*>(&hash), 8);
  file += payload;
  try {
    (void)pipeline::parse_library_cache(file, "huge.mammcache");
    FAIL() << "parsed";
  } catch (const io::IoError& e) {
    EXPECT_STREQ(e.what(),
                 "huge.mammcache: not a usable library cache: a count of 1152921504606846976 "
                 "past the end in the key");
  }
}

TEST(LibraryCacheHash, AnyOneWordChangeChangesTheHash) {
  std::string s(64, 'a');
  const std::uint64_t h = pipeline::hash_bytes(s);
  for (size_t i = 0; i < s.size(); ++i) {
    std::string t = s;
    t[i] = 'b';
    EXPECT_NE(pipeline::hash_bytes(t), h) << i;
  }
  // Hashing in pieces of whole words is hashing at once (how files are hashed).
  const std::string u = s + "tail";
  EXPECT_EQ(pipeline::hash_bytes(u.substr(16), pipeline::hash_bytes(u.substr(0, 16))),
            pipeline::hash_bytes(u));
}
