// mamm.Stream: the streaming aligner (mamm::align::Stream, docs/streaming.md) with push/pull.
// Thin: the original is prepared as mamm.align and `mamm stream` prepare it
// (pipeline::prepare_original), the output is decoded chunk by chunk as `mamm stream` decodes its
// lines (pipeline::StreamMotion).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <deque>
#include <mamm/align/stream.hpp>
#include <mamm/io/error.hpp>
#include <mamm/io/read_bvh.hpp>
#include <mamm/pipeline/prepared_original.hpp>
#include <mamm/pipeline/run_options.hpp>
#include <mamm/pipeline/stream_motion.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "py_util.hpp"

namespace py = pybind11;

namespace {

namespace al = mamm::align;
namespace io = mamm::io;
namespace mo = mamm::motion;
namespace pl = mamm::pipeline;
using namespace mamm::python;

class PyStream {
 public:
  PyStream(const py::object& motion, double latency, int hop, double window, double fps,
           bool foot_lock, double speed_limit, const py::object& keyframes) {
    check_fps(fps, "fps");
    if (!(speed_limit >= 0.0 && speed_limit <= 10.0))
      throw py::value_error("speed_limit must be from 0 to 10 (got " + std::to_string(speed_limit) +
                            ")");
    pl::RunOptions opt;
    opt.fps = fps;
    std::optional<std::string> path;
    mo::Motion source;
    if (py::isinstance<mo::Motion>(motion)) {
      source = motion.cast<const mo::Motion&>();
    } else if ((path = as_path(motion))) {
      std::vector<std::string> warnings;
      source = io::read_bvh(*path, {}, &warnings);
      warn_all(warnings);
    } else {
      throw py::type_error("motion must be a mamm.Motion or the path of a BVH file");
    }
    try {
      original_ = pl::prepare_original(source, opt, path.value_or("motion"));
    } catch (const io::IoError& e) {
      if (path) throw;
      throw py::value_error(e.what());
    }
    if (!(latency > 0.0)) throw py::value_error("latency must be > 0 seconds");
    al::StreamOptions so;
    so.lookahead = al::StreamOptions::frames_for(latency, fps);
    so.hop = hop > 0 ? hop : std::min(so.hop, so.lookahead);
    so.window = std::max(al::StreamOptions::frames_for(window > 0 ? window : 4.0, fps),
                         window > 0 ? 0 : 2 * so.lookahead + 2 * opt.align.patch);
    fps_ = fps;
    // Keyframes count the stream's control frames from its first (no stretching, no
    // normalisation of a "control" value: it is a raw control sample).
    const al::Constraints cons = keyframes_argument(keyframes, original_.keyframe_timing(fps));
    stream_ = std::make_unique<al::Stream>(original_.X, opt.align, so, cons);
    if (!stream_->ok()) throw py::value_error(stream_->message());
    // The frames as `mamm stream` writes its lines: speed-limited, and with foot_lock the
    // original's contacts carried with the plan and each decoded chunk locked causally.
    shaped_ = std::make_unique<pl::StreamMotion>(original_, speed_limit, foot_lock);
    if (shaped_->locking()) {
      contact_columns_ = shaped_->contacts().cols();
      stream_->carry(shaped_->contacts());
    }
    lookahead_ = so.lookahead;
    hop_ = so.hop;
    window_ = so.window;
  }

  void push(const py::object& frames) {
    const Eigen::MatrixXd y = frames_matrix(frames, "frames");
    al::AlignStatus s;
    {
      py::gil_scoped_release release;
      s = stream_->push(y);
    }
    check(s);
  }

  void finish() {
    al::AlignStatus s;
    {
      py::gil_scoped_release release;
      s = stream_->finish();
    }
    check(s);
  }

  Eigen::MatrixXd pull() {
    Eigen::MatrixXd out = stream_->pull();
    const Eigen::MatrixXd carried = stream_->pull_carried();
    if (shaped_->locking()) {
      for (Eigen::Index i = 0; i < carried.rows(); ++i)
        votes_.emplace_back(carried.row(i).head(contact_columns_));
    }
    if (user_columns_ > 0) {
      pulled_ = carried.rightCols(user_columns_);
    } else {
      pulled_.resize(out.rows(), 0);
    }
    return out;
  }

  void carry(const py::object& values) {
    if (stream_->received() > 0) throw py::value_error("carry() must come before the first push()");
    Eigen::MatrixXd v = frames_matrix(values, "values");
    if (v.rows() != original_.frames()) {
      throw py::value_error("values need one row per frame of the prepared original (" +
                            std::to_string(original_.frames()) + "), got " +
                            std::to_string(v.rows()));
    }
    if (!v.allFinite()) throw py::value_error("values contain NaN or infinity");
    user_columns_ = v.cols();
    if (shaped_->locking()) {
      Eigen::MatrixXd both(v.rows(), contact_columns_ + v.cols());
      both << shaped_->contacts(), v;
      v = std::move(both);
    }
    stream_->carry(v);
    if (!stream_->ok()) throw py::value_error(stream_->message());
  }

  Eigen::MatrixXd pull_carried() {
    Eigen::MatrixXd out = std::move(pulled_);
    pulled_.resize(0, user_columns_);
    return out;
  }

  mo::Motion decode(const py::object& frames) {
    const Eigen::MatrixXd f = frames_matrix(frames, "frames");
    if (f.cols() != stream_->channels()) {
      throw py::value_error("frames need " + std::to_string(stream_->channels()) +
                            " feature columns (got " + std::to_string(f.cols()) + ")");
    }
    if (!shaped_->locking()) return shaped_->next(f, Eigen::MatrixXd());
    // The lock needs each frame's contact vote: the frames must be the pulled ones, in order.
    if (static_cast<size_t>(f.rows()) > votes_.size()) {
      throw py::value_error(
          "with foot_lock, decode() takes the frames pull() returned, in order (" +
          std::to_string(votes_.size()) + " pulled frames not decoded yet, got " +
          std::to_string(f.rows()) + ")");
    }
    Eigen::MatrixXd v(f.rows(), contact_columns_);
    for (Eigen::Index i = 0; i < f.rows(); ++i) {
      v.row(i) = votes_.front();
      votes_.pop_front();
    }
    return shaped_->next(f, v);
  }

  int received() const { return stream_->received(); }
  int emitted() const { return stream_->emitted(); }
  int lookahead() const { return lookahead_; }
  int hop() const { return hop_; }
  int window() const { return window_; }
  double fps() const { return fps_; }
  Eigen::MatrixXd original_features() const { return original_.X; }
  Eigen::MatrixXd original_contacts() const { return original_.contacts; }
  bool foot_lock() const { return shaped_->locking(); }

 private:
  void check(al::AlignStatus s) const {
    if (s == al::AlignStatus::Success) return;
    if (s == al::AlignStatus::NumericalIssue) raise_as(g_numerical, stream_->message());
    throw py::value_error(stream_->message());
  }

  pl::PreparedOriginal original_;
  std::unique_ptr<al::Stream> stream_;
  std::unique_ptr<pl::StreamMotion> shaped_;
  Eigen::Index contact_columns_ = 0, user_columns_ = 0;
  std::deque<Eigen::RowVectorXd> votes_;  // contact votes of pulled frames not yet decoded
  Eigen::MatrixXd pulled_;                // the user's carried values of the last pull()
  int lookahead_ = 0, hop_ = 0, window_ = 0;
  double fps_ = 30.0;
};

}  // namespace

void bind_stream(py::module_& m) {
  py::class_<PyStream>(
      m, "Stream",
      R"doc(Streaming alignment: control frames pushed as they arrive, final output frames pulled.

Stream(motion, *, latency=0.5, hop=0, window=0, fps=30.0, foot_lock=False, speed_limit=0.0,
       keyframes=None)
motion: a mamm.Motion or the path of a BVH file, prepared as mamm.align prepares it (resampled to
  fps, leading outlier frames trimmed).
latency: the lookahead in seconds: a frame is final, and returned by pull(), at the latest once
  the control frame latency seconds after it has been pushed.
hop: solve every hop control frames (0: 5, or the lookahead when shorter); window: seconds of
  control each solve covers (0: 4 s, at least 2 lookaheads + 2 patches).
foot_lock: decode() holds planted feet still as `mamm stream` does on the lines it writes (a
  causal lock, frame by frame: motion::FootLockStream); decode() then takes the frames pull()
  returned, in order. False when the original has no legs found.
speed_limit: decode() lets no frame's joints move faster than speed_limit times the original's
  fastest frame, frame by frame as `mamm stream --speed-limit` (1.2 there) and mamm.align do;
  0 to 10, 0 (the default, as blended, like foot_lock=False) turns it off.
keyframes: the path of a keyframes file or a dict of the same form, as mamm.align's (soft, hard
  and negative); output frames and times count the stream's control from its first frame, a
  "control" value is a raw control sample. A soft key given by an output frame acts once its
  control has arrived, and keeps acting after the window has passed it.
Steps happen at fixed frame counts, so any chunking of the same frames gives the same output.
See docs/streaming.md.)doc")
      .def(py::init<const py::object&, double, int, double, double, bool, double,
                    const py::object&>(),
           py::arg("motion"), py::kw_only(), py::arg("latency") = 0.5, py::arg("hop") = 0,
           py::arg("window") = 0.0, py::arg("fps") = 30.0, py::arg("foot_lock") = false,
           py::arg("speed_limit") = 0.0, py::arg("keyframes") = py::none())
      .def("push", &PyStream::push, py::arg("frames"),
           "Appends control frames: (F,) or (F, dims) at fps (the first push sets dims). Raises "
           "ValueError (the library's message) on a bad frame or after finish(); the stream "
           "then stays failed.")
      .def("finish", &PyStream::finish,
           "Ends the stream: every remaining frame becomes final (ValueError when fewer than "
           "patch + 1 frames arrived).")
      .def("pull", &PyStream::pull,
           "The output frames that became final since the last pull: (k, C) features, never "
           "changed later.")
      .def("decode", &PyStream::decode, py::arg("frames"),
           "Decodes the next pulled frames on the original's skeleton (a mamm.Motion of k "
           "frames), continuing heading and position from the frames decoded before; with "
           "foot_lock, their planted feet held still (ValueError for more frames than pulled "
           "and not yet decoded).")
      .def("carry", &PyStream::carry, py::arg("values"),
           "Values per frame of the prepared original, (F_x,) or (F_x, K) (e.g. its contacts: "
           "original_contacts), blended into every output frame with the same plan as its "
           "features. Before the first push(); ValueError on another row count or a non-finite "
           "value.")
      .def("pull_carried", &PyStream::pull_carried,
           "The carried values of the frames the last pull() returned: (k, K); (k, 0) when "
           "nothing is carried.")
      .def_property_readonly("received", &PyStream::received, "control frames pushed")
      .def_property_readonly("emitted", &PyStream::emitted, "frames final so far")
      .def_property_readonly("lookahead", &PyStream::lookahead, "the lookahead in frames")
      .def_property_readonly("hop", &PyStream::hop, "frames between solves")
      .def_property_readonly("window", &PyStream::window, "control frames per solve")
      .def_property_readonly("fps", &PyStream::fps, "the working rate")
      .def_property_readonly("original_features", &PyStream::original_features,
                             "(F_x, C) features of the prepared original")
      .def_property_readonly("original_contacts", &PyStream::original_contacts,
                             "(F_x, J) contact weights of the prepared original (1: planted), one "
                             "column per contact joint; (F_x, 0) without legs")
      .def_property_readonly("foot_lock", &PyStream::foot_lock, "whether decode() locks the feet");
}
