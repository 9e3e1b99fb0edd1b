// Worker threads (internal to the library: ot/ and patch/ use them). run(tasks, f) calls
// f(task, thread) for every
// task in 0..tasks-1, spread over the threads, and returns when all are done. Callers cut their
// work into pieces whose size does not depend on the thread count (row blocks, column chunks), and
// each piece's arithmetic is the same whichever thread runs it, so results are bit-identical for
// any thread count.
//
// Waiting: a worker polls for the next job for up to 50 microseconds before it sleeps on the
// condition variable, and run() polls for the claimed tasks' end likewise. A solver's passes follow
// each other within microseconds, and a futex wake-up costs tens of microseconds on this project's
// VM: at 350 x 138 (a first-stage plan, 0.1 ms a pass) two threads went from no gain to 1.4x.
#pragma once

#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace mamm::parallel {

class Workers {
 public:
  /// `threads` >= 1 in all, the calling thread included (threads - 1 are started).
  explicit Workers(int threads) {
    // The workers never take a process's signals (SIGINT, SIGTERM): they start with every signal
    // blocked, so a program's handler or sigwait() thread gets them whenever the pool was started.
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    for (int t = 1; t < threads; ++t) pool_.emplace_back([this, t] { loop(t); });
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
  }
  ~Workers() {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
      ++generation_;
    }
    start_.notify_all();
    for (std::thread& t : pool_) t.join();
  }
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;

  int threads() const { return static_cast<int>(pool_.size()) + 1; }

  /// f(task, thread) with thread in 0..threads()-1 (0 is the caller); rethrows the first
  /// exception a task threw once all have stopped.
  ///
  /// run() waits only for the tasks a worker has claimed, never for a worker to wake up: a
  /// worker that the system has not scheduled yet (a busy machine: a build, a browser, another
  /// alignment) claims nothing, and the caller runs the tasks itself. (Waiting for every worker
  /// to check in made each of an alignment's thousands of passes wait for a time slice: at a
  /// load of 8-9 on two cores the paper's case took 1.35x the wall time it takes this way.)
  void run(int tasks, const std::function<void(int, int)>& f) {
    if (pool_.empty() || tasks <= 1) {
      for (int i = 0; i < tasks; ++i) f(i, 0);
      return;
    }
    std::uint64_t gen = 0;
    {
      std::lock_guard lock(mu_);
      job_ = &f;
      tasks_ = tasks;
      finished_.store(0);
      error_ = nullptr;
      gen = ++generation_;
      next_.store(gen << 32);  // this generation, task 0
    }
    start_.notify_all();
    work(gen, f, tasks, 0);
    // Every task is claimed; the ones a worker is running are usually about done: a short spin
    // before sleeping saves a wake-up.
    if (!spin_until([&] { return finished_.load() == tasks; })) {
      std::unique_lock lock(mu_);
      done_.wait(lock, [&] { return finished_.load() == tasks; });
    }
    std::lock_guard lock(mu_);
    job_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
  // Claims and runs tasks of generation `gen` until none is left. A claim succeeds only while
  // next_ still reads (gen, i) with i < tasks, so a claimed task's run() is still waiting for it
  // and `f` is alive; a worker that comes late for a finished generation claims nothing.
  void work(std::uint64_t gen, const std::function<void(int, int)>& f, int tasks, int thread) {
    for (;;) {
      std::uint64_t v = next_.load();
      int i = -1;
      while ((v >> 32) == gen && static_cast<int>(v & 0xffffffffu) < tasks) {
        if (next_.compare_exchange_weak(v, v + 1)) {
          i = static_cast<int>(v & 0xffffffffu);
          break;
        }
      }
      if (i < 0) return;
      try {
        f(i, thread);
      } catch (...) {
        std::lock_guard lock(mu_);
        if (!error_) error_ = std::current_exception();
      }
      if (finished_.fetch_add(1) + 1 == tasks) {
        std::lock_guard lock(mu_);  // run() may be between its check and its wait
        done_.notify_one();
      }
    }
  }
  // Polls `ready` for up to kSpin; true when it became true.
  template <typename F>
  static bool spin_until(F&& ready) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0;; ++i) {
      if (ready()) return true;
      if ((i & 63) == 63) {
        if (std::chrono::steady_clock::now() - t0 > kSpin) return false;
        std::this_thread::yield();  // more threads than cores: let the one with work run
      }
    }
  }
  void loop(int thread) {
    std::uint64_t seen = 0;
    for (;;) {
      if (!spin_until([&] { return generation_.load() != seen; })) {
        std::unique_lock lock(mu_);
        start_.wait(lock, [&] { return generation_ != seen; });
      }
      const std::function<void(int, int)>* job = nullptr;
      int tasks = 0;
      std::uint64_t gen = 0;
      {
        std::lock_guard lock(mu_);
        if (stop_) return;
        seen = gen = generation_;
        job = job_;
        tasks = tasks_;
      }
      if (job != nullptr) work(gen, *job, tasks, thread);
    }
  }

  std::vector<std::thread> pool_;
  std::mutex mu_;
  std::condition_variable start_, done_;
  // Written under mu_: the current job, its task count and generation (job_ is null between
  // runs); the generation is also read without the lock by the workers' polling.
  const std::function<void(int, int)>* job_ = nullptr;
  int tasks_ = 0;
  std::atomic<std::uint64_t> generation_{0};
  bool stop_ = false;
  std::exception_ptr error_;
  // Lock-free: the next task to claim as (generation << 32 | task), and the tasks finished in
  // this generation.
  std::atomic<std::uint64_t> next_{0};
  std::atomic<int> finished_{0};
  static constexpr std::chrono::microseconds kSpin{50};
};

/// The process-wide pool, held by one caller at a time: `threads` in all (the caller's
/// included) while the lease lives. The pool's threads stay between leases, so a caller that
/// runs many short jobs (an alignment's rounds: the W cost, the blend, each solve) starts no
/// thread of its own. When another caller holds the pool (concurrent alignments, or a nested
/// lease) the lease starts a private pool instead; in a fork()ed child, which has none of the
/// parent's threads, the shared pool is started afresh. Results are the same either way (callers
/// cut fixed pieces).
class Lease {
 public:
  explicit Lease(int threads);
  ~Lease();
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;

  Workers& workers() { return *workers_; }

 private:
  bool shared_ = false;
  std::unique_ptr<Workers> own_;
  Workers* workers_ = nullptr;
};

/// f(c) for the chunks c = 0 .. chunks-1 on up to `threads` threads, the calling one included
/// (the process-wide pool through a Lease; in order on the calling thread for one); rethrows the
/// first exception. Callers cut fixed-size chunks, so that results do not depend on the count.
template <typename F>
void for_chunks(int chunks, int threads, F&& f) {
  threads = std::clamp(threads, 1, std::max(chunks, 1));
  if (threads == 1) {
    for (int c = 0; c < chunks; ++c) f(c);
    return;
  }
  Lease lease(threads);
  lease.workers().run(chunks, [&](int c, int) { f(c); });
}

/// The default thread count of the library's options (threads = 0): one per core, at most 8.
inline int default_thread_count() {
  const unsigned cores = std::thread::hardware_concurrency();
  return cores == 0 ? 1 : static_cast<int>(std::min(cores, 8u));
}

}  // namespace mamm::parallel
