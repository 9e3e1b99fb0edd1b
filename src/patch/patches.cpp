#include "mamm/patch/patches.hpp"

#include <algorithm>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "parallel/workers.hpp"

namespace mamm::patch {
namespace {

// The frames a spec's patches walk over, laid out linearly: a circular sequence padded with its
// wrap-around frames, so that its patch i starts at row i; a linear one unchanged.
Eigen::MatrixXd unrolled(const Eigen::MatrixXd& X, const PatchSpec& spec) {
  if (!spec.circular) return X;
  const int n = static_cast<int>(X.rows());
  Eigen::MatrixXd out(n + spec.size - 1, X.cols());
  for (int e = 0; e < out.rows(); ++e) out.row(e) = X.row(spec.frame(0, e, n));
  return out;
}

// Fixed chunk sizes of the threaded single-precision paths.
constexpr Eigen::Index kCostColumns = 128;   // output patch columns per chunk of the W cost
constexpr Eigen::Index kBlendColumns = 128;  // original frames per chunk of the blend weights
constexpr Eigen::Index kBlendRows = 128;     // output frames per chunk of the blend product
// Below this many entries waking the pool's threads costs more than their share of the work.
constexpr Eigen::Index kThreadedEntries = Eigen::Index{1} << 15;

}  // namespace

int PatchSpec::patch_at(int f, int frames) const {
  if (circular) return ((f % frames) + frames) % frames;
  const int n = count(frames);
  return std::clamp(f - size / 2, 0, std::max(n - 1, 0));
}

Eigen::MatrixXd extract(const Eigen::MatrixXd& X, const PatchSpec& spec) {
  const int n = static_cast<int>(X.rows());
  const int L = spec.count(n);
  const Eigen::Index c = X.cols();
  Eigen::MatrixXd out(L, spec.size * c);
  for (int i = 0; i < L; ++i) {
    for (int t = 0; t < spec.size; ++t) out.block(i, t * c, 1, c) = X.row(spec.frame(i, t, n));
  }
  return out;
}

Eigen::MatrixXd squared_frame_distances(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const Eigen::VectorXd na = A.rowwise().squaredNorm();
  const Eigen::VectorXd nb = B.rowwise().squaredNorm();
  Eigen::MatrixXd d(A.rows(), B.rows());
  d.noalias() = -2.0 * A * B.transpose();
  for (Eigen::Index k = 0; k < d.cols(); ++k)
    d.col(k) = ((d.col(k) + na).array() + nb[k]).cwiseMax(0.0).matrix();
  return d;
}

namespace {

#if defined(__GNUC__)
#pragma GCC diagnostic push
// Eigen's packet types carry vector attributes.
#pragma GCC diagnostic ignored "-Wignored-attributes"
#endif

// Squared distances |a_i - b_k|^2 in single precision, summed from the differences (no
// |a|^2 + |b|^2 - 2 a.b, so no cancellation for near frames: each entry is within float
// rounding of the double value of the float inputs). A: rows x c column-major with rows a
// multiple of 2 packets (padded), B: nb x c column-major with leading dimension ldb (row k of B at
// B + k). Returns rows x nb. Tiles of 2 packets of A's frames by 4 of B's: 8 accumulators, one
// subtraction and one multiply-add per frame pair and channel (the subtractions go to the adder
// ports beside the multiply-adds), the channels summed in order.
Eigen::MatrixXf squared_frame_distances_f(const Eigen::MatrixXf& A, const float* B, Eigen::Index nb,
                                          Eigen::Index ldb) {
  namespace ei = Eigen::internal;
  using P = ei::packet_traits<float>::type;
  constexpr int W = ei::unpacket_traits<P>::size;
  using Eigen::Index;
  const Index rows = A.rows(), c = A.cols();
  Eigen::MatrixXf d(rows, nb);
  for (Index i0 = 0; i0 < rows; i0 += 2 * W) {
    const float* a = A.data() + i0;
    Index k = 0;
    for (; k + 4 <= nb; k += 4) {
      P c00 = ei::pset1<P>(0.0f), c01 = c00, c10 = c00, c11 = c00, c20 = c00, c21 = c00, c30 = c00,
        c31 = c00;
      for (Index j = 0; j < c; ++j) {
        const P a0 = ei::ploadu<P>(a + j * rows), a1 = ei::ploadu<P>(a + j * rows + W);
        const float* bj = B + j * ldb + k;
        const P b0 = ei::pset1<P>(bj[0]), b1 = ei::pset1<P>(bj[1]), b2 = ei::pset1<P>(bj[2]),
                b3 = ei::pset1<P>(bj[3]);
        P t = ei::psub(a0, b0);
        c00 = ei::pmadd(t, t, c00);
        t = ei::psub(a1, b0);
        c01 = ei::pmadd(t, t, c01);
        t = ei::psub(a0, b1);
        c10 = ei::pmadd(t, t, c10);
        t = ei::psub(a1, b1);
        c11 = ei::pmadd(t, t, c11);
        t = ei::psub(a0, b2);
        c20 = ei::pmadd(t, t, c20);
        t = ei::psub(a1, b2);
        c21 = ei::pmadd(t, t, c21);
        t = ei::psub(a0, b3);
        c30 = ei::pmadd(t, t, c30);
        t = ei::psub(a1, b3);
        c31 = ei::pmadd(t, t, c31);
      }
      float* o = d.data() + k * rows + i0;
      ei::pstoreu(o, c00);
      ei::pstoreu(o + W, c01);
      ei::pstoreu(o + rows, c10);
      ei::pstoreu(o + rows + W, c11);
      ei::pstoreu(o + 2 * rows, c20);
      ei::pstoreu(o + 2 * rows + W, c21);
      ei::pstoreu(o + 3 * rows, c30);
      ei::pstoreu(o + 3 * rows + W, c31);
    }
    for (; k < nb; ++k) {
      P c0 = ei::pset1<P>(0.0f), c1 = c0;
      for (Index j = 0; j < c; ++j) {
        const P bk = ei::pset1<P>(B[j * ldb + k]);
        P t = ei::psub(ei::ploadu<P>(a + j * rows), bk);
        c0 = ei::pmadd(t, t, c0);
        t = ei::psub(ei::ploadu<P>(a + j * rows + W), bk);
        c1 = ei::pmadd(t, t, c1);
      }
      ei::pstoreu(d.data() + k * rows + i0, c0);
      ei::pstoreu(d.data() + k * rows + i0 + W, c1);
    }
  }
  return d;
}

// A in single precision with its rows padded by zeros to whole pairs of packets
// (squared_frame_distances_f's layout; the padded rows' distances are never read).
Eigen::MatrixXf padded_float(const Eigen::MatrixXd& A) {
  constexpr Eigen::Index W2 =
      2 * Eigen::internal::unpacket_traits<Eigen::internal::packet_traits<float>::type>::size;
  const Eigen::Index rows = (A.rows() + W2 - 1) / W2 * W2;
  Eigen::MatrixXf out = Eigen::MatrixXf::Zero(rows, A.cols());
  out.topRows(A.rows()) = A.cast<float>();
  return out;
}

#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

// scale * sqrt(sum_t d2(i + t, k + t)) into `out` (la x lb), column by column: output column k
// reads the p frame columns k .. k+p-1, which stay in cache for the next output columns (one pass
// over d2 instead of p). The sum runs over t in order, in d2's precision.
template <typename In, typename Out>
void diagonal_sums(const Eigen::Matrix<In, Eigen::Dynamic, Eigen::Dynamic>& d2, int p,
                   Eigen::Index la, Eigen::Index lb, In scale,
                   Eigen::Matrix<Out, Eigen::Dynamic, Eigen::Dynamic>& out) {
  out.resize(la, lb);
  Eigen::Matrix<In, Eigen::Dynamic, 1> col(la);
  for (Eigen::Index k = 0; k < lb; ++k) {
    col = d2.col(k).head(la);
    for (int t = 1; t < p; ++t) col += d2.col(k + t).segment(t, la);
    if (scale == In(1)) {
      out.col(k) = col.cwiseSqrt().template cast<Out>();
    } else {
      out.col(k) = (scale * col.cwiseSqrt()).template cast<Out>();
    }
  }
}

void check_pair(const Eigen::MatrixXd& A, const PatchSpec& spec_a, const Eigen::MatrixXd& B,
                const PatchSpec& spec_b) {
  if (spec_a.size != spec_b.size)
    throw std::invalid_argument("patch::distances: patch sizes differ");
  if (A.cols() != B.cols()) throw std::invalid_argument("patch::distances: channel counts differ");
}

}  // namespace

namespace {

// scale * distances(A, spec_a, B, spec_b) in S, by chunks of kCostColumns output columns (the
// frames they need overlap by p - 1), each a frame-distance block and its diagonal sums: every
// entry the same arithmetic as one whole matrix, so the same bits for any thread count. The frame
// distances always in double (|a|^2 + |b|^2 - 2 a.b cancels for near frames); for S = float
// rounded once before the sums (p nonnegative terms lose nothing to float's range or
// cancellation).
template <typename S>
Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> chunked_distances(
    const Eigen::MatrixXd& A, const PatchSpec& spec_a, const Eigen::MatrixXd& B,
    const PatchSpec& spec_b, bool same, double scale, int threads) {
  check_pair(A, spec_a, B, spec_b);
  const int p = spec_a.size;
  const int la = spec_a.count(static_cast<int>(A.rows()));
  const int lb = spec_b.count(static_cast<int>(B.rows()));
  const Eigen::MatrixXd ua = unrolled(A, spec_a);
  const Eigen::MatrixXd ub = same ? ua : unrolled(B, spec_b);
  // Single precision: the frames rounded to float once, the differences summed in float.
  Eigen::MatrixXf uaf, ubf;
  if constexpr (!std::is_same_v<S, double>) {
    uaf = padded_float(ua);
    ubf = ub.cast<float>();
  }
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> d(la, lb);
  const int chunks = static_cast<int>((lb + kCostColumns - 1) / kCostColumns);
  parallel::for_chunks(chunks, Eigen::Index{la} * lb >= kThreadedEntries ? threads : 1, [&](int c) {
    const Eigen::Index k0 = c * kCostColumns, w = std::min<Eigen::Index>(kCostColumns, lb - k0);
    Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> part;
    if constexpr (std::is_same_v<S, double>) {
      diagonal_sums(squared_frame_distances(ua, ub.middleRows(k0, w + p - 1)), p, la, w, scale,
                    part);
    } else {
      const Eigen::MatrixXf d2 =
          squared_frame_distances_f(uaf, ubf.data() + k0, w + p - 1, ubf.rows());
      diagonal_sums(d2, p, la, w, static_cast<float>(scale), part);
    }
    d.middleCols(k0, w) = part;
  });
  return d;
}

}  // namespace

Eigen::MatrixXd distances(const Eigen::MatrixXd& A, const PatchSpec& spec_a,
                          const Eigen::MatrixXd& B, const PatchSpec& spec_b, bool same,
                          int threads) {
  Eigen::MatrixXd d = chunked_distances<double>(A, spec_a, B, spec_b, same, 1.0, threads);
  if (same) {
    d = 0.5 * (d + d.transpose()).eval();
    d.diagonal().setZero();
  }
  return d;
}

Eigen::MatrixXf scaled_distances_f(const Eigen::MatrixXd& A, const PatchSpec& spec_a,
                                   const Eigen::MatrixXd& B, const PatchSpec& spec_b, double scale,
                                   int threads) {
  return chunked_distances<float>(A, spec_a, B, spec_b, false, scale, threads);
}

namespace {

template <typename S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;

template <typename S>
Mat<S> blend_weights_t(const Mat<S>& W, int frames_x, const PatchSpec& spec_x, int frames_out,
                       const PatchSpec& spec_out, int threads = 1) {
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  const int p = spec_x.size;
  const Eigen::Index lo = W.rows();
  const Eigen::Index lx = W.cols();
  if (spec_x.circular || spec_out.size != p || lx != spec_x.count(frames_x) ||
      lo != spec_out.count(frames_out)) {
    throw std::invalid_argument("patch::blend: plan shape does not match the patch specs");
  }
  // Row-normalised plan: each output patch is a convex combination of original patches.
  Vec rs = W.rowwise().sum();
  for (Eigen::Index i = 0; i < lo; ++i) rs[i] = rs[i] > S(0) ? S(1) / rs[i] : S(0);
  // Accumulate on the unrolled output (row e = output patch start + t), then fold:
  // acc(i + t, k + t) += rs_i W(i, k) for t = 0 .. p-1, column by column of acc (frame c gets
  // plan columns c - t, which stay in cache), the additions to each entry in order of t.
  const int unrolled_rows = spec_out.circular ? frames_out + p - 1 : frames_out;
  Vec cover = Vec::Zero(unrolled_rows);
  for (int t = 0; t < p; ++t)
    cover.segment(t, lo) += (rs.array() > S(0)).template cast<S>().matrix();
  // Circular outputs fold the unrolled rows onto the frames: n = the covers folded likewise.
  Vec n = Vec::Zero(frames_out);
  if (spec_out.circular) {
    for (int e = 0; e < unrolled_rows; ++e) n[spec_out.frame(0, e, frames_out)] += cover[e];
  }
  // Each frame is the mean of its covering patches: scaled by 1 / count (1 where none covers it;
  // its row is 0 then).
  const Vec& count = spec_out.circular ? n : cover;
  Vec inv_count(frames_out);
  for (int f = 0; f < frames_out; ++f) inv_count[f] = count[f] > S(0) ? S(1) / count[f] : S(1);
  Mat<S> F(frames_out, frames_x);
  // Every column of F is independent: by chunks of kBlendColumns frames.
  const int chunks = static_cast<int>((frames_x + kBlendColumns - 1) / kBlendColumns);
  parallel::for_chunks(chunks, lo * lx >= kThreadedEntries ? threads : 1, [&](int chunk) {
    const Eigen::Index c0 = chunk * kBlendColumns,
                       w = std::min<Eigen::Index>(kBlendColumns, frames_x - c0);
    // The plan columns this chunk reads, c0 - p + 1 .. c0 + w - 1, normalised once each.
    const Eigen::Index k_lo = std::max<Eigen::Index>(c0 - p + 1, 0),
                       k_hi = std::min<Eigen::Index>(c0 + w, lx);
    const Mat<S> rw = rs.asDiagonal() * W.middleCols(k_lo, std::max<Eigen::Index>(k_hi - k_lo, 0));
    // Linear outputs accumulate straight into F's columns (the unrolled rows are the frames).
    Mat<S> acc(spec_out.circular ? unrolled_rows : 0, spec_out.circular ? w : 0);
    for (Eigen::Index j = 0; j < w; ++j) {
      // acc(e, j) = sum over t of rw(e - t, c - t), for the t with 0 <= c - t < lx (consecutive,
      // t0 .. t1) and 0 <= e - t < lo, added in order of t. Where every such t counts
      // (t1 <= e < t0 + lo), by 64 rows whose sums stay in registers; the edges one by one.
      const Eigen::Index c = c0 + j;
      const int t0 = static_cast<int>(std::max<Eigen::Index>(0, c - lx + 1));
      const int t1 = static_cast<int>(std::min<Eigen::Index>(p - 1, c));
      S* out = spec_out.circular ? acc.col(j).data() : F.col(c).data();
      auto term = [&](int t, Eigen::Index e) { return rw(e - t, c - t - k_lo); };
      auto edge_row = [&](Eigen::Index e) {
        S sum = 0;
        for (int t = t0; t <= t1; ++t) {
          if (e - t >= 0 && e - t < lo) sum += term(t, e);
        }
        out[e] = sum;
      };
      const Eigen::Index in_lo = t1, in_hi = std::max<Eigen::Index>(t0 + lo, in_lo);
      for (Eigen::Index e = 0; e < std::min<Eigen::Index>(in_lo, unrolled_rows); ++e) edge_row(e);
      constexpr int kRows = 64;
      using Run = Eigen::Array<S, kRows, 1>;
      Eigen::Index e = in_lo;
      for (; e + kRows <= in_hi; e += kRows) {
        Run sum = Eigen::Map<const Run>(&rw(e - t0, c - t0 - k_lo));
        for (int t = t0 + 1; t <= t1; ++t) sum += Eigen::Map<const Run>(&rw(e - t, c - t - k_lo));
        Eigen::Map<Run>(out + e) = sum;
      }
      for (; e < unrolled_rows; ++e) edge_row(e);
    }
    auto Fc = F.middleCols(c0, w);
    if (spec_out.circular) {
      Fc.setZero();
      for (int e = 0; e < unrolled_rows; ++e)
        Fc.row(spec_out.frame(0, e, frames_out)) += acc.row(e);
    }
    Fc = inv_count.asDiagonal() * Fc;
  });
  return F;
}

// F X by fixed chunks of kBlendRows output frames (the same result for any thread count).
template <typename S>
Mat<S> blend_product(const Mat<S>& F, const Mat<S>& X, int threads) {
  const Eigen::Index frames_out = F.rows();
  Mat<S> out(frames_out, X.cols());
  const int chunks = static_cast<int>((frames_out + kBlendRows - 1) / kBlendRows);
  parallel::for_chunks(chunks, frames_out * X.rows() >= kThreadedEntries ? threads : 1, [&](int c) {
    const Eigen::Index r0 = c * kBlendRows, h = std::min<Eigen::Index>(kBlendRows, frames_out - r0);
    out.middleRows(r0, h).noalias() = F.middleRows(r0, h) * X;
  });
  return out;
}

}  // namespace

Eigen::MatrixXd blend_weights(const Eigen::MatrixXd& W, int frames_x, const PatchSpec& spec_x,
                              int frames_out, const PatchSpec& spec_out, int threads) {
  return blend_weights_t<double>(W, frames_x, spec_x, frames_out, spec_out, threads);
}

Eigen::MatrixXf blend_weights(const Eigen::MatrixXf& W, int frames_x, const PatchSpec& spec_x,
                              int frames_out, const PatchSpec& spec_out, int threads) {
  return blend_weights_t<float>(W, frames_x, spec_x, frames_out, spec_out, threads);
}

Eigen::MatrixXd blend_product(const Eigen::MatrixXd& F, const Eigen::MatrixXd& X, int threads) {
  if (F.cols() != X.rows())
    throw std::invalid_argument("patch::blend_product: weight columns do not match the frames");
  return blend_product<double>(F, X, threads);
}

Eigen::MatrixXd distances_from_squared(const Eigen::MatrixXd& d2, const PatchSpec& spec_a,
                                       const PatchSpec& spec_b, int threads) {
  if (spec_a.size != spec_b.size)
    throw std::invalid_argument("patch::distances_from_squared: patch sizes differ");
  const int p = spec_a.size;
  const int na = static_cast<int>(d2.rows()), nb = static_cast<int>(d2.cols());
  const int la = spec_a.count(na), lb = spec_b.count(nb);
  // The unrolled frames of each side (a circular spec's wrap-around rows and columns gathered),
  // so that patch i starts at row i and patch k at column k, as distances() unrolls the frames.
  // Linear specs read d2 itself.
  Eigen::MatrixXd gathered;
  if (spec_a.circular || spec_b.circular) {
    const int ra = la > 0 ? la + p - 1 : 0, rb = lb > 0 ? lb + p - 1 : 0;
    gathered.resize(ra, rb);
    for (int g = 0; g < rb; ++g) {
      const int cg = spec_b.frame(0, g, nb);
      for (int e = 0; e < ra; ++e) gathered(e, g) = d2(spec_a.frame(0, e, na), cg);
    }
  }
  const Eigen::MatrixXd& u = gathered.size() > 0 ? gathered : d2;
  Eigen::MatrixXd d(la, lb);
  if (la == 0 || lb == 0) return d;
  const int chunks = static_cast<int>((lb + kCostColumns - 1) / kCostColumns);
  parallel::for_chunks(chunks, Eigen::Index{la} * lb >= kThreadedEntries ? threads : 1, [&](int c) {
    const Eigen::Index k0 = c * kCostColumns, w = std::min<Eigen::Index>(kCostColumns, lb - k0);
    Eigen::MatrixXd part;
    diagonal_sums(Eigen::MatrixXd(u.middleCols(k0, w + p - 1)), p, la, w, 1.0, part);
    d.middleCols(k0, w) = part;
  });
  return d;
}

Eigen::MatrixXd blend(const Eigen::MatrixXd& W, const Eigen::MatrixXd& X, const PatchSpec& spec_x,
                      int frames_out, const PatchSpec& spec_out, int threads) {
  return blend_product<double>(
      blend_weights_t<double>(W, static_cast<int>(X.rows()), spec_x, frames_out, spec_out, threads),
      X, threads);
}

Eigen::MatrixXf blend(const Eigen::MatrixXf& W, const Eigen::MatrixXf& X, const PatchSpec& spec_x,
                      int frames_out, const PatchSpec& spec_out, int threads) {
  return blend_product<float>(
      blend_weights_t<float>(W, static_cast<int>(X.rows()), spec_x, frames_out, spec_out, threads),
      X, threads);
}

}  // namespace mamm::patch
