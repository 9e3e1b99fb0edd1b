// bench_fsugw: the GW gradient and a full FSUGW solve at 300x300, 594x1441 (the paper's largest
// case) and 2000x2000 patches, in float and double, against this machine's Eigen GEMM rate
// measured in the same run. Prints figures; never passes or fails on time.
//
//   build/release/bench/bench_fsugw [--quick | --factored]
//
// --factored: only the fast schedule's low-rank solve (run_factored), per plan entry.
//
// FLOP counts: one gradient = the two products D_Y T (2 L_Y^2 L_X) and (D_Y T) D_X
// (2 L_Y L_X^2); a solve of n iterations evaluates n + 1 gradients (the last for the final
// objective). "GEMM" is the same two products done directly with Eigen, so grad/GEMM shows the
// overhead of the gradient's elementwise work and a solve's GFLOP/s against GEMM shows the
// share of the T-step's elementwise passes (exp, log-sum-exp).
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <mamm/ot/gw_gradient.hpp>
#include <mamm/ot/low_rank.hpp>
#include <mamm/ot/solve_fsugw.hpp>
#include <random>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double median_seconds(const std::function<void()>& fn, int reps) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const auto start = Clock::now();
    fn();
    t.push_back(std::chrono::duration<double>(Clock::now() - start).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

template <typename S>
Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> distances(Eigen::Index n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd P(n, 3);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) P(i, d) = g(rng);
  const Eigen::VectorXd sq = P.rowwise().squaredNorm();
  Eigen::MatrixXd D =
      ((sq.replicate(1, n) + sq.transpose().replicate(n, 1)) - 2.0 * P * P.transpose())
          .cwiseMax(0.0)
          .cwiseSqrt();
  D.diagonal().setZero();
  D = 0.5 * (D + D.transpose());
  return (D / D.maxCoeff()).cast<S>();
}

struct Case {
  Eigen::Index ny, nx;
  int gemm_reps, solve_reps, solve_iterations;
};

template <typename S>
void run(const Case& c, const char* name) {
  using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  const Mat DY = distances<S>(c.ny, 1), DX = distances<S>(c.nx, 2);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Mat C(c.ny, c.nx);
  for (Eigen::Index k = 0; k < c.nx; ++k)
    for (Eigen::Index i = 0; i < c.ny; ++i) C(i, k) = static_cast<S>(u(rng));
  const Vec a = Vec::Constant(c.ny, S(1) / static_cast<S>(c.ny));
  const Vec b = Vec::Constant(c.nx, S(1) / static_cast<S>(c.nx));
  const Mat T = a * b.transpose();
  const double ny = static_cast<double>(c.ny), nx = static_cast<double>(c.nx);
  const double flops = 2.0 * (ny * ny * nx + ny * nx * nx);

  Mat A(c.ny, c.nx), B(c.ny, c.nx);
  const double t_gemm = median_seconds(
      [&] {
        A.noalias() = DY * T;
        B.noalias() = A * DX;
      },
      c.gemm_reps);
  Mat G;
  const double t_grad =
      median_seconds([&] { G = mamm::ot::gw_gradient<S>(DY, DX, T); }, c.gemm_reps);
  mamm::ot::FsugwOptions options;
  options.iterations = c.solve_iterations;
  mamm::ot::FsugwStatus status = mamm::ot::FsugwStatus::Success;
  const double t_solve = median_seconds(
      [&] { status = mamm::ot::solve_fsugw<S>(DY, DX, C, a, b, options).status; }, c.solve_reps);
  const double evals = c.solve_iterations + 1;
  const double per_iter = t_solve / evals;
  std::printf(
      "%5lldx%-5lld %-6s | %8.4f %7.1f | %8.4f %7.1f %5.0f%% | %3d %8.3f %7.1f %5.0f%% | %8.4f "
      "%8.2f %s\n",
      static_cast<long long>(c.ny), static_cast<long long>(c.nx), name, t_gemm,
      flops / t_gemm * 1e-9, t_grad, flops / t_grad * 1e-9, 100.0 * t_gemm / t_grad,
      c.solve_iterations, t_solve, evals * flops / t_solve * 1e-9,
      100.0 * (evals * t_gemm) / t_solve, per_iter - t_gemm, 26.0 * per_iter,
      mamm::ot::to_string(status));
  (void)G;
}

// The fast schedule's solve (low-rank factors, rank 32 for D_Y and 16 for D_X, with a W cost:
// the factored pass of src/ot/solve_factored.cpp) at the paper's final stage (1431 x 584
// patches) and its first (350 x 138), on `threads` threads: seconds a 25-iteration solve and
// nanoseconds per plan entry and iteration (26 passes: 25 iterations and the start's).
void run_factored(Eigen::Index ny, Eigen::Index nx, int reps, int threads) {
  using Mat = Eigen::MatrixXf;
  using Vec = Eigen::VectorXf;
  const Mat DY = distances<float>(ny, 1), DX = distances<float>(nx, 2);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Mat C(ny, nx);
  for (Eigen::Index k = 0; k < nx; ++k)
    for (Eigen::Index i = 0; i < ny; ++i) C(i, k) = static_cast<float>(u(rng));
  const Vec a = Vec::Constant(ny, 1.0f / static_cast<float>(ny));
  const Vec b = Vec::Constant(nx, 1.0f / static_cast<float>(nx));
  mamm::ot::LowRankFactors<float> f;
  mamm::ot::low_rank_symmetric<float>(DY, 32, f.U_Y, f.W_Y);
  mamm::ot::low_rank_symmetric<float>(DX, 16, f.U_X, f.W_X);
  mamm::ot::FsugwOptions options;
  options.threads = threads;
  options.tolerance =
      0;  // the factored path's conditions (solve_fsugw.cpp), as the stages set them
  options.record_trace = false;
  mamm::ot::FsugwStatus status = mamm::ot::FsugwStatus::Success;
  const double t = median_seconds(
      [&] {
        status =
            mamm::ot::solve_fsugw<float>(DY, DX, C, a, b, options, nullptr, nullptr, {}, &f).status;
      },
      reps);
  const double entries = static_cast<double>(ny) * static_cast<double>(nx);
  std::printf(
      "%5lldx%-5lld factored float, %d thread(s): %8.4f s a solve, %5.2f ns an entry "
      "and pass %s\n",
      static_cast<long long>(ny), static_cast<long long>(nx), threads, t,
      t / (26.0 * entries) * 1e9, mamm::ot::to_string(status));
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  if (argc > 1 && std::strcmp(argv[1], "--factored") == 0) {
    for (int threads : {1, 2}) {
      run_factored(1431, 584, 15, threads);
      run_factored(350, 138, 101, threads);
      // the first three stages of a 300-frame sketch
      for (const Eigen::Index n : {65, 90, 123}) run_factored(n, n, 401, threads);
    }
    return 0;
  }
  // Fewer repetitions and iterations for the big sizes keep the whole run to a couple of
  // minutes on a 2-core machine; the 25-iteration column extrapolates from the per-iteration
  // time (26 gradient evaluations: 25 iterations plus the final objective).
  const std::vector<Case> cases =
      quick ? std::vector<Case>{{300, 300, 3, 1, 5}, {594, 1441, 1, 1, 1}}
            : std::vector<Case>{{300, 300, 9, 3, 25}, {594, 1441, 5, 3, 5}, {2000, 2000, 3, 1, 2}};
  std::printf("bench_fsugw: Eigen %d.%d.%d, %s, default FsugwOptions (alpha 0.8, lambda 0.05,\n",
              EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION,
              Eigen::SimdInstructionSetsInUse());
  std::printf("eps 1, capped step); Eigen threads: %d. Times are medians in seconds.\n\n",
              Eigen::nbThreads());
  std::printf("%-11s %-6s | %-16s | %-22s | %-26s | %-17s\n", "patches", "scalar", "GEMM pair",
              "gw_gradient", "solve_fsugw", "per iteration");
  std::printf("%-11s %-6s | %8s %7s | %8s %7s %6s | %3s %8s %7s %6s | %8s %8s\n", "", "", "s",
              "GFLOP/s", "s", "GFLOP/s", "GEMM%", "it", "s", "GFLOP/s", "GEMM%", "non-GEMM",
              "25 it s");
  for (const Case& c : cases) {
    run<float>(c, "float");
    run<double>(c, "double");
  }
  return 0;
}
