#include "jobs.hpp"

#include <algorithm>
#include <chrono>
#include <exception>

#include "mamm/pipeline/library_schedule.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mamm::studio {

const char* to_string(JobState s) {
  switch (s) {
    case JobState::Queued:
      return "queued";
    case JobState::Running:
      return "running";
    case JobState::Done:
      return "done";
    case JobState::Failed:
      return "failed";
    case JobState::Cancelled:
      return "cancelled";
  }
  return "?";
}

JobQueue::JobQueue(std::atomic<unsigned long long>* ids)
    : ids_(ids ? ids : &own_ids_), worker_([this] { run(); }) {}

JobQueue::~JobQueue() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
    for (auto& j : jobs_) j->cancel = true;
  }
  cv_.notify_all();
  worker_.join();
}

std::string JobQueue::submit(std::shared_ptr<const Original> original, AlignRequest request) {
  auto job = std::make_shared<Job>();
  job->original = std::move(original);
  job->request = std::move(request);
  const std::string id = std::to_string(ids_->fetch_add(1));
  {
    std::lock_guard lock(mu_);
    for (auto& j : jobs_) cancel_locked(*j, "replaced by job " + id);
    job->id = id;
    jobs_.push_back(job);
    trim_locked();
  }
  cv_.notify_all();
  return id;
}

void JobQueue::cancel_locked(Job& j, const std::string& reason) {
  if (j.state == JobState::Queued) {
    j.state = JobState::Cancelled;
    j.error = reason;
    j.original.reset();  // never runs now
  } else if (j.state == JobState::Running && !j.cancel) {
    j.cancel_reason = reason;
    j.cancel = true;
  }
}

void JobQueue::cancel_all(const std::string& reason) {
  std::lock_guard lock(mu_);
  for (auto& j : jobs_) cancel_locked(*j, reason);
}

std::optional<JobStatus> JobQueue::cancel(const std::string& id, const std::string& reason) {
  {
    std::lock_guard lock(mu_);
    const auto j = find_locked(id);
    if (!j) return std::nullopt;
    cancel_locked(*j, reason);
  }
  return status(id);
}

size_t JobQueue::bytes() const {
  auto output_bytes = [](const AlignOutput* o) -> size_t {
    if (!o) return 0;
    return o->bvh.size() + o->json.size() + bytes_of(o->plan) + bytes_of(o->control) +
           (o->motion ? bytes_of(*o->motion) : 0);
  };
  std::lock_guard lock(mu_);
  size_t n = 0;
  for (const auto& j : jobs_) n += output_bytes(j->preview.get()) + output_bytes(j->final.get());
  return n;  // the last plan is one of the kept finals, or of a job already forgotten:
             // counted with its job, or not at all (it is replaced by the next full result)
}

std::shared_ptr<JobQueue::Job> JobQueue::find_locked(const std::string& id) const {
  for (const auto& j : jobs_) {
    if (j->id == id) return j;
  }
  return nullptr;
}

std::optional<JobStatus> JobQueue::status(const std::string& id) const {
  std::lock_guard lock(mu_);
  const auto j = find_locked(id);
  if (!j) return std::nullopt;
  JobStatus s;
  s.id = j->id;
  s.state = j->state;
  s.progress = j->progress;
  s.phase = j->state == JobState::Running ? j->phase : "";
  s.preview_ready = j->preview != nullptr;
  s.error = j->error;
  if (j->state == JobState::Running) {
    s.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - j->started).count();
  } else if (j->state != JobState::Queued && j->finished > j->started) {
    s.seconds = std::chrono::duration<double>(j->finished - j->started).count();
  }
  return s;
}

std::shared_ptr<const AlignOutput> JobQueue::result(const std::string& id) const {
  std::lock_guard lock(mu_);
  const auto j = find_locked(id);
  if (!j) return nullptr;
  return j->final ? j->final : j->preview;
}

void JobQueue::wait_idle() const {
  std::unique_lock lock(mu_);
  idle_cv_.wait(lock, [&] {
    return !busy_ && std::none_of(jobs_.begin(), jobs_.end(),
                                  [](const auto& j) { return j->state == JobState::Queued; });
  });
}

// Forgets the oldest finished jobs beyond kKeepFinished; queued and running ones always stay.
void JobQueue::trim_locked() {
  size_t finished = 0;
  for (const auto& j : jobs_)
    finished += j->state != JobState::Queued && j->state != JobState::Running;
  for (auto it = jobs_.begin(); it != jobs_.end() && finished > kKeepFinished;) {
    if ((*it)->state != JobState::Queued && (*it)->state != JobState::Running) {
      it = jobs_.erase(it);
      --finished;
    } else {
      ++it;
    }
  }
}

void JobQueue::run() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [&] {
        return stop_ || std::any_of(jobs_.begin(), jobs_.end(),
                                    [](const auto& j) { return j->state == JobState::Queued; });
      });
      if (stop_) return;
      for (auto& j : jobs_) {
        if (j->state == JobState::Queued) {
          job = j;
          break;
        }
      }
      job->state = JobState::Running;
      job->started = std::chrono::steady_clock::now();
      busy_ = true;
    }
    execute(job);
    {
      std::lock_guard lock(mu_);
      busy_ = false;
      trim_locked();
    }
#if defined(__GLIBC__)
    // An alignment frees tens of MB of matrices; glibc keeps freed memory in per-thread arenas,
    // so a studio of many workspaces grows and wobbles in resident memory unless it is given back.
    malloc_trim(0);
#endif
    idle_cv_.notify_all();
  }
}

// A warm start from the last full-length result when the job asks for one and the plan fits:
// the same original, control type and width, patch and loop (align::realign checks the plan's
// shape again and falls back to the full schedule itself).
std::optional<align::WarmStart> JobQueue::warm_start_for(const Job& job) const {
  const AlignRequest& req = job.request;
  const Last& l = last_;
  if (!req.warm || !l.output || l.original != job.original || l.control_type != req.control_type ||
      l.output->control.cols() != req.control.y.values.cols() ||
      l.options.patch != req.options.align.patch || l.options.loop != req.options.align.loop ||
      l.output->plan.size() == 0)
    return std::nullopt;
  align::WarmStart w;
  w.plan = l.output->plan;
  w.control = l.output->control;
  return w;
}

void JobQueue::execute(const std::shared_ptr<Job>& job) {
  const AlignRequest& req = job->request;
  // Under the library schedule (asked for, or a library above its threshold) there is no
  // preview: it would align the whole library densely at a third of its length (4,000 frames or
  // more against the control), slower than the library schedule's full run.
  const bool preview_first =
      req.refine && pipeline::effective_schedule(req.options, job->original->prepared.frames()) !=
                        align::Schedule::Library;
  // With a preview, it takes the first 25 % of the progress bar.
  const double split = preview_first ? 0.25 : 0.0;
  auto progress_from = [&](double lo, double hi) {
    return [this, job, lo, hi](const align::Progress& p) {
      std::lock_guard lock(mu_);
      job->progress = lo + (hi - lo) * std::clamp(p.fraction, 0.0, 1.0);
      return !job->cancel.load();
    };
  };
  auto finish = [&](JobState s, const std::string& error) {
    std::lock_guard lock(mu_);
    job->state = s;
    job->error = error;
    job->finished = std::chrono::steady_clock::now();
    if (s == JobState::Done) job->progress = 1.0;
    // A finished job keeps only its texts: its original may have been replaced by an upload,
    // and the kept jobs would otherwise hold every replaced original alive.
    job->original.reset();
  };
  // The full-length run (warm or the full schedule): it becomes the job's result and the next
  // warm start's source. False when cancelled.
  auto cancelled = [&] {
    std::string reason;
    {
      std::lock_guard lock(mu_);
      reason = job->cancel_reason.empty() ? "cancelled" : job->cancel_reason;
    }
    finish(JobState::Cancelled, reason);
  };
  auto run_final = [&](double lo, const align::WarmStart* warm) {
    auto out = std::make_shared<AlignOutput>();
    if (!run_alignment(*job->original, req, true, progress_from(lo, 1.0), *out, warm)) {
      cancelled();
      return false;
    }
    last_ = {job->original, req.control_type, req.options.align, out};
    {
      std::lock_guard lock(mu_);
      job->final = std::move(out);
    }
    finish(JobState::Done, "");
    return true;
  };
  try {
    if (const std::optional<align::WarmStart> warm = warm_start_for(*job)) {
      {
        std::lock_guard lock(mu_);
        job->phase = "warm";
      }
      run_final(0.0, &*warm);
      return;
    }
    if (preview_first) {
      {
        std::lock_guard lock(mu_);
        job->phase = "preview";
      }
      auto out = std::make_shared<AlignOutput>();
      if (!run_alignment(*job->original, req, false, progress_from(0.0, split), *out)) {
        cancelled();
        return;
      }
      std::lock_guard lock(mu_);
      job->preview = std::move(out);
    }
    {
      std::lock_guard lock(mu_);
      job->phase = "full";
      if (job->cancel) {
        job->state = JobState::Cancelled;
        job->finished = std::chrono::steady_clock::now();
        job->error = job->cancel_reason.empty() ? "cancelled" : job->cancel_reason;
        job->original.reset();
        return;
      }
    }
    run_final(split, nullptr);
  } catch (const std::exception& e) {
    finish(JobState::Failed, e.what());
  } catch (...) {
    finish(JobState::Failed, "unknown error");
  }
}

}  // namespace mamm::studio
