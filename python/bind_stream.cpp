// mamm.Stream: the streaming aligner (mamm::align::Stream, docs/streaming.md) with push/pull.
// Thin: the original is prepared as mamm.align and `mamm stream` prepare it
// (pipeline::prepare_original), the output is decoded chunk by chunk (motion::StreamDecoder).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <mamm/align/stream.hpp>
#include <mamm/io/error.hpp>
#include <mamm/io/read_bvh.hpp>
#include <mamm/motion/stream_decode.hpp>
#include <mamm/pipeline/prepared_original.hpp>
#include <mamm/pipeline/run_options.hpp>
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
  PyStream(const py::object& motion, double latency, int hop, double window, double fps) {
    check_fps(fps, "fps");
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
    stream_ = std::make_unique<al::Stream>(original_.X, opt.align, so);
    if (!stream_->ok()) throw py::value_error(stream_->message());
    decoder_ = std::make_unique<mo::StreamDecoder>(original_.layout, original_.motion);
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

  Eigen::MatrixXd pull() { return stream_->pull(); }

  mo::Motion decode(const py::object& frames) {
    const Eigen::MatrixXd f = frames_matrix(frames, "frames");
    if (f.cols() != stream_->channels()) {
      throw py::value_error("frames need " + std::to_string(stream_->channels()) +
                            " feature columns (got " + std::to_string(f.cols()) + ")");
    }
    return decoder_->decode(f);
  }

  int received() const { return stream_->received(); }
  int emitted() const { return stream_->emitted(); }
  int lookahead() const { return lookahead_; }
  int hop() const { return hop_; }
  int window() const { return window_; }
  double fps() const { return fps_; }
  Eigen::MatrixXd original_features() const { return original_.X; }

 private:
  void check(al::AlignStatus s) const {
    if (s == al::AlignStatus::Success) return;
    if (s == al::AlignStatus::NumericalIssue) raise_as(g_numerical, stream_->message());
    throw py::value_error(stream_->message());
  }

  pl::PreparedOriginal original_;
  std::unique_ptr<al::Stream> stream_;
  std::unique_ptr<mo::StreamDecoder> decoder_;
  int lookahead_ = 0, hop_ = 0, window_ = 0;
  double fps_ = 30.0;
};

}  // namespace

void bind_stream(py::module_& m) {
  py::class_<PyStream>(
      m, "Stream",
      R"doc(Streaming alignment: control frames pushed as they arrive, final output frames pulled.

Stream(motion, *, latency=0.5, hop=0, window=0, fps=30.0)
motion: a mamm.Motion or the path of a BVH file, prepared as mamm.align prepares it (resampled to
  fps, leading outlier frames trimmed).
latency: the lookahead in seconds: a frame is final, and returned by pull(), at the latest once
  the control frame latency seconds after it has been pushed.
hop: solve every hop control frames (0: 5, or the lookahead when shorter); window: seconds of
  control each solve covers (0: 4 s, at least 2 lookaheads + 2 patches).
Steps happen at fixed frame counts, so any chunking of the same frames gives the same output.
See docs/streaming.md.)doc")
      .def(py::init<const py::object&, double, int, double, double>(), py::arg("motion"),
           py::kw_only(), py::arg("latency") = 0.5, py::arg("hop") = 0, py::arg("window") = 0.0,
           py::arg("fps") = 30.0)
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
           "frames), continuing heading and position from the frames decoded before.")
      .def_property_readonly("received", &PyStream::received, "control frames pushed")
      .def_property_readonly("emitted", &PyStream::emitted, "frames final so far")
      .def_property_readonly("lookahead", &PyStream::lookahead, "the lookahead in frames")
      .def_property_readonly("hop", &PyStream::hop, "frames between solves")
      .def_property_readonly("window", &PyStream::window, "control frames per solve")
      .def_property_readonly("fps", &PyStream::fps, "the working rate")
      .def_property_readonly("original_features", &PyStream::original_features,
                             "(F_x, C) features of the prepared original");
}
