// Alignment jobs of one workspace: one worker thread, the newest request wins (older ones are
// cancelled through the progress callback), and a bounded number of finished jobs kept for their
// results. Job ids are numbers drawn from a counter that the server's workspaces share, so an id
// names one job across the whole studio.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "studio_core.hpp"

namespace mamm::studio {

enum class JobState { Queued, Running, Done, Failed, Cancelled };
const char* to_string(JobState s);

/// What GET /api/jobs/{id} reports.
struct JobStatus {
  std::string id;
  JobState state = JobState::Queued;
  double progress = 0.0;  ///< 0..1 over the whole job (preview then full schedule)
  std::string phase;      ///< "preview", "full" or "warm" while running
  bool preview_ready = false;
  std::string error;
  double seconds = 0.0;  ///< wall time since the job started running
};

class JobQueue {
 public:
  /// Finished (done, failed, cancelled) jobs kept; older ones are forgotten (404).
  static constexpr size_t kKeepFinished = 16;

  /// `ids`: the counter new job ids are drawn from (shared by every workspace of a server; it
  /// must outlive the queue), or null for a counter of the queue's own.
  explicit JobQueue(std::atomic<unsigned long long>* ids = nullptr);
  ~JobQueue();  ///< cancels what runs and joins the worker
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  /// Queues an alignment and cancels every queued or running job (their error reads "replaced by
  /// job N"). Returns the new job's id.
  std::string submit(std::shared_ptr<const Original> original, AlignRequest request);
  /// Cancels every queued or running job; `reason` becomes their error.
  void cancel_all(const std::string& reason);
  /// Cancels one job if it is queued or running (its error becomes `reason`); a finished job is
  /// left as it is. Returns its status afterwards, or nothing for an unknown id. A running job
  /// reads "running" until its alignment notices the cancel (within one solver iteration).
  std::optional<JobStatus> cancel(const std::string& id, const std::string& reason);
  std::optional<JobStatus> status(const std::string& id) const;
  /// The latest result of a job (the preview while the full schedule runs), or null.
  std::shared_ptr<const AlignOutput> result(const std::string& id) const;
  /// Blocks until no job is queued or running (tests and the benchmark).
  void wait_idle() const;
  /// Bytes held by the kept results and the last plan (estimated from their sizes).
  size_t bytes() const;

 private:
  struct Job {
    std::string id;
    std::shared_ptr<const Original> original;
    AlignRequest request;
    JobState state = JobState::Queued;
    std::atomic<bool> cancel{false};
    std::string cancel_reason;  // the error once the cancel is noticed
    double progress = 0.0;
    std::string phase;
    std::string error;
    std::shared_ptr<const AlignOutput> preview, final;
    std::chrono::steady_clock::time_point started, finished;
  };
  void run();
  void execute(const std::shared_ptr<Job>& job);
  void trim_locked();
  void cancel_locked(Job& j, const std::string& reason);
  std::shared_ptr<Job> find_locked(const std::string& id) const;

  // The last full-length result, for the next request's warm start.
  struct Last {
    std::shared_ptr<const Original> original;
    std::string control_type;
    align::AlignOptions options;
    std::shared_ptr<const AlignOutput> output;
  };
  std::optional<align::WarmStart> warm_start_for(const Job& job) const;

  mutable std::mutex mu_;
  Last last_;  // written and read by the worker thread only
  mutable std::condition_variable cv_, idle_cv_;
  std::deque<std::shared_ptr<Job>> jobs_;  // oldest first
  std::atomic<unsigned long long> own_ids_{1};
  std::atomic<unsigned long long>* ids_;
  bool stop_ = false;
  bool busy_ = false;
  std::thread worker_;
};

}  // namespace mamm::studio
