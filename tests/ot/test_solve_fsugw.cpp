// solve_fsugw: known outcomes, marginals, constraints, numerical safety, invalid input.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <limits>
#include <mamm/ot/solve_fsugw.hpp>
#include <string>
#include <thread>
#include <vector>

#include "ot_test_util.hpp"

namespace mamm::ot {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double kInf = std::numeric_limits<double>::infinity();

VectorXd uniform(Index n) { return VectorXd::Constant(n, 1.0 / static_cast<double>(n)); }

std::vector<Index> row_argmax(const MatrixXd& T) {
  std::vector<Index> out(static_cast<size_t>(T.rows()));
  for (Index i = 0; i < T.rows(); ++i) T.row(i).maxCoeff(&out[static_cast<size_t>(i)]);
  return out;
}

// A realistic pair: patch distances (p = 11) of a smooth signal and of a transformed copy.
struct Pair {
  MatrixXd DY, DX, C;
};

Pair make_pair(const Eigen::MatrixXd& y_signal, const Eigen::MatrixXd& x_signal) {
  const MatrixXd PY = test::patches(y_signal, 11), PX = test::patches(x_signal, 11);
  MatrixXd DX = test::cdist(PX, PX);
  const double nx = DX.maxCoeff();
  MatrixXd DY = test::cdist(PY, PY);
  return {DY / DY.maxCoeff(), DX / nx, test::cdist(PY, PX) / nx};
}

// Distances between the centre frames of the patches, normalised: a cheap W cost.
MatrixXd centre_cost(const MatrixXd& y, const MatrixXd& x, Index ny, Index nx) {
  MatrixXd C = test::cdist(y.middleRows(5, ny), x.middleRows(5, nx));
  return C / C.maxCoeff();
}

TEST(SolveFsugw, SequenceAgainstItselfIsDiagonal) {
  for (unsigned seed : {3u, 4u, 5u}) {
    const MatrixXd s = test::smooth_signal(70, seed);
    const Pair pr = make_pair(s, s);
    const Index n = pr.DX.rows();
    const FsugwResult<double> r = solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(n), uniform(n));
    ASSERT_TRUE(r.ok()) << r.brief_report();
    const auto am = row_argmax(r.plan);
    for (Index i = 0; i < n; ++i) {
      EXPECT_LE(std::abs(am[size_t(i)] - i), 1) << "seed " << seed << " row " << i;
    }
  }
}

TEST(SolveFsugw, SequenceAgainstItsReverseIsAntiDiagonal) {
  // GW alone cannot tell a sequence from its reverse (the reverse is an exact isometry of the
  // patch distances, POT's test_sanity); a small W term on the patches' centre frames breaks
  // the tie, as the alignment's W cost does.
  for (unsigned seed : {3u, 4u, 5u}) {
    const MatrixXd s = test::smooth_signal(70, seed);
    const MatrixXd rev = s.colwise().reverse();
    const Pair pr = make_pair(rev, s);
    const Index n = pr.DX.rows();
    FsugwOptions options;
    options.alpha = 0.95;
    const FsugwResult<double> r = solve_fsugw<double>(pr.DY, pr.DX, centre_cost(rev, s, n, n),
                                                      uniform(n), uniform(n), options);
    ASSERT_TRUE(r.ok()) << r.brief_report();
    const auto am = row_argmax(r.plan);
    for (Index i = 0; i < n; ++i) {
      EXPECT_LE(std::abs(am[size_t(i)] - (n - 1 - i)), 1) << "seed " << seed << " row " << i;
    }
  }
}

TEST(SolveFsugw, GwOnlyWithAHardKeyframeFollowsTheKeyframe) {
  // alpha = 1 (no W term): one fixed row decides between the diagonal and the anti-diagonal.
  const MatrixXd s = test::smooth_signal(70, 8);
  const Pair pr = make_pair(s, s);
  const Index n = pr.DX.rows();
  FsugwOptions options;
  options.alpha = 1.0;
  for (const bool reverse : {false, true}) {
    const MatrixXd y = reverse ? MatrixXd(s.colwise().reverse()) : s;
    const Pair p2 = make_pair(y, s);
    const std::vector<FixedRow> fixed = {{0, reverse ? n - 1 : 0}};
    const FsugwResult<double> r = solve_fsugw<double>(p2.DY, p2.DX, MatrixXd(), uniform(n),
                                                      uniform(n), options, nullptr, nullptr, fixed);
    ASSERT_TRUE(r.ok()) << r.brief_report();
    const auto am = row_argmax(r.plan);
    for (Index i = 0; i < n; ++i) {
      EXPECT_LE(std::abs(am[size_t(i)] - (reverse ? n - 1 - i : i)), 2) << "row " << i;
    }
  }
  (void)pr;
}

TEST(SolveFsugw, TimeStretchedCopyGivesMonotoneBand) {
  // Y = X played at half speed (twice as many frames); each control patch should map near
  // i * (L_X - 1) / (L_Y - 1) and the argmax should never go back.
  const MatrixXd x = test::smooth_signal(60, 6, 1.0);
  const MatrixXd y = test::smooth_signal(120, 6, 2.0);
  const Pair pr = make_pair(y, x);
  const Index ny = pr.DY.rows(), nx = pr.DX.rows();
  const FsugwResult<double> r = solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), uniform(nx));
  ASSERT_TRUE(r.ok()) << r.brief_report();
  const auto am = row_argmax(r.plan);
  for (Index i = 1; i < ny; ++i) EXPECT_GE(am[size_t(i)], am[size_t(i - 1)] - 1) << "row " << i;
  for (Index i = 0; i < ny; ++i) {
    const double line =
        static_cast<double>(i) * static_cast<double>(nx - 1) / static_cast<double>(ny - 1);
    EXPECT_LE(std::abs(static_cast<double>(am[size_t(i)]) - line), 4.0) << "row " << i;
  }
}

// A random problem of the method's kind: patch distances of two different smooth signals.
Pair random_pair(int frames_y, int frames_x, unsigned seed) {
  return make_pair(test::smooth_signal(frames_y, seed), test::smooth_signal(frames_x, seed + 100));
}

TEST(SolveFsugw, RowsSumToAAndKlShrinksWithLambda) {
  const Pair pr = random_pair(40, 55, 11);
  const Index ny = pr.DY.rows(), nx = pr.DX.rows();
  VectorXd a = test::random_matrix(static_cast<int>(ny), 1, 12, 0.5, 1.5).col(0);
  a /= a.sum();
  const VectorXd b = uniform(nx);
  double previous_kl = kInf;
  for (const double lambda : {0.0, 0.01, 0.05, 0.2, 1.0, 5.0}) {
    FsugwOptions options;
    options.lambda = lambda;
    const FsugwResult<double> r = solve_fsugw<double>(pr.DY, pr.DX, pr.C, a, b, options);
    ASSERT_TRUE(r.ok()) << r.brief_report();
    EXPECT_LT((r.plan.rowwise().sum() - a).cwiseAbs().maxCoeff(), 1e-6 * a.maxCoeff());
    EXPECT_LT((r.plan.rowwise().sum() - a).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_GE(r.plan.minCoeff(), 0.0);
    EXPECT_LT(r.final.kl, previous_kl) << "lambda " << lambda;
    previous_kl = r.final.kl;
  }
  // Balanced: both marginals.
  FsugwOptions balanced;
  balanced.lambda = kInf;
  const FsugwResult<double> r = solve_fsugw<double>(pr.DY, pr.DX, pr.C, a, b, balanced);
  ASSERT_TRUE(r.ok()) << r.brief_report();
  EXPECT_LT((r.plan.rowwise().sum() - a).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((r.plan.colwise().sum().transpose() - b).norm(), balanced.sinkhorn_tolerance);
  EXPECT_LT(r.final.kl, 1e-12);
  EXPECT_GT(r.sinkhorn_iterations, 0);
}

TEST(SolveFsugw, ResultFieldsAreConsistent) {
  const Pair pr = random_pair(30, 35, 13);
  const Index ny = pr.DY.rows(), nx = pr.DX.rows();
  const FsugwOptions options;
  const FsugwResult<double> r = solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), uniform(nx));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.iterations, options.iterations);
  ASSERT_EQ(r.trace.size(), static_cast<size_t>(options.iterations + 1));
  EXPECT_DOUBLE_EQ(r.trace.front(), r.initial.objective);
  EXPECT_DOUBLE_EQ(r.trace.back(), r.final.objective);
  EXPECT_LT(r.final.objective, r.initial.objective);
  EXPECT_DOUBLE_EQ(r.kappa, static_cast<double>(ny));
  const double s_cap = 1.0 / (options.epsilon + r.kappa * options.lambda);
  EXPECT_GT(r.step, 0.0);
  EXPECT_LE(r.step, s_cap);
  const double expected = r.kappa * (options.alpha * r.final.gw + (1 - options.alpha) * r.final.w +
                                     options.lambda * r.final.kl) -
                          options.epsilon * r.final.entropy;
  EXPECT_NEAR(r.final.objective, expected, 1e-12 * std::abs(expected));
  EXPECT_NE(r.brief_report().find("success, 25 iterations"), std::string::npos) << r.brief_report();
  // Deterministic: the same call gives the same bytes.
  const FsugwResult<double> again =
      solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), uniform(nx));
  EXPECT_TRUE((again.plan.array() == r.plan.array()).all());
}

TEST(SolveFsugw, ToleranceStopsEarlyOrReportsNoConvergence) {
  const Pair pr = random_pair(30, 35, 14);
  const Index ny = pr.DY.rows(), nx = pr.DX.rows();
  FsugwOptions options;
  options.iterations = 500;
  options.tolerance = 1e-6;
  const FsugwResult<double> r =
      solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), uniform(nx), options);
  EXPECT_EQ(r.status, FsugwStatus::Success) << r.brief_report();
  EXPECT_LT(r.iterations, 500);
  EXPECT_LE(r.last_change, 1e-6);
  options.iterations = 2;
  const FsugwResult<double> r2 =
      solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), uniform(nx), options);
  EXPECT_EQ(r2.status, FsugwStatus::NoConvergence);
  EXPECT_NE(r2.message.find("above tolerance"), std::string::npos) << r2.message;
  EXPECT_EQ(r2.plan.rows(), ny);
}

TEST(SolveFsugw, MaskAndFixedRowsHoldExactly) {
  // The soft-keyframe layout: the last 3 rows/columns are example patches coupled only to each
  // other; columns 10..14 are a hard negative keyframe; rows 4 and 20 are hard keyframes.
  const Pair pr = random_pair(40, 50, 15);
  const Index ny = pr.DY.rows(), nx = pr.DX.rows();
  PlanMask mask = PlanMask::Ones(ny, nx);
  for (Index i = 0; i < ny; ++i)
    for (Index k = 0; k < nx; ++k) {
      const bool example_row = i >= ny - 3, example_col = k >= nx - 3;
      if (example_row != example_col || (k >= 10 && k < 15)) mask(i, k) = 0;
    }
  const std::vector<FixedRow> fixed = {{4, 7}, {20, 30}};
  VectorXd b = uniform(nx);
  for (Index k = 10; k < 15; ++k) b(k) = 0;  // an unreachable column may have b = 0
  for (const double lambda : {0.05, kInf}) {
    FsugwOptions options;
    options.lambda = lambda;
    VectorXd bb = b;
    if (std::isinf(lambda)) {
      // Balanced needs a feasible b: the example block carries the example rows' mass, and the
      // keyframe columns have room beyond their fixed rows (else Sinkhorn only converges in
      // the limit and reports NoConvergence).
      bb(7) *= 3;
      bb(30) *= 3;
      bb.head(nx - 3) *=
          (static_cast<double>(ny - 3) / static_cast<double>(ny)) / bb.head(nx - 3).sum();
      bb.tail(3).setConstant(1.0 / static_cast<double>(ny));
    }
    const FsugwResult<double> r =
        solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), bb, options, nullptr, &mask, fixed);
    ASSERT_TRUE(r.ok()) << r.brief_report();
    for (Index i = 0; i < ny; ++i)
      for (Index k = 0; k < nx; ++k) {
        if (mask(i, k) == 0) {
          ASSERT_EQ(r.plan(i, k), 0.0) << i << "," << k;
        }
      }
    for (const FixedRow& f : fixed) {
      EXPECT_EQ(r.plan(f.row, f.column), 1.0 / static_cast<double>(ny));
      EXPECT_EQ(r.plan.row(f.row).sum(), r.plan(f.row, f.column));
    }
    EXPECT_LT((r.plan.rowwise().sum() - uniform(ny)).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_GT(r.plan.bottomRightCorner(3, 3).minCoeff(), 0.0);
  }
}

TEST(SolveFsugw, WarmStartIsMaskedAndProjected) {
  const Pair pr = random_pair(30, 30, 16);
  const Index n = pr.DY.rows();
  const FsugwResult<double> cold = solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(n), uniform(n));
  ASSERT_TRUE(cold.ok());
  FsugwOptions options;
  options.iterations = 5;
  const MatrixXd init = 3.0 * cold.plan;  // wrong mass: projected onto the rows first
  const FsugwResult<double> warm =
      solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(n), uniform(n), options, &init);
  ASSERT_TRUE(warm.ok()) << warm.brief_report();
  EXPECT_LT(std::abs(warm.initial.objective - cold.final.objective),
            1e-9 * std::abs(cold.final.objective));
  EXPECT_LT((warm.plan.rowwise().sum() - uniform(n)).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(SolveFsugw, NumericallySafeAcrossEpsilonAndSize) {
  for (const int frames : {12, 13, 60, 400}) {  // 2, 3, 50 and 390 patches
    const Pair pr = random_pair(frames, frames + frames / 3, 17);
    const Index ny = pr.DY.rows(), nx = pr.DX.rows();
    for (const double eps : {0.01, 0.1, 1.0, 10.0}) {
      for (const double lambda : {0.0, 0.05, 1.0, kInf}) {
        for (const StepRule rule : {StepRule::Capped, StepRule::InverseEpsilon}) {
          if (frames == 400 && (lambda != 0.05 || rule != StepRule::Capped)) continue;
          FsugwOptions options;
          options.epsilon = eps;
          options.lambda = lambda;
          options.step_rule = rule;
          options.iterations = frames == 400 ? 10 : 25;
          const FsugwResult<double> r =
              solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), uniform(nx), options);
          const std::string what = "patches " + std::to_string(ny) + " eps " + std::to_string(eps) +
                                   " lambda " + std::to_string(lambda) + " " + to_string(rule);
          ASSERT_TRUE(r.status == FsugwStatus::Success || r.status == FsugwStatus::NoConvergence)
              << what << ": " << r.brief_report();
          ASSERT_TRUE(r.plan.allFinite()) << what;
          ASSERT_GE(r.plan.minCoeff(), 0.0) << what;
          EXPECT_GT(r.plan.rowwise().sum().minCoeff(), 0.0) << what;
          EXPECT_LT((r.plan.rowwise().sum() - uniform(ny)).cwiseAbs().maxCoeff(), 1e-12) << what;
          EXPECT_TRUE(std::isfinite(r.final.objective)) << what;
        }
      }
    }
  }
}

TEST(SolveFsugw, FloatAgreesWithDouble) {
  const Pair pr = random_pair(50, 60, 18);
  const Index ny = pr.DY.rows(), nx = pr.DX.rows();
  const FsugwResult<double> d = solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), uniform(nx));
  const FsugwResult<float> f =
      solve_fsugw<float>(pr.DY.cast<float>(), pr.DX.cast<float>(), pr.C.cast<float>(),
                         uniform(ny).cast<float>(), uniform(nx).cast<float>());
  ASSERT_TRUE(d.ok());
  ASSERT_TRUE(f.ok()) << f.brief_report();
  EXPECT_LT((f.plan.cast<double>() - d.plan).cwiseAbs().maxCoeff() / d.plan.maxCoeff(), 1e-3);
  EXPECT_NEAR(f.final.objective, d.final.objective, 1e-4 * std::abs(d.final.objective));
}

TEST(LowRankSymmetric, FactorsAreBitIdenticalForAnyThreadCountAndNearTheBestRankR) {
  // 600 x 600 (above the threaded size, with a partial 128-row block): the factors for 1 to 3
  // threads are the same bits, and U W is as close to D as the truncated eigendecomposition with
  // the same rank (the best rank-r approximation in the Frobenius norm), within 5 %.
  const Pair pr = random_pair(610, 40, 7);
  const MatrixXd& D = pr.DY;
  ASSERT_EQ(D.rows(), 600);
  MatrixXd U1, W1;
  low_rank_symmetric<double>(D, 16, U1, W1, 12345, 1);
  for (int threads = 2; threads <= 3; ++threads) {
    MatrixXd U, W;
    low_rank_symmetric<double>(D, 16, U, W, 12345, threads);
    EXPECT_TRUE(U == U1 && W == W1) << threads << " threads";
  }
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(D);
  std::vector<Index> order(static_cast<size_t>(D.rows()));
  for (Index i = 0; i < D.rows(); ++i) order[static_cast<size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](Index x, Index y) {
    return std::abs(eig.eigenvalues()(x)) > std::abs(eig.eigenvalues()(y));
  });
  double tail = 0.0;  // ||D - best rank 16||_F^2 = the sum of the other eigenvalues squared
  for (size_t j = 16; j < order.size(); ++j) tail += std::pow(eig.eigenvalues()(order[j]), 2);
  const double err = (D - U1 * W1).norm();
  EXPECT_LT(err, 1.05 * std::sqrt(tail)) << "best " << std::sqrt(tail);
  EXPECT_LT(err, 0.2 * D.norm());
}

TEST(SolveFsugw, ThreadedSolveRunsInAForkedChild) {
  // The worker pool outlives a solve; a fork()ed child has none of its threads and must start
  // its own instead of waiting on them (Python's multiprocessing forks after imports and use).
  const Pair pr = random_pair(400, 380, 31);
  const Index ny = pr.DY.rows(), nx = pr.DX.rows();
  LowRankFactors<double> lr;
  low_rank_symmetric<double>(pr.DY, 12, lr.U_Y, lr.W_Y);
  low_rank_symmetric<double>(pr.DX, 10, lr.U_X, lr.W_X);
  FsugwOptions o;
  o.iterations = 5;
  o.threads = 2;
  const FsugwResult<double> parent = solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny),
                                                         uniform(nx), o, nullptr, nullptr, {}, &lr);
  ASSERT_TRUE(parent.ok()) << parent.brief_report();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const FsugwResult<double> r = solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), uniform(nx),
                                                      o, nullptr, nullptr, {}, &lr);
    _exit(r.ok() && r.plan == parent.plan ? 0 : 1);
  }
  int status = 0;
  pid_t done = 0;
  for (int waited_ms = 0; waited_ms < 60000 && done == 0; waited_ms += 10) {
    done = waitpid(child, &status, WNOHANG);
    if (done == 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (done == 0) {
    kill(child, SIGKILL);
    waitpid(child, &status, 0);
    FAIL() << "the forked child's solve did not finish in 60 s";
  }
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the child's plan differs or its solve failed";
}

TEST(SolveFsugw, ThreadCountDoesNotChangeThePlan) {
  // Sizes that leave partial row blocks (64) and column chunks (64), a mask and a fixed row; the
  // full GEMM path, the low-rank fused path and the trace path, each bit-identical for 1 to 3
  // threads.
  const Pair pr = random_pair(400, 380, 31);  // 390 x 370 patches: above the threading threshold
  const Index ny = pr.DY.rows(), nx = pr.DX.rows();
  PlanMask mask = PlanMask::Ones(ny, nx);
  mask.block(10, 20, 30, 40).setZero();
  const std::vector<FixedRow> fixed = {{7, 3}};
  LowRankFactors<double> lr;
  low_rank_symmetric<double>(pr.DY, 12, lr.U_Y, lr.W_Y);
  low_rank_symmetric<double>(pr.DX, 10, lr.U_X, lr.W_X);
  for (const bool low_rank : {false, true}) {
    for (const bool trace : {false, true}) {
      SCOPED_TRACE(std::string(low_rank ? "low rank" : "full") + (trace ? ", trace" : ""));
      FsugwOptions o;
      o.iterations = 8;
      o.record_trace = trace;
      MatrixXd first;
      for (int threads = 1; threads <= 3; ++threads) {
        o.threads = threads;
        const FsugwResult<double> r =
            solve_fsugw<double>(pr.DY, pr.DX, pr.C, uniform(ny), uniform(nx), o, nullptr, &mask,
                                fixed, low_rank ? &lr : nullptr);
        ASSERT_TRUE(r.ok()) << r.brief_report();
        if (threads == 1) {
          first = r.plan;
        } else {
          EXPECT_TRUE(r.plan == first)
              << threads << " threads: max difference " << (r.plan - first).cwiseAbs().maxCoeff();
        }
      }
    }
  }
  FsugwOptions bad;
  bad.threads = 0;
  EXPECT_NE(bad.validate().find("threads must be from 1 to 64 (got 0)"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Invalid input: a status and a message naming the argument, never a crash.

struct Base {
  MatrixXd DY = test::random_distances(4, 2, 1), DX = test::random_distances(5, 2, 2);
  MatrixXd C = test::random_matrix(4, 5, 3);
  VectorXd a = uniform(4), b = uniform(5);
};

void expect_invalid(const FsugwResult<double>& r, const std::string& needle) {
  EXPECT_EQ(r.status, FsugwStatus::InvalidInput) << r.message;
  EXPECT_NE(r.message.find(needle), std::string::npos) << "message: " << r.message;
  EXPECT_EQ(r.plan.size(), 0);
  EXPECT_NE(r.brief_report().find("invalid_input"), std::string::npos);
}

TEST(SolveFsugwInvalid, Shapes) {
  Base p;
  expect_invalid(solve_fsugw<double>(MatrixXd(4, 3), p.DX, p.C, p.a, p.b), "D_Y must be square");
  expect_invalid(solve_fsugw<double>(p.DY, MatrixXd(), p.C, p.a, p.b), "D_X must be square");
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, MatrixXd(5, 4), p.a, p.b), "C must be 4x5");
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, MatrixXd(), p.a, p.b), "C is empty");
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, uniform(3), p.b), "a must have");
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, uniform(4)), "b must have");
  const MatrixXd init(5, 4);
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, {}, &init), "initial_plan must be");
  const PlanMask mask = PlanMask::Ones(4, 4);
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, {}, nullptr, &mask),
                 "mask must be 4x5");
  // alpha = 1 accepts an empty C.
  FsugwOptions gw_only;
  gw_only.alpha = 1;
  EXPECT_TRUE(solve_fsugw<double>(p.DY, p.DX, MatrixXd(), p.a, p.b, gw_only).ok());
}

TEST(SolveFsugwInvalid, Values) {
  Base p;
  MatrixXd bad = p.DY;
  bad(1, 2) = bad(2, 1) = std::nan("");
  expect_invalid(solve_fsugw<double>(bad, p.DX, p.C, p.a, p.b), "D_Y has a NaN");
  bad = p.DX;
  bad(0, 1) = bad(1, 0) = -0.5;
  expect_invalid(solve_fsugw<double>(p.DY, bad, p.C, p.a, p.b), "D_X has a negative entry");
  bad = p.DX;
  bad(0, 1) += 0.1;
  expect_invalid(solve_fsugw<double>(p.DY, bad, p.C, p.a, p.b), "D_X must be symmetric");
  bad = p.C;
  bad(0, 0) = std::numeric_limits<double>::infinity();
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, bad, p.a, p.b), "C has a NaN or infinite");
  VectorXd a = p.a;
  a(2) = 0;
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, a, p.b), "a must be positive");
  VectorXd b = p.b;
  b(1) = -0.1;
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, b), "b must be nonnegative");
  b = p.b;
  b(1) = 0;
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, b), "b[1] is 0");
  FsugwOptions balanced;
  balanced.lambda = kInf;
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, 2.0 * p.b, balanced), "sum(a) = sum(b)");
  MatrixXd init = MatrixXd::Ones(4, 5);
  init(0, 0) = -1;
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, {}, &init),
                 "initial_plan must be nonnegative");
  init = MatrixXd::Ones(4, 5);
  init.row(3).setZero();
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, {}, &init),
                 "initial_plan row 3 has no mass");
  // The tiled checks find a bad entry in any tile, on either side of the diagonal, in a large D.
  const MatrixXd big = test::random_distances(150, 3, 7);
  for (const auto& [i, j] :
       std::vector<std::pair<Index, Index>>{{140, 3}, {3, 140}, {70, 129}, {149, 148}}) {
    bad = big;
    bad(i, j) += 0.01;
    expect_invalid(
        solve_fsugw<double>(bad, big, MatrixXd::Zero(150, 150), uniform(150), uniform(150)),
        "D_Y must be symmetric");
    bad = big;
    bad(i, j) = std::nan("");
    expect_invalid(
        solve_fsugw<double>(big, bad, MatrixXd::Zero(150, 150), uniform(150), uniform(150)),
        "D_X has a NaN");
  }
  // check_distances off (a caller re-solving with distances it checked): the values are trusted,
  // shapes and everything else are still checked.
  FsugwOptions trusted;
  trusted.check_distances = false;
  bad = p.DX;
  bad(0, 1) += 0.1;
  EXPECT_NE(solve_fsugw<double>(p.DY, bad, p.C, p.a, p.b, trusted).status,
            FsugwStatus::InvalidInput);
  expect_invalid(solve_fsugw<double>(p.DY, MatrixXd::Ones(5, 4), p.C, p.a, p.b, trusted),
                 "D_X must be square");
  a = p.a;
  a(2) = 0;
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, a, p.b, trusted), "a must be positive");
}

TEST(SolveFsugwInvalid, MaskAndFixedRows) {
  Base p;
  PlanMask mask = PlanMask::Ones(4, 5);
  mask.row(2).setZero();
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, {}, nullptr, &mask),
                 "mask makes row 2 all zero");
  mask = PlanMask::Ones(4, 5);
  mask(1, 3) = 0;
  std::vector<FixedRow> fixed = {{1, 3}};
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, {}, nullptr, &mask, fixed),
                 "fixed_rows[0] fixes row 1 to column 3, which the mask forces to zero");
  fixed = {{0, 1}, {0, 2}};
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, {}, nullptr, nullptr, fixed),
                 "fixed_rows[1] fixes row 0 a second time");
  fixed = {{4, 0}};
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, {}, nullptr, nullptr, fixed),
                 "fixed_rows[0] = (4, 0) is outside the 4x5 plan");
  fixed = {{0, 1}, {1, 1}};  // 2 * 1/4 on a column whose balanced b is 1/5
  FsugwOptions balanced;
  balanced.lambda = kInf;
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, balanced, nullptr, nullptr, fixed),
                 "fixed_rows put mass 0.5 on column 1");
  mask = PlanMask::Ones(4, 5);
  mask.col(4).setZero();
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, balanced, nullptr, &mask),
                 "column 4 has b > 0 but is masked for every row");
}

TEST(SolveFsugwInvalid, MisShapedLowRankFactors) {
  // Factors that do not fit D_Y ~= U_Y W_Y and D_X ~= U_X W_X are an error on the factored path
  // and on the stored-log-T path (a trace), never a silent fallback to the dense product.
  Base p;  // 4 x 5
  LowRankFactors<double> good;
  low_rank_symmetric<double>(p.DY, 2, good.U_Y, good.W_Y);
  low_rank_symmetric<double>(p.DX, 2, good.U_X, good.W_X);
  for (const bool trace : {false, true}) {
    SCOPED_TRACE(trace ? "trace" : "factored");
    FsugwOptions o;
    o.record_trace = trace;
    auto solve = [&](const LowRankFactors<double>& f) {
      return solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, o, nullptr, nullptr, {}, &f);
    };
    ASSERT_TRUE(solve(good).ok());
    LowRankFactors<double> f = good;
    f.U_Y = MatrixXd::Ones(3, 2);
    expect_invalid(solve(f), "factors.U_Y must be 4x2 (#patches_y by r_Y, got 3x2)");
    f = good;
    f.W_Y = MatrixXd::Ones(2, 5);
    expect_invalid(solve(f),
                   "factors.W_Y must be 2x4 (r_Y by #patches_y, r_Y from factors.U_Y; got 2x5)");
    f = good;
    f.U_X = MatrixXd::Ones(4, 2);
    expect_invalid(solve(f), "factors.U_X must be 5x2 (#patches_x by r_X, got 4x2)");
    f = good;
    f.W_X = MatrixXd::Ones(3, 5);  // the inner dimensions differ
    expect_invalid(solve(f),
                   "factors.W_X must be 2x5 (r_X by #patches_x, r_X from factors.U_X; got 3x5)");
    // Both sides' factors swapped: every problem is listed.
    f = good;
    std::swap(f.U_Y, f.U_X);
    std::swap(f.W_Y, f.W_X);
    const FsugwResult<double> r = solve(f);
    expect_invalid(r, "factors.U_Y must be 4x2 (#patches_y by r_Y, got 5x2)");
    for (const char* needle :
         {"factors.W_Y must be 2x4", "factors.U_X must be 5x2", "factors.W_X must be 2x5"}) {
      EXPECT_NE(r.message.find(needle), std::string::npos) << needle << " in: " << r.message;
    }
  }
  // The float solver checks them the same way.
  LowRankFactors<float> lf{good.U_Y.cast<float>(), good.W_Y.cast<float>(), good.U_X.cast<float>(),
                           good.W_X.cast<float>().topRows(1)};
  const FsugwResult<float> r =
      solve_fsugw<float>(p.DY.cast<float>(), p.DX.cast<float>(), p.C.cast<float>(),
                         p.a.cast<float>(), p.b.cast<float>(), {}, nullptr, nullptr, {}, &lf);
  EXPECT_EQ(r.status, FsugwStatus::InvalidInput);
  EXPECT_NE(
      r.message.find("factors.W_X must be 2x5 (r_X by #patches_x, r_X from factors.U_X; got 1x5)"),
      std::string::npos)
      << r.message;
  EXPECT_EQ(r.plan.size(), 0);
}

TEST(SolveFsugwInvalid, OptionsAreValidatedAndEveryProblemListed) {
  EXPECT_EQ(FsugwOptions{}.validate(), "");
  FsugwOptions o;
  o.alpha = 1.5;
  o.lambda = -1;
  o.epsilon = 0;
  o.iterations = 0;
  o.tolerance = std::nan("");
  o.step_rule = static_cast<StepRule>(7);
  o.gradient_marginal = static_cast<GradientMarginal>(9);
  o.sinkhorn_iterations = 0;
  o.sinkhorn_tolerance = -1;
  const std::string m = o.validate();
  for (const char* needle :
       {"alpha must be in [0, 1] (got 1.5)", "lambda must be >= 0 or +infinity (got -1)",
        "epsilon must be > 0 and finite (got 0)", "iterations must be >= 1 (got 0)",
        "tolerance must be >= 0 and finite", "step_rule must be Capped or InverseEpsilon (got 7)",
        "gradient_marginal must be Current or Target (got 9)",
        "sinkhorn_iterations must be >= 1 (got 0)",
        "sinkhorn_tolerance must be > 0 and finite (got -1)"}) {
    EXPECT_NE(m.find(needle), std::string::npos) << needle << " in: " << m;
  }
  FsugwOptions inf_eps;
  inf_eps.epsilon = kInf;
  EXPECT_NE(inf_eps.validate().find("epsilon"), std::string::npos);
  FsugwOptions balanced;
  balanced.lambda = kInf;
  EXPECT_EQ(balanced.validate(), "");
  Base p;
  expect_invalid(solve_fsugw<double>(p.DY, p.DX, p.C, p.a, p.b, o), "options: alpha must be");
}

}  // namespace
}  // namespace mamm::ot
