#include "workspaces.hpp"

#include <algorithm>
#include <cstdio>
#include <random>

namespace mamm::studio {

Workspace::Workspace(std::string id, std::shared_ptr<const Original> original,
                     std::atomic<unsigned long long>* job_ids)
    : id_(std::move(id)),
      original_(std::move(original)),
      last_used_(std::chrono::steady_clock::now()),
      jobs_(job_ids) {}

std::shared_ptr<const Original> Workspace::original() const {
  std::lock_guard lock(mu_);
  return original_;
}

void Workspace::set_original(std::shared_ptr<const Original> o) {
  jobs_.cancel_all("cancelled: a new original was uploaded");
  std::lock_guard lock(mu_);
  original_ = std::move(o);
}

size_t Workspace::bytes(const Original* shared) const {
  size_t n = jobs_.bytes();
  const auto o = original();
  if (o && o.get() != shared) n += o->bytes();
  return n;
}

namespace {

// A tag drawn once per launch, so that ids of an earlier run of the studio on the same port never
// name a workspace of this one.
std::string launch_tag() {
  std::random_device rd;
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06x", static_cast<unsigned>(rd() & 0xffffff));
  return buf;
}

}  // namespace

Workspaces::Workspaces(std::shared_ptr<const Original> launch, WorkspaceLimits limits)
    : launch_(std::move(launch)),
      limits_(limits),
      default_(std::make_shared<Workspace>("default", launch_, &job_ids_)) {}

std::shared_ptr<Workspace> Workspaces::create() {
  static const std::string tag = launch_tag();
  std::vector<std::shared_ptr<Workspace>> gone;  // destroyed after the lock is released
  std::shared_ptr<Workspace> w;
  {
    std::lock_guard lock(mu_);
    const std::string id = "w" + tag + "-" + std::to_string(next_id_++);
    w = std::make_shared<Workspace>(id, launch_, &job_ids_);
    live_[id] = w;
    evict_locked(w.get(), gone);
  }
  return w;
}

std::shared_ptr<Workspace> Workspaces::find(const std::string& id) {
  if (id.empty() || id == "default") return default_;
  std::vector<std::shared_ptr<Workspace>> gone;
  std::shared_ptr<Workspace> w;
  std::string why;
  {
    std::lock_guard lock(mu_);
    evict_locked(nullptr, gone);  // expires the idle ones first
    if (auto it = live_.find(id); it != live_.end()) {
      w = it->second;
      w->last_used_ = std::chrono::steady_clock::now();
    } else {
      for (const auto& [old, reason] : expired_) {
        if (old == id) why = reason;
      }
    }
  }
  if (w) return w;
  if (why.empty())
    throw WorkspaceGone("no workspace " + id + " (reload the page to get a new one)");
  throw WorkspaceGone("workspace " + id + " has expired: " + why +
                      "; reload the page to start a new one");
}

void Workspaces::enforce(const Workspace* keep) {
  std::vector<std::shared_ptr<Workspace>> gone;
  std::lock_guard lock(mu_);
  evict_locked(keep, gone);
}

void Workspaces::cancel_all(const std::string& reason) {
  std::vector<std::shared_ptr<Workspace>> all{default_};
  {
    std::lock_guard lock(mu_);
    for (const auto& [id, w] : live_) all.push_back(w);
  }
  for (const auto& w : all) w->jobs().cancel_all(reason);
}

size_t Workspaces::count() const {
  std::lock_guard lock(mu_);
  return live_.size();
}

void Workspaces::forget_locked(std::map<std::string, std::shared_ptr<Workspace>>::iterator it,
                               const std::string& why,
                               std::vector<std::shared_ptr<Workspace>>& gone) {
  it->second->jobs().cancel_all("cancelled: its workspace expired (" + why + ")");
  expired_.emplace_back(it->first, why);
  while (expired_.size() > 256) expired_.pop_front();
  gone.push_back(it->second);
  live_.erase(it);
}

void Workspaces::evict_locked(const Workspace* keep,
                              std::vector<std::shared_ptr<Workspace>>& gone) {
  const auto now = std::chrono::steady_clock::now();
  const long idle_s = static_cast<long>(limits_.idle.count());
  for (auto it = live_.begin(); it != live_.end();) {
    auto next = std::next(it);
    if (it->second.get() != keep && now - it->second->last_used_ > limits_.idle)
      forget_locked(it, "unused for more than " + std::to_string(idle_s) + " s", gone);
    it = next;
  }
  auto oldest = [&]() {
    auto best = live_.end();
    for (auto it = live_.begin(); it != live_.end(); ++it) {
      if (it->second.get() == keep) continue;
      if (best == live_.end() || it->second->last_used_ < best->second->last_used_) best = it;
    }
    return best;
  };
  while (live_.size() > limits_.max_workspaces) {
    auto it = oldest();
    if (it == live_.end()) break;
    forget_locked(it,
                  "the studio keeps at most " + std::to_string(limits_.max_workspaces) +
                      " workspaces (one per open page) and this was the least recently used",
                  gone);
  }
  for (;;) {
    size_t total = launch_->bytes() + default_->bytes(launch_.get());
    for (const auto& [id, w] : live_) total += w->bytes(launch_.get());
    if (total <= limits_.max_bytes) break;
    auto it = oldest();
    if (it == live_.end()) break;
    forget_locked(it,
                  "the studio's workspaces held more than " +
                      std::to_string(limits_.max_bytes >> 20) +
                      " MiB and this was the least recently used",
                  gone);
  }
}

}  // namespace mamm::studio
