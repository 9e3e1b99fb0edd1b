#include "mamm/pipeline/library_cache.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>

#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm_preparation_hash.hpp"  // MAMM_PREPARATION_HASH (src/pipeline/CMakeLists.txt)

#ifndef MAMM_VERSION
#define MAMM_VERSION "unknown"
#endif

namespace mamm::pipeline {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the library cache stores little-endian values by copying them");
static_assert(std::numeric_limits<double>::is_iec559, "the library cache stores IEEE-754 doubles");

// Bump when preparation changes what it produces for the same file and options in a way the
// code hash (MAMM_PREPARATION_HASH: the sources of motion/, the BVH reader, prepared_original and
// this file, with the compiler and flags) cannot see: every cache written before then is rebuilt.
constexpr int kPreparationRevision = 1;

constexpr char kMagic[8] = {'M', 'A', 'M', 'M', 'L', 'I', 'B', 'C'};
constexpr size_t kHeaderBytes = 32;
// A table (matrix, rotations) holds at most this many times the bytes it takes in the file, so a
// small file never makes a large allocation.
constexpr size_t kMaxExpansion = 64;

// The bytes of a table of `rows` x `cols` with `constant` constant columns, after rows and cols.
size_t table_bytes(size_t rows, size_t cols, size_t constant) {
  return cols + constant * sizeof(double) + (cols - constant) * rows * sizeof(double);
}

// --- writing ----------------------------------------------------------------------------------

class Writer {
 public:
  std::string bytes;

  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void u8(bool v) { pod(static_cast<std::uint8_t>(v ? 1 : 0)); }
  void i32(int v) { pod(static_cast<std::int32_t>(v)); }
  void u64(std::uint64_t v) { pod(v); }
  void f64(double v) { pod(v); }
  void str(const std::string& s) {
    u64(s.size());
    bytes.append(s);
  }
  void doubles(const double* d, size_t n) {
    if (n == 0) return;  // `d` may be an empty matrix's null data
    bytes.append(reinterpret_cast<const char*>(d), n * sizeof(double));
  }
  void vec3(const Eigen::Vector3d& v) { doubles(v.data(), 3); }
  // A rows x cols table of doubles, element (r, c) at base[r * row_stride + c * col_stride]:
  // rows, cols, one flag byte per column (1: every value of the column has the same bits, as
  // for a joint that never moves, stored once; 0: stored whole), then the columns in order.
  // Constant columns are stored once only while the table stays within kMaxExpansion times the
  // bytes it takes (else every column is stored whole), the bound the reader enforces.
  void table(const double* base, size_t rows, size_t cols, size_t row_stride, size_t col_stride) {
    u64(rows);
    u64(cols);
    std::string flags(cols, '\0');
    size_t constant = 0;
    for (size_t c = 0; c < cols && rows > 0; ++c) {
      const double* d = base + c * col_stride;
      bool same = true;
      for (size_t r = 1; r < rows && same; ++r)
        same = std::memcmp(d + r * row_stride, d, sizeof(double)) == 0;
      flags[c] = same ? 1 : 0;
      constant += same ? 1 : 0;
    }
    if (table_bytes(rows, cols, constant) * kMaxExpansion < rows * cols * sizeof(double))
      flags.assign(cols, '\0');
    bytes.append(flags);
    if (rows == 0) return;
    for (size_t c = 0; c < cols; ++c) {
      const double* d = base + c * col_stride;
      if (flags[c]) {
        f64(d[0]);
      } else if (row_stride == 1) {
        doubles(d, rows);
      } else {
        for (size_t r = 0; r < rows; ++r) f64(d[r * row_stride]);
      }
    }
  }
  void matrix(const Eigen::MatrixXd& m) {
    table(m.data(), static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols()), 1,
          static_cast<size_t>(m.rows()));
  }
  void vector(const std::vector<double>& v) {
    u64(v.size());
    doubles(v.data(), v.size());
  }
};

// The skeleton as the cache stores it (and as skeleton_hash hashes it): joints in order with
// name, parent, OFFSET, channels and End Site.
void write_skeleton(Writer& w, const motion::Skeleton& s) {
  w.u64(s.joints.size());
  for (const motion::Joint& j : s.joints) {
    w.str(j.name);
    w.i32(j.parent);
    w.vec3(j.offset);
    w.u64(j.channels.size());
    for (const motion::Channel c : j.channels) w.pod(static_cast<std::uint8_t>(c));
    w.u8(j.end_site.has_value());
    w.vec3(j.end_site.value_or(Eigen::Vector3d::Zero()));
  }
}

void write_original(Writer& w, const PreparedOriginal& o) {
  w.str(o.name);
  w.i32(o.source_frames);
  w.f64(o.source_fps);
  w.i32(o.trimmed);
  w.i32(o.trimmed_outliers);
  // The motion: skeleton, rate, translations, rotations (w, x, y, z).
  const motion::Skeleton& s = o.motion.skeleton;
  write_skeleton(w, s);
  w.f64(o.motion.fps);
  w.matrix(o.motion.translations);
  // Rotations as 4 columns per joint (Eigen's coefficient order x, y, z, w) over the frames.
  const size_t frames = static_cast<size_t>(o.motion.frames());
  const size_t joints = static_cast<size_t>(o.motion.joints());
  if (o.motion.rotations.size() != frames * joints)
    throw std::invalid_argument("format_library_cache: rotations unlike the frames and joints");
  static_assert(sizeof(Eigen::Quaterniond) == 4 * sizeof(double));
  w.table(o.motion.rotations.empty() ? nullptr : o.motion.rotations[0].coeffs().data(), frames,
          4 * joints, 4 * joints, 1);
  // The feature layout.
  const motion::FeatureLayout& l = o.layout;
  w.u64(l.rotation_joints.size());
  for (const int r : l.rotation_joints) w.i32(r);
  w.f64(l.position_scale);
  w.f64(l.heading_weight);
  w.i32(l.up.axis);
  w.u8(l.up.positive);
  w.vec3(l.start_position);
  w.f64(l.start_heading);
  w.i32(l.forward_axis);
  w.matrix(o.X);
  // Feet, floor, contacts, swing clearance.
  w.u64(o.feet.legs.size());
  for (const motion::Leg& g : o.feet.legs) {
    w.str(g.side);
    w.i32(g.hip);
    w.i32(g.knee);
    w.i32(g.ankle);
    w.i32(g.toe);
  }
  w.str(o.feet.how);
  w.f64(o.floor);
  w.matrix(o.contacts);
  w.f64(o.swing.floor);
  w.vector(o.swing.min_speed);
  w.vector(o.swing.height);
  w.f64(o.swing.ground);
  w.f64(o.swing.stance_top);
  w.f64(o.largest_step);
  // The clip table.
  w.u64(o.clips.size());
  for (const OriginalClip& c : o.clips) {
    w.str(c.name);
    w.i32(c.first);
    w.i32(c.frames);
    w.i32(c.source_frames);
    w.f64(c.source_fps);
    w.i32(c.trimmed);
    w.i32(c.trimmed_outliers);
  }
}

// --- reading ----------------------------------------------------------------------------------

// A cursor over the payload; every read is checked against the bytes left, every count against
// the bytes its items need before anything is allocated.
class Reader {
 public:
  Reader(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw io::IoError(name_, 0, "not a usable library cache: " + what);
  }
  size_t left() const { return bytes_.size() - at_; }
  bool done() const { return at_ == bytes_.size(); }

  template <class T>
  T pod(const char* what) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (left() < sizeof(T)) fail(std::string("truncated in ") + what);
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  bool u8(const char* what) {
    const auto v = pod<std::uint8_t>(what);
    if (v > 1) fail(std::string("a flag that is neither 0 nor 1 in ") + what);
    return v == 1;
  }
  int i32(const char* what) { return pod<std::int32_t>(what); }
  std::uint64_t u64(const char* what) { return pod<std::uint64_t>(what); }
  double f64(const char* what) { return pod<double>(what); }
  // A count of items of at least `item_bytes` each that must fit in what is left.
  size_t count(const char* what, size_t item_bytes) {
    const std::uint64_t n = u64(what);
    if (item_bytes > 0 ? n > left() / item_bytes : n > left())
      fail(std::string("a count of ") + std::to_string(n) + " past the end in " + what);
    return static_cast<size_t>(n);
  }
  std::string str(const char* what) {
    const size_t n = count(what, 1);
    std::string s(bytes_.substr(at_, n));
    at_ += n;
    return s;
  }
  void doubles(double* out, size_t n, const char* what) {
    if (n > left() / sizeof(double)) fail(std::string("truncated in ") + what);
    if (n == 0) return;  // `out` may be an empty matrix's null data
    std::memcpy(out, bytes_.data() + at_, n * sizeof(double));
    at_ += n * sizeof(double);
  }
  Eigen::Vector3d vec3(const char* what) {
    Eigen::Vector3d v;
    doubles(v.data(), 3, what);
    return v;
  }
  // The rows and columns of a table Writer::table wrote, checked: its column flags and values
  // within the bytes left, and at most kMaxExpansion times those bytes once read. Call before
  // allocating the table; then table_values fills it.
  struct TableShape {
    size_t rows = 0, cols = 0;
    std::string_view flags;
  };
  TableShape table_shape(const char* what) {
    TableShape t;
    const std::uint64_t rows = u64(what), cols = u64(what);
    const std::uint64_t limit = std::numeric_limits<int>::max();
    if (rows > limit || cols > limit || cols > left())
      fail("a " + std::to_string(rows) + " by " + std::to_string(cols) + " table past the end in " +
           what);
    t.rows = static_cast<size_t>(rows);
    t.cols = static_cast<size_t>(cols);
    t.flags = bytes_.substr(at_, t.cols);
    at_ += t.cols;
    size_t constant = 0;
    for (const char f : t.flags) {
      if (f != 0 && f != 1) fail(std::string("a column flag that is neither 0 nor 1 in ") + what);
      constant += static_cast<size_t>(f);
    }
    // rows, cols < 2^31: no product below overflows 64 bits.
    const size_t need = table_bytes(t.rows, t.cols, constant) - t.cols;
    if (need > left())
      fail("a " + std::to_string(rows) + " by " + std::to_string(cols) + " table past the end in " +
           what);
    if (t.rows * t.cols * sizeof(double) > kMaxExpansion * (need + t.cols + 16))
      fail(std::string("a table that expands more than the format allows in ") + what);
    return t;
  }
  void table_values(const TableShape& t, double* base, size_t row_stride, size_t col_stride,
                    const char* what) {
    for (size_t c = 0; c < t.cols; ++c) {
      double* d = base + c * col_stride;
      if (t.flags[c]) {
        const double v = f64(what);
        for (size_t r = 0; r < t.rows; ++r) d[r * row_stride] = v;
      } else if (row_stride == 1) {
        doubles(d, t.rows, what);
      } else {
        for (size_t r = 0; r < t.rows; ++r) d[r * row_stride] = f64(what);
      }
    }
  }
  Eigen::MatrixXd matrix(const char* what) {
    const TableShape t = table_shape(what);
    Eigen::MatrixXd m(static_cast<Eigen::Index>(t.rows), static_cast<Eigen::Index>(t.cols));
    table_values(t, m.data(), 1, t.rows, what);
    return m;
  }
  std::vector<double> vector(const char* what) {
    std::vector<double> v(count(what, sizeof(double)));
    doubles(v.data(), v.size(), what);
    return v;
  }

 private:
  std::string_view bytes_;
  const std::string& name_;
  size_t at_ = 0;
};

PreparedOriginal read_original(Reader& r) {
  PreparedOriginal o;
  o.name = r.str("the name");
  o.source_frames = r.i32("the source frames");
  o.source_fps = r.f64("the source rate");
  o.trimmed = r.i32("the trim");
  o.trimmed_outliers = r.i32("the trim");
  motion::Skeleton& s = o.motion.skeleton;
  // A joint takes at least 8 + 4 + 24 + 8 + 1 + 24 bytes.
  s.joints.resize(r.count("the joints", 69));
  for (motion::Joint& j : s.joints) {
    j.name = r.str("a joint name");
    j.parent = r.i32("a joint parent");
    j.offset = r.vec3("a joint offset");
    j.channels.resize(r.count("a joint's channels", 1));
    for (motion::Channel& c : j.channels) {
      const auto v = r.pod<std::uint8_t>("a channel");
      if (v > static_cast<std::uint8_t>(motion::Channel::Zrotation)) r.fail("an unknown channel");
      c = static_cast<motion::Channel>(v);
    }
    const bool end = r.u8("an end site");
    const Eigen::Vector3d e = r.vec3("an end site");
    if (end) j.end_site = e;
  }
  o.motion.fps = r.f64("the motion's rate");
  o.motion.translations = r.matrix("the translations");
  // Rotations: a table of #frames rows and 4 columns per joint (x, y, z, w).
  const Reader::TableShape rt = r.table_shape("the rotations");
  if (rt.rows != static_cast<size_t>(o.motion.frames()) ||
      rt.cols != 4 * static_cast<size_t>(o.motion.joints()))
    r.fail("rotations unlike the frames and joints");
  o.motion.rotations.resize(rt.rows * static_cast<size_t>(o.motion.joints()));
  if (!o.motion.rotations.empty())
    r.table_values(rt, o.motion.rotations[0].coeffs().data(), rt.cols, 1, "the rotations");
  motion::FeatureLayout& l = o.layout;
  l.rotation_joints.resize(r.count("the rotation joints", 4));
  for (int& j : l.rotation_joints) j = r.i32("the rotation joints");
  l.position_scale = r.f64("the layout");
  l.heading_weight = r.f64("the layout");
  l.up.axis = r.i32("the up axis");
  l.up.positive = r.u8("the up axis");
  l.start_position = r.vec3("the layout");
  l.start_heading = r.f64("the layout");
  l.forward_axis = r.i32("the layout");
  o.X = r.matrix("X");
  o.feet.legs.resize(r.count("the legs", 24));
  for (motion::Leg& g : o.feet.legs) {
    g.side = r.str("a leg");
    g.hip = r.i32("a leg");
    g.knee = r.i32("a leg");
    g.ankle = r.i32("a leg");
    g.toe = r.i32("a leg");
  }
  o.feet.how = r.str("the feet");
  o.floor = r.f64("the floor");
  o.contacts = r.matrix("the contacts");
  o.swing.floor = r.f64("the swing clearance");
  o.swing.min_speed = r.vector("the swing clearance");
  o.swing.height = r.vector("the swing clearance");
  o.swing.ground = r.f64("the swing clearance");
  o.swing.stance_top = r.f64("the swing clearance");
  o.largest_step = r.f64("the largest step");
  o.clips.resize(r.count("the clips", 32));
  for (OriginalClip& c : o.clips) {
    c.name = r.str("a clip");
    c.first = r.i32("a clip");
    c.frames = r.i32("a clip");
    c.source_frames = r.i32("a clip");
    c.source_fps = r.f64("a clip");
    c.trimmed = r.i32("a clip");
    c.trimmed_outliers = r.i32("a clip");
  }
  return o;
}

// Empty when `o` is an original the aligner can use without reading out of bounds, else what is
// wrong: shapes that agree with the frame and joint counts, joint indices inside the skeleton, a
// clip table that tiles the frames.
std::string inconsistency(const PreparedOriginal& o) {
  const motion::Motion& m = o.motion;
  const int joints = m.joints();
  if (joints < 1) return "a skeleton without joints";
  if (const std::string v = m.skeleton.validate(); !v.empty()) return "the skeleton: " + v;
  const int frames = o.frames();
  if (frames < 1) return "no frames";
  if (m.translations.rows() != frames || m.translations.cols() != 3 * joints)
    return "translations of another shape than the frames and joints";
  if (m.rotations.size() != static_cast<size_t>(frames) * static_cast<size_t>(joints))
    return "rotations of another count than the frames and joints";
  if (!(m.fps > 0.0) || !std::isfinite(m.fps)) return "a motion rate that is not positive";
  for (const int j : o.layout.rotation_joints)
    if (j < 0 || j >= joints) return "a rotation joint outside the skeleton";
  if (o.X.cols() != o.layout.channels()) return "X of another width than the layout";
  if (!o.X.allFinite()) return "features that are not finite";
  if (o.layout.up.axis < 0 || o.layout.up.axis > 2) return "an up axis that is not 0, 1 or 2";
  if (o.layout.forward_axis < 0 || o.layout.forward_axis > 2)
    return "a forward axis that is not 0, 1 or 2";
  for (const motion::Leg& g : o.feet.legs) {
    for (const int j : {g.hip, g.knee, g.ankle})
      if (j < 0 || j >= joints) return "a leg joint outside the skeleton";
    if (g.toe < -1 || g.toe >= joints) return "a toe joint outside the skeleton";
  }
  const Eigen::Index contact_joints = static_cast<Eigen::Index>(o.feet.contact_joints().size());
  if (o.feet.found() ? (o.contacts.rows() != frames || o.contacts.cols() != contact_joints)
                     : o.contacts.size() != 0)
    return "contacts of another shape than the frames and contact joints";
  if (o.swing.min_speed.size() != o.swing.height.size())
    return "a swing clearance with unequal bins";
  if (!(o.largest_step >= 0.0 && std::isfinite(o.largest_step))) return "a bad largest step";
  if (o.clips.empty()) return "no clips";
  int at = 0;
  for (size_t i = 0; i < o.clips.size(); ++i) {
    const OriginalClip& c = o.clips[i];
    if (c.first != at || c.frames < 1 || c.frames > frames - at) {
      return "clip " + std::to_string(i + 1) + " holds frames " + std::to_string(c.first) + " to " +
             std::to_string(static_cast<long long>(c.first) + c.frames - 1) + ", not from " +
             std::to_string(at) + " within the " + std::to_string(frames);
    }
    at += c.frames;
  }
  if (at != frames) {
    return "the clips hold " + std::to_string(at) + " frames, X " + std::to_string(frames);
  }
  return {};
}

// --- files ------------------------------------------------------------------------------------

// Size and modification time of `path`, without reading it; false when it cannot be stat'ed.
bool stat_file(const std::string& path, CachedFile& f) {
  struct ::stat st = {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
  f.size = static_cast<std::uint64_t>(st.st_size);
  f.mtime_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
  return true;
}

// hash_bytes of a file's bytes read in 1 MiB pieces; false when it cannot be read.
bool hash_file(const std::string& path, std::uint64_t& hash) {
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"),
                                                          &std::fclose);
  if (!f) return false;
  std::string buf(1 << 20, '\0');
  std::uint64_t h = hash_bytes({});
  for (;;) {
    const size_t n = std::fread(buf.data(), 1, buf.size(), f.get());
    h = hash_bytes(std::string_view(buf.data(), n), h);
    if (n < buf.size()) break;
  }
  if (std::ferror(f.get())) return false;
  hash = h;
  return true;
}

// A cache file mapped read-only: the parser reads the page cache in place, without the copy and
// the zeroed buffer of a read (io::read_file's stream copied it several times, a third of a hit's
// time on the 42-take library). The file is replaced by rename, never written in place, so the
// mapping does not change under the reader.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw io::IoError(path, 0, std::string("cannot open: ") + std::strerror(errno));
    struct ::stat st = {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd);
      throw io::IoError(path, 0, "cannot open: not a regular file");
    }
    size_ = static_cast<size_t>(st.st_size);
    if (size_ > 0) {
      data_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (data_ == MAP_FAILED) {
        const int e = errno;
        ::close(fd);
        throw io::IoError(path, 0, std::string("cannot read: ") + std::strerror(e));
      }
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (size_ > 0) ::munmap(data_, size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view bytes() const {
    return size_ > 0 ? std::string_view(static_cast<const char*>(data_), size_)
                     : std::string_view();
  }

 private:
  void* data_ = nullptr;
  size_t size_ = 0;
};

// Why the cache does not serve these files under this key, or empty when it does. Stats each
// file; only when every size and time matches are the files hashed.
std::string mismatch(const LibraryCache& c, const std::vector<std::string>& paths,
                     const std::string& key) {
  if (c.key != key) return "it was prepared with other options or another mamm version";
  if (c.files.size() != paths.size()) {
    return "it holds " + std::to_string(c.files.size()) + " files, the library " +
           std::to_string(paths.size());
  }
  std::vector<CachedFile> now(paths.size());
  for (size_t i = 0; i < paths.size(); ++i) {
    if (c.files[i].name != paths[i]) return "its file " + std::to_string(i + 1) + " is another";
    if (!stat_file(paths[i], now[i])) return paths[i] + " cannot be read";
    if (now[i].size != c.files[i].size || now[i].mtime_ns != c.files[i].mtime_ns)
      return paths[i] + " changed";
  }
  for (size_t i = 0; i < paths.size(); ++i) {
    if (!hash_file(paths[i], now[i].hash)) return paths[i] + " cannot be read";
    if (now[i].hash != c.files[i].hash) return paths[i] + " changed";
  }
  if (skeleton_hash(c.original.motion.skeleton) != c.skeleton_hash)
    return "its skeleton hash does not match its skeleton";
  return {};
}

std::string num17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::uint64_t hash_bytes(std::string_view bytes, std::uint64_t hash) {
  constexpr std::uint64_t kPrime = 0x100000001b3ULL;
  size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    std::uint64_t w;
    std::memcpy(&w, bytes.data() + i, 8);
    hash = (hash ^ w) * kPrime;
    hash ^= hash >> 32;
  }
  for (; i < bytes.size(); ++i) hash = (hash ^ static_cast<unsigned char>(bytes[i])) * kPrime;
  return hash;
}

std::uint64_t skeleton_hash(const motion::Skeleton& skeleton) {
  Writer w;
  write_skeleton(w, skeleton);
  return hash_bytes(w.bytes);
}

std::string preparation_key(const RunOptions& options) {
  std::string k =
      std::string("mamm ") + MAMM_VERSION + " prep " + std::to_string(kPreparationRevision) +
      " code " + MAMM_PREPARATION_HASH + "; fps " + num17(options.fps) + "; trim " +
      (options.trim < 0 ? std::string("auto") : std::to_string(options.trim)) + "; range ";
  k += options.range ? num17(options.range->start) + ":" + num17(options.range->end) : "all";
  k += "; up ";
  k += options.up ? std::string(options.up->positive ? "+" : "-") + "XYZ"[options.up->axis]
                  : std::string("auto");
  k += "; patch " + std::to_string(options.align.patch);
  return k;
}

std::string format_library_cache(const LibraryCache& cache) {
  // One buffer: the header (its length and hash filled in last), then the payload. Reserved for
  // the largest it can be (no column stored once), so it never grows by copying; the pages a
  // smaller cache leaves untouched are never mapped in.
  const PreparedOriginal& o = cache.original;
  size_t most = kHeaderBytes + 4096 + cache.key.size();
  for (const Eigen::MatrixXd* m : {&o.X, &o.motion.translations, &o.contacts})
    most += 16 + static_cast<size_t>(m->cols()) + sizeof(double) * static_cast<size_t>(m->size());
  most += 16 + (sizeof(double) + 1) * 4 * o.motion.rotations.size();
  for (const CachedFile& f : cache.files) most += 40 + f.name.size();
  for (const std::string& w : cache.warnings) most += 8 + w.size();
  for (const OriginalClip& c : o.clips) most += 40 + c.name.size();
  for (const motion::Joint& j : o.motion.skeleton.joints)
    most += 80 + j.name.size() + j.channels.size();
  most += 16 * (o.swing.min_speed.size() + 1) + 64 * o.feet.legs.size() + o.feet.how.size() +
          4 * o.layout.rotation_joints.size() + o.name.size();
  Writer p;
  p.bytes.reserve(most);
  p.bytes.append(kMagic, sizeof kMagic);
  p.pod(kLibraryCacheVersion);
  p.pod(std::uint32_t{0});
  p.u64(0);
  p.u64(0);
  p.str(cache.key);
  p.u64(cache.skeleton_hash);
  p.u64(cache.files.size());
  for (const CachedFile& f : cache.files) {
    p.str(f.name);
    p.u64(f.size);
    p.pod(f.mtime_ns);
    p.u64(f.hash);
  }
  p.u64(cache.warnings.size());
  for (const std::string& w : cache.warnings) p.str(w);
  write_original(p, cache.original);
  const std::string_view payload = std::string_view(p.bytes).substr(kHeaderBytes);
  const std::uint64_t length = payload.size(), hash = hash_bytes(payload);
  std::memcpy(p.bytes.data() + 16, &length, sizeof length);
  std::memcpy(p.bytes.data() + 24, &hash, sizeof hash);
  return std::move(p.bytes);
}

LibraryCache parse_library_cache(std::string_view bytes, const std::string& name) {
  Reader head(bytes.substr(0, std::min(bytes.size(), kHeaderBytes)), name);
  if (bytes.size() < kHeaderBytes)
    head.fail("truncated: " + std::to_string(bytes.size()) + " bytes, less than its header");
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) head.fail("no MAMMLIBC magic");
  (void)head.u64("the magic");
  const auto version = head.pod<std::uint32_t>("the version");
  if (version != kLibraryCacheVersion) {
    head.fail("format version " + std::to_string(version) + ", this mamm reads " +
              std::to_string(kLibraryCacheVersion));
  }
  (void)head.pod<std::uint32_t>("the header");
  const std::uint64_t length = head.u64("the header");
  const std::uint64_t checksum = head.u64("the header");
  if (length != bytes.size() - kHeaderBytes) {
    head.fail("truncated or extended: the header gives " + std::to_string(length) +
              " payload bytes, the file has " + std::to_string(bytes.size() - kHeaderBytes));
  }
  const std::string_view payload = bytes.substr(kHeaderBytes);
  if (hash_bytes(payload) != checksum) head.fail("its checksum does not match (corrupt)");

  Reader r(payload, name);
  LibraryCache c;
  c.key = r.str("the key");
  c.skeleton_hash = r.u64("the skeleton hash");
  c.files.resize(r.count("the files", 32));
  for (CachedFile& f : c.files) {
    f.name = r.str("a file");
    f.size = r.u64("a file");
    f.mtime_ns = r.pod<std::int64_t>("a file");
    f.hash = r.u64("a file");
  }
  c.warnings.resize(r.count("the warnings", 8));
  for (std::string& w : c.warnings) w = r.str("a warning");
  c.original = read_original(r);
  if (!r.done()) r.fail(std::to_string(r.left()) + " bytes after the original");
  if (const std::string why = inconsistency(c.original); !why.empty()) r.fail(why);
  if (c.files.size() != c.original.clips.size())
    r.fail("a file table of another length than the clip table");
  return c;
}

std::string library_cache_path(const CacheChoice& choice,
                               const std::vector<std::string>& motion_args) {
  if (choice.mode == "off") return {};
  if (choice.mode != "auto") return choice.mode;
  std::error_code ec;
  if (motion_args.size() != 1 || !std::filesystem::is_directory(motion_args[0], ec)) return {};
  return (std::filesystem::path(motion_args[0]) / ".mamm-cache" / "library.mammcache").string();
}

LibraryRead read_library(const std::vector<std::string>& paths, const RunOptions& options,
                         const std::string& cache_path, std::vector<std::string>* warnings) {
  std::vector<std::string> ignored;
  std::vector<std::string>& warn = warnings ? *warnings : ignored;
  if (paths.empty()) throw std::invalid_argument("a library needs at least one motion");
  if (const std::string m = options.validate(); !m.empty()) throw std::invalid_argument(m);
  LibraryRead out;
  const std::string key = preparation_key(options);
  std::string stale;  // why an existing cache is not used
  if (!cache_path.empty()) {
    std::error_code ec;
    if (std::filesystem::exists(cache_path, ec)) {
      try {
        const MappedFile file(cache_path);
        LibraryCache c = parse_library_cache(file.bytes(), cache_path);
        stale = mismatch(c, paths, key);
        if (stale.empty()) {
          out.original = std::move(c.original);
          warn.insert(warn.end(), c.warnings.begin(), c.warnings.end());
          out.from_cache = true;
          out.cache_note = "read the library's features from the cache " + cache_path;
          return out;
        }
      } catch (const io::IoError& e) {
        warn.push_back(std::string(e.what()) + "; rebuilding it");
      }
    }
  }

  // File by file: identity, text, parse, prepare; the text and the parsed source are dropped
  // before the next file is read.
  LibraryCache c;
  c.key = key;
  LibraryBuilder builder(options, paths.size());
  for (const std::string& p : paths) {
    CachedFile f;
    f.name = p;
    const bool stated = stat_file(p, f);
    {
      std::string text = io::read_file(p);  // throws IoError naming p
      f.size = text.size();
      f.hash = hash_bytes(text);
      const size_t before = c.warnings.size();
      const motion::Motion source =
          io::parse_bvh(text, p, {}, &c.warnings, options.align.thread_count());
      warn.insert(warn.end(), c.warnings.begin() + static_cast<std::ptrdiff_t>(before),
                  c.warnings.end());
      std::string().swap(text);
      builder.add(source, p);
    }
    if (!stated) f.mtime_ns = -1;  // never matches: the next run rebuilds
    c.files.push_back(std::move(f));
  }
  c.original = builder.finish();
  c.skeleton_hash = skeleton_hash(c.original.motion.skeleton);
  if (!cache_path.empty()) {
    try {
      namespace fs = std::filesystem;
      const fs::path parent = fs::path(cache_path).parent_path();
      std::error_code ec;
      if (!parent.empty() && !fs::is_directory(parent, ec)) {
        fs::create_directories(parent, ec);
        if (ec)
          throw io::IoError(cache_path, 0,
                            "cannot create the folder " + parent.string() + ": " + ec.message());
      }
      io::write_file_atomically(cache_path, format_library_cache(c));
      out.cache_note = (stale.empty() ? "wrote the library's features to the cache "
                                      : "rebuilt the library cache (" + stale + "): ") +
                       cache_path;
    } catch (const io::IoError& e) {
      warn.push_back(std::string("cannot write the library cache: ") + e.what() +
                     "; aligning without it");
    }
  }
  out.original = std::move(c.original);
  return out;
}

}  // namespace mamm::pipeline
