#include "live.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <vector>

#include "mamm/control/keyframes.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::studio {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string show(const json& v) {
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 40) + "..." : s;
}

double number(const json& v, const std::string& field) {
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw BadRequest(field + ": expected a finite number, got " + show(v));
  return v.get<double>();
}

}  // namespace

LiveRequest parse_live_request(const json& body, const Original& original) {
  LiveRequest r;
  if (body.is_null()) return r;
  if (!body.is_object()) throw BadRequest("body: expected a JSON object, got " + show(body));
  for (const auto& [key, value] : body.items()) {
    if (key != "latency" && key != "alpha" && key != "lambda" && key != "epsilon" &&
        key != "foot_lock" && key != "speed_limit" && key != "keyframes")
      throw BadRequest(key +
                       ": unknown field (expected latency, alpha, lambda, epsilon, foot_lock, "
                       "speed_limit or keyframes)");
  }
  if (body.contains("keyframes") && !body["keyframes"].is_null()) {
    const json& kf = body["keyframes"];
    if (!kf.is_object()) throw BadRequest("keyframes: expected an object, got " + show(kf));
    constexpr size_t kMaxEach = 64;  // as POST /api/align
    for (const char* name : {"soft", "hard", "negative"}) {
      if (kf.contains(name) && kf[name].is_array() && kf[name].size() > kMaxEach) {
        throw BadRequest(std::string("keyframes.") + name + ": more than " +
                         std::to_string(kMaxEach));
      }
    }
    // The stream's control is neither stretched nor normalised: "time" is seconds of it as
    // drawn, a soft key's "point" a raw sample.
    const control::KeyframeTiming timing = original.prepared.keyframe_timing(kFps);
    try {
      r.constraints = control::keyframes_from_json(kf, timing, control::KeyframeNames::Studio);
    } catch (const control::KeyframeError& e) {
      throw BadRequest(std::string("keyframes.") + e.what());
    }
  }
  if (body.contains("latency")) {
    r.latency = number(body["latency"], "latency");
    if (r.latency < 0.1 || r.latency > 2.0)
      throw BadRequest("latency: expected seconds from 0.1 to 2, got " + num(r.latency));
  }
  pipeline::RunOptions o;
  for (const char* key : {"alpha", "lambda", "epsilon", "foot_lock", "speed_limit"}) {
    if (!body.contains(key)) continue;
    try {
      pipeline::set_option(o, key, body[key]);
    } catch (const pipeline::OptionError& e) {
      throw BadRequest(e.key() + ": " + e.detail());
    }
  }
  r.align = o.align;
  r.foot_lock = o.foot_lock;
  r.speed_limit = o.speed_limit;
  return r;
}

namespace {

align::StreamOptions stream_options(const LiveRequest& r) {
  align::StreamOptions so;
  so.lookahead = align::StreamOptions::frames_for(r.latency, kFps);
  so.hop = std::min(so.hop, so.lookahead);
  so.window = std::max(so.window, 2 * so.lookahead + 2 * r.align.patch);
  return so;
}

}  // namespace

LiveSession::LiveSession(std::string id, std::string workspace,
                         std::shared_ptr<const Original> original, const LiveRequest& request)
    : id_(std::move(id)),
      workspace_(std::move(workspace)),
      original_(std::move(original)),
      lookahead_(stream_options(request).lookahead),
      stream_(original_->X(), request.align, stream_options(request), request.constraints),
      shaped_(original_->prepared, request.speed_limit, request.foot_lock),
      last_input_(Clock::now()) {
  if (!stream_.ok()) throw BadRequest("keyframes: " + stream_.message());
  if (shaped_.locking()) stream_.carry(shaped_.contacts());
  event("start", {{"stream", id_},
                  {"fps", kFps},
                  {"lookahead_frames", lookahead_},
                  {"lookahead_seconds", lookahead_ / kFps},
                  {"soft_keys", request.constraints.soft.size()},
                  {"hard_keys", request.constraints.hard.size()},
                  {"negative_ranges", request.constraints.negative.size()},
                  {"foot_lock", shaped_.locking()},
                  {"speed_limit", request.speed_limit}});
}

void LiveSession::event(const std::string& name, const json& data) {
  queue_ += "event: " + name + "\ndata: " + data.dump() + "\n\n";
  cv_.notify_all();
}

void LiveSession::fail_locked(const std::string& why) {
  if (ended_ || closed_) return;
  closed_ = true;
  event("error", {{"error", why}});
}

void LiveSession::emit_frames() {
  const Eigen::MatrixXd features = stream_.pull();
  const Eigen::MatrixXd votes = stream_.pull_carried();
  if (features.rows() == 0) return;
  const motion::Motion part = shaped_.next(features, votes);
  const json pos = positions_json(part);
  const json& rows = pos["frames"];
  // One event per frame: "frame" k of the output (the control frame at t0 + k / fps), the
  // control frames received when it became final, and its joint positions (as GET /api/motion).
  for (size_t i = 0; i < rows.size(); ++i) {
    event("frame",
          {{"frame", frames_out_++}, {"received", stream_.received()}, {"positions", rows[i]}});
  }
}

json LiveSession::push(const json& points, bool end) {
  std::unique_lock lock(mu_);
  if (closed_) throw LiveGone("live stream " + id_ + " is closed");
  if (ended_) throw LiveGone("live stream " + id_ + " has ended");
  // Idle counts from the end of this batch's handling (on every way out), not its arrival: a
  // batch that takes the solver longer than the idle limit (the cold first step under a
  // sanitizer, a loaded machine) must not get its own stream closed as idle before the page can
  // send the next one. idle() waits for mu_, so nothing reads the time while the batch runs.
  struct Touch {
    Clock::time_point& at;
    ~Touch() { at = Clock::now(); }
  } touch{last_input_};
  if (!points.is_array())
    throw BadRequest("points: expected an array of [x, y, t], got " + show(points));
  // Check the whole batch first, so that a bad point leaves the stream as it was.
  double last = pen_.started() ? pen_.last_time() : -INFINITY;
  std::vector<std::array<double, 3>> p;
  p.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const std::string f = "points[" + std::to_string(i) + "]";
    const json& q = points[i];
    if (!q.is_array() || q.size() != 3)
      throw BadRequest(f + ": expected [x, y, t] (t in seconds), got " + show(q));
    std::array<double, 3> v{};
    for (size_t c = 0; c < 3; ++c) {
      v[c] = number(q[c], f + "[" + std::to_string(c) + "]");
      if (std::abs(v[c]) > 1e7)
        throw BadRequest(f + "[" + std::to_string(c) + "]: expected a number within +-1e7, got " +
                         num(v[c]));
    }
    if (v[2] < last)
      throw BadRequest(f + ": time " + num(v[2]) + " s goes back (previous " + num(last) + " s)");
    const double t0 = pen_.started() ? pen_.start_time() : p.empty() ? v[2] : p.front()[2];
    if ((v[2] - t0) * kFps > kMaxRequestControlFrames) {
      throw BadRequest(f + ": the stream would last " + num(v[2] - t0) + " s, more than the " +
                       num(kMaxRequestControlFrames / kFps) + " s limit");
    }
    last = v[2];
    p.push_back(v);
  }
  // Resample at kFps as the points come (control::SketchStream, as `mamm stream --control-type
  // sketch`): frame k is the pen at t0 + k / kFps, final once a point at or after it has come.
  std::vector<Eigen::RowVector2d> rows;
  for (const auto& v : p) {
    const Eigen::MatrixXd made = pen_.add(v[0], v[1], v[2]);
    for (Eigen::Index i = 0; i < made.rows(); ++i) rows.emplace_back(made.row(i));
  }
  if (!rows.empty()) {
    Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), 2);
    for (size_t i = 0; i < rows.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = rows[i];
    if (stream_.push(m) != align::AlignStatus::Success) {
      const std::string why = "stream: " + stream_.message();
      fail_locked(why);
      throw BadRequest(why);
    }
  }
  emit_frames();
  if (end) {
    if (stream_.finish() != align::AlignStatus::Success) {
      const std::string why = "stream: " + stream_.message();
      fail_locked(why);
      throw BadRequest(why);
    }
    emit_frames();
    ended_ = true;
    event("end", {{"frames", frames_out_}, {"received", stream_.received()}});
  }
  return {{"received", stream_.received()}, {"emitted", stream_.emitted()}, {"ended", ended_}};
}

bool LiveSession::attach() {
  std::lock_guard lock(mu_);
  if (attached_) return false;
  attached_ = true;
  return true;
}

std::string LiveSession::next_events(std::chrono::milliseconds wait, bool& over) {
  std::unique_lock lock(mu_);
  cv_.wait_for(lock, wait, [&] { return !queue_.empty() || last_taken_; });
  std::string out;
  out.swap(queue_);
  if (ended_ || closed_) last_taken_ = true;
  over = last_taken_;
  return out;
}

void LiveSession::close(const std::string& why) {
  std::lock_guard lock(mu_);
  fail_locked(why);
}

bool LiveSession::over() const {
  std::lock_guard lock(mu_);
  return ended_ || closed_;
}

Clock::duration LiveSession::idle() const {
  std::lock_guard lock(mu_);
  return Clock::now() - last_input_;
}

// ---- the registry
// --------------------------------------------------------------------------------

LiveStreams::LiveStreams(LiveLimits limits) : limits_(limits) {
  reaper_ = std::thread([this] { reap(); });
}

LiveStreams::~LiveStreams() {
  close_all("closed: the studio stopped");
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  reaper_.join();
}

void LiveStreams::forget_locked(std::string id, const std::string& why) {
  const auto it = open_.find(id);
  if (it == open_.end()) return;
  it->second->close(why);
  open_.erase(it);
  gone_.emplace_back(std::move(id), why);
  if (gone_.size() > 64) gone_.pop_front();
}

std::shared_ptr<LiveSession> LiveStreams::create(const std::string& workspace,
                                                 std::shared_ptr<const Original> original,
                                                 const LiveRequest& request) {
  std::lock_guard lock(mu_);
  const std::string id = std::to_string(next_id_);
  for (auto it = open_.begin(); it != open_.end();) {
    const auto next = std::next(it);
    if (it->second->workspace() == workspace)
      forget_locked(it->first, "closed: replaced by live stream " + id + " of the same page");
    it = next;
  }
  if (open_.size() >= limits_.max_streams) {
    throw LiveBusy(std::to_string(open_.size()) +
                   " live streams are open, the studio's limit: one closes when its pen lifts, "
                   "its page goes or it gets no samples for " +
                   num(std::chrono::duration<double>(limits_.idle).count()) + " s");
  }
  auto s = std::make_shared<LiveSession>(id, workspace, std::move(original), request);
  ++next_id_;
  open_[id] = s;
  return s;
}

std::shared_ptr<LiveSession> LiveStreams::find(const std::string& id,
                                               const std::string& workspace) {
  std::lock_guard lock(mu_);
  const auto it = open_.find(id);
  if (it != open_.end() && it->second->workspace() == workspace) return it->second;
  for (const auto& [gid, why] : gone_) {
    if (gid == id) throw LiveGone("live stream " + id + " is gone (" + why + ")");
  }
  throw LiveGone("no live stream " + id + " in this workspace");
}

void LiveStreams::close(const std::string& id, const std::string& why) {
  std::lock_guard lock(mu_);
  forget_locked(id, why);
}

void LiveStreams::close_all(const std::string& why) {
  std::lock_guard lock(mu_);
  while (!open_.empty()) forget_locked(open_.begin()->first, why);
}

size_t LiveStreams::count() const {
  std::lock_guard lock(mu_);
  return open_.size();
}

// Every 100 ms: streams idle past the limit are closed ("no samples for 10 s"), and ended ones
// forgotten once idle too (their events had that long to go out).
void LiveStreams::reap() {
  std::unique_lock lock(mu_);
  while (!stop_) {
    cv_.wait_for(lock, std::chrono::milliseconds(100));
    for (auto it = open_.begin(); it != open_.end();) {
      const auto next = std::next(it);
      if (it->second->idle() > limits_.idle) {
        forget_locked(it->first,
                      it->second->over()
                          ? "ended"
                          : "closed: no samples for " +
                                num(std::chrono::duration<double>(limits_.idle).count()) + " s");
      }
      it = next;
    }
  }
}

}  // namespace mamm::studio
