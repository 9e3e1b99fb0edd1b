#include "workers.hpp"

#include <unistd.h>

#include <algorithm>

namespace mamm::parallel {
namespace {

struct SharedPool {
  std::atomic<bool> held{false};
  std::unique_ptr<Workers> workers;  // touched only by the holder
  pid_t owner = 0;                   // the process that started the threads
};

SharedPool& shared_pool() {
  static SharedPool pool;
  return pool;
}

}  // namespace

Lease::Lease(int threads) {
  threads = std::max(threads, 1);
  SharedPool& pool = shared_pool();
  if (threads > 1 && !pool.held.exchange(true)) {
    shared_ = true;
    if (pool.owner != getpid()) {
      // A fork()ed child has none of its parent's threads: never wait on them (release, not
      // destroy: joining them would hang).
      (void)pool.workers.release();
      pool.owner = getpid();
    }
    if (!pool.workers || pool.workers->threads() != threads) {
      pool.workers.reset();
      pool.workers = std::make_unique<Workers>(threads);
    }
    workers_ = pool.workers.get();
    return;
  }
  own_ = std::make_unique<Workers>(threads);
  workers_ = own_.get();
}

Lease::~Lease() {
  if (shared_) shared_pool().held.store(false);
}

}  // namespace mamm::parallel
