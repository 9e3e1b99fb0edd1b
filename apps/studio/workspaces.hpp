// The studio's workspaces: each page load gets its own original, jobs and warm-start plan, so one
// tab's upload or request never changes another's. Requests that name no workspace (scripts,
// curl) share the default one, which never expires. Workspaces expire after an idle time and are
// bounded in number and in memory: the least recently used goes first, and its id is remembered
// (a bounded number of them) so that its tab is told why, not just "unknown".
#pragma once

#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "jobs.hpp"
#include "studio_core.hpp"

namespace mamm::studio {

struct WorkspaceLimits {
  size_t max_workspaces = 16;          ///< besides the default one (16)
  std::chrono::seconds idle{30 * 60};  ///< unused for longer: expired (30 min)
  size_t max_bytes = size_t{2} << 30;  ///< all workspaces' originals and results (2 GiB)
};

/// A request named a workspace that expired or never existed; what() says which and why.
class WorkspaceGone : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Workspace {
 public:
  Workspace(std::string id, std::shared_ptr<const Original> original,
            std::atomic<unsigned long long>* job_ids);

  const std::string& id() const { return id_; }
  std::shared_ptr<const Original> original() const;
  /// Replaces the original and cancels this workspace's jobs ("cancelled: a new original was
  /// uploaded").
  void set_original(std::shared_ptr<const Original> o);
  JobQueue& jobs() { return jobs_; }
  /// Bytes of its own original (not the launch original, which every workspace shares) and its
  /// kept results.
  size_t bytes(const Original* shared) const;

 private:
  friend class Workspaces;
  const std::string id_;
  mutable std::mutex mu_;
  std::shared_ptr<const Original> original_;
  std::chrono::steady_clock::time_point last_used_;  // guarded by Workspaces::mu_
  JobQueue jobs_;
};

class Workspaces {
 public:
  /// `launch`: the original every new workspace starts with.
  Workspaces(std::shared_ptr<const Original> launch, WorkspaceLimits limits);

  /// A new workspace (after expiring idle ones and making room within the limits).
  std::shared_ptr<Workspace> create();
  /// The workspace `id` names ("" or "default": the default one), marked as used now. Throws
  /// WorkspaceGone naming the reason when it expired or was never made.
  std::shared_ptr<Workspace> find(const std::string& id);
  /// Applies the limits again (after an upload grew a workspace); `keep` is never evicted.
  void enforce(const Workspace* keep);
  /// Cancels every job of every workspace (the server is stopping).
  void cancel_all(const std::string& reason);
  size_t count() const;  ///< workspaces besides the default one
  const WorkspaceLimits& limits() const { return limits_; }

 private:
  // Removes what is over the limits into `gone` (destroyed by the caller, outside the lock: a
  // queue joins its worker).
  void evict_locked(const Workspace* keep, std::vector<std::shared_ptr<Workspace>>& gone);
  void forget_locked(std::map<std::string, std::shared_ptr<Workspace>>::iterator it,
                     const std::string& why, std::vector<std::shared_ptr<Workspace>>& gone);

  const std::shared_ptr<const Original> launch_;
  const WorkspaceLimits limits_;
  std::atomic<unsigned long long> job_ids_{1};
  mutable std::mutex mu_;
  std::shared_ptr<Workspace> default_;
  std::map<std::string, std::shared_ptr<Workspace>> live_;
  std::deque<std::pair<std::string, std::string>> expired_;  // id, why; the latest 256
  unsigned long long next_id_ = 1;
};

}  // namespace mamm::studio
