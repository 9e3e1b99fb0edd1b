// The studio's live mode (docs/studio.md, "Live stream"): the pen's samples arrive while the user
// draws and each output frame goes back as soon as align::Stream makes it final. HTTP-free: the
// server (server.cpp) feeds a LiveSession from POST /api/live/{id}/samples and writes its events
// as server-sent events on GET /api/live/{id}/events.
//
// Bounds: one stream per workspace (a new one closes the old), at most LiveLimits::max_streams in
// the whole studio, a stream with no input for LiveLimits::idle closed by a reaper thread, at most
// kMaxRequestControlFrames control frames (10 minutes) per stream.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>

#include "mamm/align/stream.hpp"
#include "mamm/control/sketch_stream.hpp"
#include "mamm/pipeline/stream_motion.hpp"
#include "studio_core.hpp"

namespace mamm::studio {

struct LiveLimits {
  size_t max_streams = 4;                 ///< open at once, all workspaces together (4)
  std::chrono::milliseconds idle{10000};  ///< no samples for longer: closed (10 s)
};

/// The stream a request named is gone (closed, ended, replaced) or was never made: answered 404
/// with what() saying which.
class LiveGone : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Every live stream slot is taken: answered 503.
class LiveBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The settings a page asks for in POST /api/live: {"latency": S, "alpha", "lambda", "epsilon",
/// "foot_lock", "speed_limit", "keyframes": {"soft": [...], "hard": [...], "negative": [...]}}
/// (all optional). The keyframes are the page's, in the fields POST /api/align takes
/// (docs/studio.md); a key's "time" counts seconds of the stream's control (frame k is the pen at
/// t0 + k / kFps), its "frame" the original's working frame, a soft key's "point" a canvas point
/// as the pen's samples give them (the stream does not centre or scale the drawing); negative
/// ranges mask those original frames in every step. Throws BadRequest naming the field.
struct LiveRequest {
  double latency = 0.5;  ///< lookahead in seconds (0.1 to 2), rounded to frames at kFps
  align::AlignOptions align;
  align::Constraints constraints;
  bool foot_lock = true;     ///< planted feet held still, frame by frame (as `mamm stream`)
  double speed_limit = 1.2;  ///< RunOptions::speed_limit (0 = off)
};
LiveRequest parse_live_request(const nlohmann::json& body, const Original& original);

/// One live stream: sketch samples in, final output frames out as server-sent events.
class LiveSession {
 public:
  LiveSession(std::string id, std::string workspace, std::shared_ptr<const Original> original,
              const LiveRequest& request);

  const std::string& id() const { return id_; }
  const std::string& workspace() const { return workspace_; }
  int lookahead() const { return lookahead_; }  ///< frames at kFps
  /// True when its frames' planted feet are held still (asked, and the original's legs found).
  bool foot_lock() const { return shaped_.locking(); }

  /// Appends sketch points `points` (a JSON array of [x, y, t], t in seconds on any clock, not
  /// going back; the pen's position at t0 + k / kFps, linear between points, is control frame
  /// k) and, with `end`, finishes the stream. The whole batch is checked before any point is
  /// used: a bad point throws BadRequest naming it ("points[3]: ...") and the stream goes on as
  /// if the batch had not come. Returns {"received": control frames, "emitted": final frames}.
  /// Throws LiveGone when the stream is closed; an alignment failure closes it and throws
  /// BadRequest with the library's message.
  nlohmann::json push(const nlohmann::json& points, bool end);

  /// Claims the event channel (one per stream); false when it is already claimed.
  bool attach();
  /// Waits up to `wait` for events and returns their server-sent-event text (empty: none came).
  /// `over` becomes true once the stream ended or closed and its last event is in the text.
  std::string next_events(std::chrono::milliseconds wait, bool& over);
  /// Ends the stream with an "error" event carrying `why` (nothing when it is already over).
  void close(const std::string& why);

  bool over() const;  ///< ended or closed
  /// Time since the last samples came (or since it was made).
  std::chrono::steady_clock::duration idle() const;

 private:
  void event(const std::string& name, const nlohmann::json& data);  // mu_ held
  void emit_frames();                                               // mu_ held
  void fail_locked(const std::string& why);

  const std::string id_, workspace_;
  const std::shared_ptr<const Original> original_;
  const int lookahead_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  align::Stream stream_;
  pipeline::StreamMotion shaped_;  // decoded, speed-limited, feet locked as `mamm stream`'s lines
  std::string queue_;              // event text not yet taken by next_events
  bool attached_ = false, ended_ = false, closed_ = false, last_taken_ = false;
  std::chrono::steady_clock::time_point last_input_;
  // the sketch resampler: the last point, the first point's time, the next frame to make
  control::SketchStream pen_{kFps};  // the pen's samples, resampled at the working rate
  int frames_out_ = 0;
};

/// The studio's live streams: created per workspace, found by id, closed when idle.
class LiveStreams {
 public:
  explicit LiveStreams(LiveLimits limits);
  ~LiveStreams();  ///< closes every stream and joins the reaper
  LiveStreams(const LiveStreams&) = delete;
  LiveStreams& operator=(const LiveStreams&) = delete;

  /// A new stream for `workspace` (its previous one is closed: "replaced by stream N"). Throws
  /// LiveBusy when max_streams others are open.
  std::shared_ptr<LiveSession> create(const std::string& workspace,
                                      std::shared_ptr<const Original> original,
                                      const LiveRequest& request);
  /// The open stream `id` of `workspace`; throws LiveGone saying why it is not there.
  std::shared_ptr<LiveSession> find(const std::string& id, const std::string& workspace);
  /// Closes stream `id` with `why` and forgets it (the reason is remembered for find).
  void close(const std::string& id, const std::string& why);
  /// Closes every stream (the studio is stopping).
  void close_all(const std::string& why);
  size_t count() const;
  const LiveLimits& limits() const { return limits_; }

 private:
  void reap();
  /// Closes and drops stream `id` (mu_ held). `id` by value: callers pass keys of open_, whose
  /// node this erases (a reference would dangle; AddressSanitizer caught it in reap()).
  void forget_locked(std::string id, const std::string& why);

  const LiveLimits limits_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  unsigned long long next_id_ = 1;
  std::map<std::string, std::shared_ptr<LiveSession>> open_;
  std::deque<std::pair<std::string, std::string>> gone_;  // id, why; the latest 64
  std::thread reaper_;
};

}  // namespace mamm::studio
