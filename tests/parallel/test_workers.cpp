// The worker pool (src/parallel/workers.hpp): every task of every run exactly once, by the job of
// that run, whatever the threads do in between (workers that miss runs, more threads than cores);
// exceptions come back to the caller once every task has stopped.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "parallel/workers.hpp"

namespace mamm::parallel {
namespace {

TEST(Workers, EveryTaskOfEveryRunOnceByThatRunsJob) {
  // Many short runs back to back with changing task counts: a worker that wakes late for a
  // finished run must not run its job again nor take a task of the next run with the old job.
  for (int threads : {2, 3, 8}) {
    Workers w(threads);
    for (int run = 0; run < 3000; ++run) {
      const int tasks = 2 + (run * 7) % 13;
      std::vector<std::atomic<int>> hits(static_cast<size_t>(tasks));
      std::atomic<int> wrong_thread{0};
      w.run(tasks, [&, run](int task, int thread) {
        if (thread < 0 || thread >= threads) wrong_thread.fetch_add(1);
        hits[static_cast<size_t>(task)].fetch_add(run + 1);
      });
      for (int t = 0; t < tasks; ++t)
        ASSERT_EQ(hits[static_cast<size_t>(t)].load(), run + 1)
            << threads << " threads, run " << run;
      ASSERT_EQ(wrong_thread.load(), 0);
    }
  }
}

TEST(Workers, EachThreadIndexIsUsedByOneThreadAtATime) {
  // Callers keep scratch per thread index: two tasks running at once never share one.
  Workers w(4);
  std::vector<std::atomic<int>> inside(4);
  std::atomic<int> clashes{0};
  for (int run = 0; run < 200; ++run) {
    w.run(16, [&](int, int thread) {
      if (inside[static_cast<size_t>(thread)].fetch_add(1) != 0) clashes.fetch_add(1);
      std::this_thread::sleep_for(std::chrono::microseconds(20));
      inside[static_cast<size_t>(thread)].fetch_sub(1);
    });
  }
  EXPECT_EQ(clashes.load(), 0);
}

TEST(Workers, RethrowsTheFirstExceptionAfterEveryTaskStopped) {
  Workers w(3);
  std::atomic<int> ran{0};
  EXPECT_THROW(w.run(50,
                     [&](int task, int) {
                       ran.fetch_add(1);
                       if (task == 7) throw std::runtime_error("task 7");
                     }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 50);  // the other tasks still ran; none is running now
  int after = 0;
  w.run(5, [&](int, int) { ++after; });  // the pool still works (tasks may run on any thread)
  EXPECT_GE(after, 1);
}

TEST(Workers, TwoPoolsOnMoreThreadsThanCoresStayCorrect) {
  // Two alignments at once (the studio's workspaces) with more threads than the machine has
  // cores: workers often miss a run entirely, and the caller runs its tasks; every run still
  // completes with every task done once.
  auto hammer = [](long* out) {
    Workers w(6);
    long sum = 0;
    for (int run = 0; run < 3000; ++run) {
      std::vector<std::atomic<int>> hits(5);
      w.run(5, [&](int task, int) { hits[static_cast<size_t>(task)].fetch_add(1); });
      for (int t = 0; t < 5; ++t) sum += hits[static_cast<size_t>(t)].load() * (t + 1);
    }
    *out = sum;
  };
  long s1 = 0, s2 = 0;
  std::thread other(hammer, &s2);
  hammer(&s1);
  other.join();
  EXPECT_EQ(s1, 3000L * 15);
  EXPECT_EQ(s2, 3000L * 15);
}

}  // namespace
}  // namespace mamm::parallel
