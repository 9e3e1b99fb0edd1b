// The pipeline in Python: mamm.Motion, BVH reading and writing, control loading, mamm.align and the
// quality figures. Thin: numpy <-> Eigen and the same chain as `mamm align`
// (apps/mamm/cmd_align.cpp); no algorithm lives here.
#include "py_terms.hpp"
#include <Python.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <exception>
#include <mamm/align/align.hpp>
#include <mamm/align/metrics.hpp>
#include <mamm/control/keyframes.hpp>
#include <mamm/control/load.hpp>
#include <mamm/control/sequence.hpp>
#include <mamm/io/error.hpp>
#include <mamm/io/read_bvh.hpp>
#include <mamm/io/write_bvh.hpp>
#include <mamm/motion/features.hpp>
#include <mamm/motion/forward_kinematics.hpp>
#include <mamm/motion/motion.hpp>
#include <mamm/motion/resample.hpp>
#include <mamm/motion/trim.hpp>
#include <mamm/patch/patches.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace py = pybind11;

namespace {

namespace al = mamm::align;
namespace ctl = mamm::control;
namespace io = mamm::io;
namespace mo = mamm::motion;

// The module's exception types (owned by the module; these handles are never released).
PyObject* g_io_error = nullptr;
PyObject* g_cancelled = nullptr;
PyObject* g_numerical = nullptr;

[[noreturn]] void raise_as(PyObject* type, const std::string& message) {
  PyErr_SetString(type, message.c_str());
  throw py::error_already_set();
}

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// A numpy copy the caller cannot mistake for a view: writing to it raises.
py::array frozen(py::array a) {
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

// A path from str or os.PathLike; nullopt for anything else.
std::optional<std::string> as_path(const py::handle& h) {
  if (py::isinstance<py::str>(h)) return h.cast<std::string>();
  if (py::hasattr(h, "__fspath__")) {
    const py::object p = py::module_::import("os").attr("fspath")(h);
    if (!py::isinstance<py::str>(p))
      throw py::type_error("bytes paths are not supported; pass a str");
    return p.cast<std::string>();
  }
  return std::nullopt;
}

// frames by channels from a 1-D (one channel) or 2-D array-like.
Eigen::MatrixXd frames_matrix(const py::handle& h, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  if (!a) throw py::type_error(std::string(what) + " must be an array of numbers");
  if (a.ndim() == 1) return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
  if (a.ndim() != 2) {
    throw py::value_error(std::string(what) + " must be 1-D (frames) or 2-D (frames, dims); got " +
                          std::to_string(a.ndim()) + " dimensions");
  }
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  return Eigen::Map<const RowMajor>(a.data(), a.shape(0), a.shape(1));
}

void check_fps(double fps, const char* what) {
  if (!(fps > 0.0) || !std::isfinite(fps))
    throw py::value_error(std::string(what) + " must be > 0 (got " + num(fps) + ")");
}

using mamm::python::terms_dict;

py::dict quality_dict(const al::Quality& q) {
  py::dict d;
  d["structure"] = q.structure;
  d["spread"] = q.spread;
  d["fidelity"] = q.fidelity;
  d["static"] = q.static_frames;
  d["jitter"] = q.jitter;
  return d;
}

al::Normalization parse_normalize(const std::string& s) {
  if (s == al::to_string(al::Normalization::Max)) return al::Normalization::Max;
  if (s == al::to_string(al::Normalization::Mean)) return al::Normalization::Mean;
  throw py::value_error("normalize must be 'max' or 'mean' (got '" + s + "')");
}

// --- Motion ----------------------------------------------------------------------------------

py::array rotations_array(const mo::Motion& m) {
  py::array_t<double> a(
      {static_cast<py::ssize_t>(m.frames()), static_cast<py::ssize_t>(m.joints()), py::ssize_t{4}});
  auto r = a.mutable_unchecked<3>();
  for (int f = 0; f < m.frames(); ++f) {
    for (int j = 0; j < m.joints(); ++j) {
      const Eigen::Quaterniond& q = m.rotation(f, j);
      r(f, j, 0) = q.w();
      r(f, j, 1) = q.x();
      r(f, j, 2) = q.y();
      r(f, j, 3) = q.z();
    }
  }
  return frozen(a);
}

py::array positions_array(const mo::Motion& m) {
  const Eigen::MatrixXd P = mo::forward_kinematics(m);
  py::array_t<double> a(
      {static_cast<py::ssize_t>(m.frames()), static_cast<py::ssize_t>(m.joints()), py::ssize_t{3}});
  auto r = a.mutable_unchecked<3>();
  for (int f = 0; f < m.frames(); ++f) {
    for (int j = 0; j < m.joints(); ++j) {
      for (int c = 0; c < 3; ++c) r(f, j, c) = P(f, 3 * j + c);
    }
  }
  return a;
}

// Frames [start, stop) of a motion.
mo::Motion frame_range(const mo::Motion& m, int start, int stop) {
  mo::Motion out = mo::drop_leading(m, start);
  const int n = stop - start;
  out.translations.conservativeResize(n, Eigen::NoChange);
  out.rotations.resize(static_cast<size_t>(n) * static_cast<size_t>(m.joints()));
  return out;
}

std::string motion_repr(const mo::Motion& m) {
  return "<mamm.Motion: " + std::to_string(m.frames()) + " frames at " + num(m.fps) + " fps (" +
         num(m.duration()) + " s), " + std::to_string(m.joints()) + " joints, root '" +
         (m.joints() > 0 ? m.skeleton.joints[0].name : std::string()) + "'>";
}

void bind_motion(py::module_& m) {
  py::class_<mo::Motion>(m, "Motion", R"doc(A sampled skeletal animation (mamm::motion::Motion).

Made by mamm.read_bvh / mamm.parse_bvh, Motion.resample, slicing (motion[a:b]) and mamm.align.
Lengths are in the BVH file's unit, angles in degrees in the file, quaternions here. Array
properties are read-only copies.)doc")
      .def_property_readonly(
          "fps", [](const mo::Motion& x) { return x.fps; }, "Frames per second (1 / Frame Time).")
      .def_property_readonly("frames", &mo::Motion::frames, "Number of frames F.")
      .def_property_readonly("joints", &mo::Motion::joints,
                             "Number of joints J (End Sites not counted).")
      .def_property_readonly("duration", &mo::Motion::duration, "(F - 1) / fps, in seconds.")
      .def("__len__", &mo::Motion::frames)
      .def_property_readonly(
          "joint_names",
          [](const mo::Motion& x) {
            std::vector<std::string> names;
            for (const mo::Joint& j : x.skeleton.joints) names.push_back(j.name);
            return names;
          },
          "J joint names in file order (depth first; joint 0 is the root).")
      .def_property_readonly(
          "parents",
          [](const mo::Motion& x) {
            std::vector<int> p;
            for (const mo::Joint& j : x.skeleton.joints) p.push_back(j.parent);
            return p;
          },
          "J parent indices (-1 for the root); a parent precedes its children.")
      .def_property_readonly(
          "channels",
          [](const mo::Motion& x) {
            std::vector<std::vector<std::string>> c;
            for (const mo::Joint& j : x.skeleton.joints) {
              std::vector<std::string> names;
              for (const mo::Channel ch : j.channels) names.emplace_back(mo::channel_name(ch));
              c.push_back(std::move(names));
            }
            return c;
          },
          "Per joint, its BVH CHANNELS in file order ('Xposition', ..., 'Zrotation').")
      .def_property_readonly(
          "offsets",
          [](const mo::Motion& x) {
            Eigen::MatrixXd o(x.joints(), 3);
            for (int j = 0; j < x.joints(); ++j)
              o.row(j) = x.skeleton.joints[static_cast<size_t>(j)].offset.transpose();
            return frozen(py::cast(o));
          },
          "(J, 3) OFFSETs in the parent's frame (file units).")
      .def_property_readonly(
          "rest_extent", [](const mo::Motion& x) { return x.skeleton.rest_extent(); },
          "Largest axis-aligned size of the rest pose, End Sites included (file units): the "
          "'skeleton height' that position tolerances are relative to.")
      .def_property_readonly(
          "translations", [](const mo::Motion& x) { return frozen(py::cast(x.translations)); },
          "(F, 3J) local joint translations (file units): joint j in columns 3j..3j+2. The root's "
          "is "
          "its world position; other joints hold their OFFSET unless the BVH gives them position "
          "channels.")
      .def_property_readonly(
          "rotations", &rotations_array,
          "(F, J, 4) local rotations as unit quaternions (w, x, y, z); the root's is global.")
      .def("positions", &positions_array,
           "(F, J, 3) global joint positions by forward kinematics (file units).")
      .def(
          "resample",
          [](const mo::Motion& x, double fps) {
            check_fps(fps, "fps");
            return mo::resample(x, fps);
          },
          py::arg("fps"),
          "The motion at `fps` frames per second over the same duration: floor(duration * fps) + 1 "
          "frames; rotations slerped, translations linear.")
      .def(
          "features", [](const mo::Motion& x) { return mo::encode(x, mo::feature_layout(x)); },
          "(F, 3 + 9R) frame features X of ALGORITHM.md section 1, R = joints with rotation "
          "channels: "
          "[scaled root velocity (3), each joint's local rotation matrix row-major (9) ...].")
      .def(
          "decode",
          [](const mo::Motion& x, const Eigen::MatrixXd& features) {
            const mo::FeatureLayout layout = mo::feature_layout(x);
            if (features.cols() != layout.channels()) {
              throw py::value_error("features must have " + std::to_string(layout.channels()) +
                                    " columns for this skeleton (got " +
                                    std::to_string(features.cols()) + ")");
            }
            return mo::decode(features, layout, x);
          },
          py::arg("features"),
          "Inverse of features() on this skeleton and fps: (F', 3 + 9R) features -> a Motion of F' "
          "frames starting at this motion's first root position (3x3 blocks projected to "
          "rotations).")
      .def(
          "__getitem__",
          [](const mo::Motion& x, const py::slice& s) {
            py::ssize_t start = 0, stop = 0, step = 0, n = 0;
            if (!s.compute(x.frames(), &start, &stop, &step, &n)) throw py::error_already_set();
            if (step != 1)
              throw py::value_error("a motion slice takes consecutive frames (step 1)");
            if (n < 1) throw py::value_error("a motion slice must keep at least one frame");
            return frame_range(x, static_cast<int>(start), static_cast<int>(stop));
          },
          py::arg("frames"),
          "motion[a:b]: frames a..b-1 as a new Motion (step 1, at least one frame).")
      .def("__repr__", &motion_repr);
}

// --- Controls --------------------------------------------------------------------------------

// The control at the working rate `fps`: from a path (kind inferred from the extension unless
// `type` is given; `control_fps` is the rate of files that state none), from a mamm.Motion
// (encoded with its own layout at its own rate) or from an array at `control_fps` (default fps).
ctl::Sequence control_sequence(const py::handle& control, const std::optional<std::string>& type,
                               double fps, std::optional<double> control_fps) {
  check_fps(fps, "fps");
  if (control_fps) check_fps(*control_fps, "control_fps");
  ctl::Sequence y;
  if (py::isinstance<mo::Motion>(control)) {
    if (control_fps)
      throw py::value_error(
          "control_fps does not apply to a motion control (a Motion has its own rate)");
    const mo::Motion& c = control.cast<const mo::Motion&>();
    y.kind = "motion";
    y.fps = c.fps;
    y.values = mo::encode(c, mo::feature_layout(c));
  } else if (const std::optional<std::string> path = as_path(control)) {
    const ctl::Kind kind = type ? ctl::parse_kind(*type) : ctl::infer_kind(*path);
    if (control_fps && kind == ctl::Kind::Motion) {
      throw py::value_error(
          "control_fps does not apply to a motion control (a BVH states its own rate)");
    }
    y = ctl::load(*path, kind, control_fps.value_or(fps));
  } else {
    y.values = frames_matrix(control, "control");
    y.fps = control_fps.value_or(fps);
    if (type) {
      ctl::parse_kind(*type);  // throws ValueError naming the accepted kinds
      y.kind = *type;
    } else {
      y.kind = y.dims() == 1 ? "wave" : "matrix";
    }
  }
  return y.fps == fps ? y : ctl::resample(y, fps);
}

void bind_control(py::module_& m) {
  m.def(
      "load_control",
      [](const py::object& path, const std::optional<std::string>& type, double fps,
         std::optional<double> control_fps) {
        const std::optional<std::string> p = as_path(path);
        if (!p) throw py::type_error("load_control takes a path (str or os.PathLike)");
        const ctl::Sequence y = control_sequence(path, type, fps, control_fps);
        return py::make_tuple(y.values, y.fps, y.kind, y.labels);
      },
      py::arg("path"), py::arg("type") = py::none(), py::arg("fps") = 30.0,
      py::arg("control_fps") = py::none(),
      R"doc(Loads a control file and resamples it to `fps` (as `mamm align --control` does).

type: 'wave', 'labels', 'matrix' or 'motion'; None infers it from the extension (.bvh motion,
.txt/.labels labels, .json wave, .csv wave for one value per row else matrix).
control_fps: the rate of a file that states none (CSV, labels); default `fps`.
Returns (values, fps, kind, labels): values is (frames, dims) at `fps`; labels names the one-hot
dimensions of a labels control (empty otherwise). Raises mamm.IoError ("FILE:LINE: what was wrong").)doc");
}

// --- align -----------------------------------------------------------------------------------

// A motion frame of `original` (its own rate) on the aligner's trimmed frames at `fps`, as the
// keyframes file counts them (control::load_keyframes).
int working_frame(long long frame, const mo::Motion& original, double fps, int trimmed) {
  return static_cast<int>(std::lround(static_cast<double>(frame) / original.fps * fps)) - trimmed;
}

al::Constraints constraints_from(const py::iterable& soft, const py::iterable& hard,
                                 const py::iterable& negative, const mo::Motion& original,
                                 double fps, int trimmed) {
  al::Constraints c;
  for (const py::handle item : soft) {
    if (PySequence_Check(item.ptr()) == 0 || py::isinstance<py::str>(item)) {
      throw py::value_error("soft keyframes are (control, frame) or (control, frame, weight)");
    }
    const auto t = py::reinterpret_borrow<py::sequence>(item);
    if (t.size() != 2 && t.size() != 3)
      throw py::value_error("soft keyframes are (control, frame) or (control, frame, weight)");
    al::SoftKeyframe k;
    if (PyIndex_Check(t[0].ptr()) != 0) {
      k.control_frame = t[0].cast<int>();
      if (k.control_frame < 0) throw py::value_error("soft keyframe control frame must be >= 0");
    } else {
      const auto v = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(t[0]);
      if (!v || v.ndim() != 1)
        throw py::value_error(
            "a soft keyframe's control is a control frame (int) or a 1-D control value");
      k.control_value = Eigen::Map<const Eigen::VectorXd>(v.data(), v.shape(0));
    }
    k.frame = working_frame(t[1].cast<long long>(), original, fps, trimmed);
    if (t.size() == 3) k.weight = t[2].cast<double>();
    c.soft.push_back(std::move(k));
  }
  for (const py::handle item : hard) {
    const auto p = item.cast<std::pair<int, long long>>();
    c.hard.push_back({p.first, working_frame(p.second, original, fps, trimmed)});
  }
  for (const py::handle item : negative) {
    const auto p = item.cast<std::pair<long long, long long>>();
    c.negative.push_back({working_frame(p.first, original, fps, trimmed),
                          working_frame(p.second, original, fps, trimmed)});
  }
  return c;
}

void append(al::Constraints& to, const al::Constraints& from) {
  to.soft.insert(to.soft.end(), from.soft.begin(), from.soft.end());
  to.hard.insert(to.hard.end(), from.hard.begin(), from.hard.end());
  to.negative.insert(to.negative.end(), from.negative.begin(), from.negative.end());
}

py::tuple run_align(const py::object& motion, const py::object& control, double fps,
                    const py::object& trim, bool loop, double alpha, double lam, double epsilon,
                    int stages, int rounds, int patch, const std::string& normalize, int iterations,
                    const py::iterable& soft, const py::iterable& hard,
                    const py::iterable& negative, const std::optional<std::string>& keyframes,
                    const std::optional<std::string>& control_type,
                    std::optional<double> control_fps, std::optional<double> seconds,
                    const py::object& progress, const std::string& schedule,
                    const std::string& precision, int threads, int rank_x, int rank_y,
                    int pca_dims) {
  al::AlignOptions opt;
  if (schedule == "fast") {
    opt.schedule = al::Schedule::Fast;
  } else if (schedule == "exact") {
    opt.schedule = al::Schedule::Exact;
  } else {
    throw py::value_error("schedule must be 'fast' or 'exact' (got '" + schedule + "')");
  }
  if (precision == "auto") {
    opt.precision = al::Precision::Auto;
  } else if (precision == "single") {
    opt.precision = al::Precision::Single;
  } else if (precision == "double") {
    opt.precision = al::Precision::Double;
  } else {
    throw py::value_error("precision must be 'auto', 'single' or 'double' (got '" + precision + "')");
  }
  opt.threads = threads;
  opt.rank_x = rank_x;
  opt.rank_y = rank_y;
  opt.pca_dims = pca_dims;
  opt.alpha = alpha;
  opt.lambda = lam;
  opt.epsilon = epsilon;
  opt.stages = stages;
  opt.rounds = rounds;
  opt.patch = patch;
  opt.normalize = parse_normalize(normalize);
  opt.solver_iterations = iterations;
  opt.loop = loop;
  if (const std::string msg = opt.validate(); !msg.empty()) throw py::value_error(msg);
  check_fps(fps, "fps");
  if (seconds && !(*seconds > 0.0 && std::isfinite(*seconds)))
    throw py::value_error("seconds must be > 0 (got " + num(*seconds) + ")");
  if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
    throw py::type_error("progress must be callable or None");

  // The original at the working rate, without a leading T-pose.
  std::optional<std::string> motion_path;
  mo::Motion original;
  if (py::isinstance<mo::Motion>(motion)) {
    original = motion.cast<const mo::Motion&>();
  } else if ((motion_path = as_path(motion))) {
    original = io::read_bvh(*motion_path);
  } else {
    throw py::type_error("motion must be a mamm.Motion or the path of a BVH file");
  }
  mo::Motion m = mo::resample(original, fps);
  int trimmed = 0;
  std::string trim_used;
  if (py::isinstance<py::str>(trim) && trim.cast<std::string>() == "auto") {
    trimmed = mo::leading_outliers(m);
    trim_used = "auto";
  } else if (trim.is_none() ||
             (py::isinstance<py::str>(trim) && trim.cast<std::string>() == "none")) {
    trim_used = "none";
  } else if (PyIndex_Check(trim.ptr()) != 0 && !py::isinstance<py::bool_>(trim)) {
    trimmed = trim.cast<int>();
    if (trimmed < 0)
      throw py::value_error("trim must be 'auto', 'none' or a frame count >= 0 (got " +
                            std::to_string(trimmed) + ")");
    trim_used = std::to_string(trimmed);
  } else {
    throw py::value_error("trim must be 'auto', 'none' or a frame count");
  }
  if (trimmed >= m.frames() - opt.patch) {
    throw py::value_error("the motion is too short: " + std::to_string(m.frames()) + " frames at " +
                          num(fps) + " fps after trimming " + std::to_string(trimmed) +
                          ", need at least " + std::to_string(opt.patch + 1));
  }
  m = mo::drop_leading(m, trimmed);
  const mo::FeatureLayout layout = mo::feature_layout(m);
  const Eigen::MatrixXd X = mo::encode(m, layout);

  ctl::Sequence y = control_sequence(control, control_type, fps, control_fps);
  if (seconds) y = ctl::stretch(y, std::max(1, static_cast<int>(std::lround(*seconds * fps))));

  al::Constraints cons = constraints_from(soft, hard, negative, original, fps, trimmed);
  if (keyframes) append(cons, ctl::load_keyframes(*keyframes, {fps, original.fps, trimmed}));

  // The alignment runs without the GIL; the callback takes it back after every solve, to see
  // Ctrl-C (KeyboardInterrupt stops the alignment) and to call `progress`.
  std::exception_ptr callback_error;
  const al::ProgressCallback callback = [&progress, &callback_error](const al::Progress& p) {
    py::gil_scoped_acquire gil;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (progress.is_none()) return true;
      const py::object r = progress(p);
      return r.is_none() || py::bool_(r);  // None continues; False cancels
    } catch (...) {
      callback_error = std::current_exception();
      return false;
    }
  };
  al::AlignResult r;
  al::Quality q;
  mo::Motion out;
  {
    py::gil_scoped_release release;
    r = al::align(X, y.values, opt, cons, callback);
    if (r.ok()) {
      out = mo::decode(r.output, layout, m);
      q = al::quality(X, r.output, y.values, opt.patch, opt.loop);
    }
  }
  if (callback_error) std::rethrow_exception(callback_error);
  switch (r.status) {
    case al::AlignStatus::Success:
      break;
    case al::AlignStatus::InvalidInput:
      throw py::value_error(r.message);
    case al::AlignStatus::Cancelled:
      raise_as(g_cancelled, r.message);
    case al::AlignStatus::NumericalIssue:
      raise_as(g_numerical, r.message);
  }

  py::dict report;
  report["status"] = al::to_string(r.status);
  report["message"] = r.message;
  py::dict inputs;
  inputs["motion"] = motion_path ? py::cast(*motion_path) : py::none();
  inputs["motion_frames"] = original.frames();
  inputs["motion_fps"] = original.fps;
  inputs["leading_frames_dropped"] = trimmed;
  inputs["frames_used"] = X.rows();
  const std::optional<std::string> control_path =
      py::isinstance<mo::Motion>(control) ? std::nullopt : as_path(control);
  inputs["control"] = control_path ? py::cast(*control_path) : py::none();
  inputs["control_type"] = y.kind;
  inputs["control_frames"] = y.frames();
  inputs["control_dims"] = y.dims();
  inputs["labels"] = y.labels;
  report["inputs"] = inputs;
  py::dict options;
  options["alpha"] = opt.alpha;
  options["lam"] = opt.lambda;
  options["epsilon"] = opt.epsilon;
  options["stages"] = opt.stages;
  options["rounds"] = opt.rounds;
  options["patch"] = opt.patch;
  options["normalize"] = al::to_string(opt.normalize);
  options["iterations"] = opt.solver_iterations;
  options["loop"] = opt.loop;
  options["schedule"] = al::to_string(opt.schedule);
  options["precision"] = opt.single_precision() ? "single" : "double";
  options["threads"] = opt.thread_count();
  options["rank_x"] = opt.rank_x;
  options["rank_y"] = opt.rank_y;
  options["pca_dims"] = opt.pca_dims;
  options["fps"] = fps;
  options["trim"] = trim_used;
  options["seconds"] = seconds ? py::cast(*seconds) : py::none();
  options["control_fps"] = control_fps ? py::cast(*control_fps) : py::none();
  options["control_type"] = control_type ? py::cast(*control_type) : py::none();
  report["options"] = options;
  py::dict kf;
  kf["soft"] = cons.soft.size();
  kf["hard"] = cons.hard.size();
  kf["negative"] = cons.negative.size();
  report["keyframes"] = kf;
  py::list stage_list;
  for (const al::StageReport& s : r.stages) {
    py::dict d;
    d["frames_x"] = s.frames_x;
    d["frames_y"] = s.frames_y;
    d["patches_x"] = s.patches_x;
    d["patches_y"] = s.patches_y;
    d["seconds"] = s.seconds;
    d["solves"] = s.solves;
    d["gw_evaluations"] = s.gw_evaluations;
    d["losses"] = terms_dict(s.terms);
    stage_list.append(d);
  }
  report["stages"] = stage_list;
  report["seconds"] = r.seconds;
  report["gw_evaluations"] = r.gw_evaluations;
  report["quality"] = quality_dict(q);
  py::dict output;
  output["frames"] = out.frames();
  output["fps"] = out.fps;
  report["output"] = output;
  py::dict features;
  features["original"] = X;
  features["control"] = y.values;
  features["output"] = r.output;
  report["features"] = features;
  return py::make_tuple(std::move(out), r.plan, report);
}

}  // namespace

// mamm.Motion, read_bvh/parse_bvh/write_bvh/format_bvh, load_control, align, quality,
// dominant_period, patch_distances and the exception types.
void bind_pipeline(py::module_& m) {
  g_io_error = PyErr_NewExceptionWithDoc(
      "mamm.IoError",
      "A bad or unreadable input file, or an output that could not be written (mamm::io::IoError). "
      "str() reads 'FILE:LINE: MESSAGE' (or 'FILE: MESSAGE'); attributes file and line (0: no "
      "line).",
      PyExc_ValueError, nullptr);
  g_cancelled = PyErr_NewExceptionWithDoc(
      "mamm.Cancelled", "mamm.align was cancelled: its progress callback returned False.",
      PyExc_RuntimeError, nullptr);
  g_numerical = PyErr_NewExceptionWithDoc(
      "mamm.NumericalIssue",
      "mamm.align stopped on a numerical failure (NaN or underflow in a solve).",
      PyExc_ArithmeticError, nullptr);
  m.attr("IoError") = py::handle(g_io_error);
  m.attr("Cancelled") = py::handle(g_cancelled);
  m.attr("NumericalIssue") = py::handle(g_numerical);
  // By value: pybind11 takes a plain void(*)(std::exception_ptr).
  py::register_local_exception_translator([](std::exception_ptr p) {  // NOLINT(performance-unnecessary-value-param)
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::IoError& e) {
      py::object exc = py::reinterpret_borrow<py::object>(g_io_error)(e.what());
      exc.attr("file") = e.file();
      exc.attr("line") = e.line();
      PyErr_SetObject(g_io_error, exc.ptr());
    }
  });

  bind_motion(m);

  m.def(
      "read_bvh",
      [](const py::object& path) {
        const std::optional<std::string> p = as_path(path);
        if (!p) throw py::type_error("read_bvh takes a path (str or os.PathLike)");
        return io::read_bvh(*p);
      },
      py::arg("path"),
      "Reads a BVH file into a mamm.Motion. Raises mamm.IoError ('FILE:LINE: what was expected').");
  m.def(
      "parse_bvh",
      [](const std::string& text, const std::string& name) { return io::parse_bvh(text, name); },
      py::arg("text"), py::arg("name") = "<string>",
      "Parses BVH text into a mamm.Motion; `name` stands for the file in error messages. Raises "
      "mamm.IoError ('NAME:LINE: what was expected').");
  m.def(
      "write_bvh",
      [](const py::object& path, const mo::Motion& motion) {
        const std::optional<std::string> p = as_path(path);
        if (!p) throw py::type_error("write_bvh takes a path (str or os.PathLike)");
        io::write_bvh(*p, motion);
      },
      py::arg("path"), py::arg("motion"),
      "Writes a motion as BVH (through a temporary file and a rename): 6 channels on the root, 3 "
      "rotation channels elsewhere in each joint's original order, End Sites kept.");
  m.def("format_bvh", &io::format_bvh, py::arg("motion"), "The BVH text write_bvh would write.");

  bind_control(m);

  const al::AlignOptions d;
  py::dict defaults;
  defaults["alpha"] = d.alpha;
  defaults["lam"] = d.lambda;
  defaults["epsilon"] = d.epsilon;
  defaults["stages"] = d.stages;
  defaults["rounds"] = d.rounds;
  defaults["patch"] = d.patch;
  defaults["normalize"] = al::to_string(d.normalize);
  defaults["iterations"] = d.solver_iterations;
  defaults["loop"] = d.loop;
  defaults["schedule"] = al::to_string(d.schedule);
  defaults["precision"] = al::to_string(d.precision);
  defaults["threads"] = d.threads;
  defaults["rank_x"] = d.rank_x;
  defaults["rank_y"] = d.rank_y;
  defaults["pca_dims"] = d.pca_dims;
  m.attr("ALIGN_DEFAULTS") = defaults;

  py::class_<al::Progress>(m, "Progress",
                           "Where a running mamm.align is; passed to its progress callback.")
      .def_readonly("stage", &al::Progress::stage, "0-based stage")
      .def_readonly("stages", &al::Progress::stages, "number of stages")
      .def_readonly("round", &al::Progress::round,
                    "0-based round within the stage (-1: the GW-only start)")
      .def_readonly("rounds", &al::Progress::rounds, "rounds per stage")
      .def_readonly("fraction", &al::Progress::fraction, "0..1 of the whole alignment's solves")
      .def("__float__", [](const al::Progress& p) { return p.fraction; })
      .def("__repr__", [](const al::Progress& p) {
        return "<mamm.Progress stage " + std::to_string(p.stage + 1) + "/" +
               std::to_string(p.stages) + " round " + std::to_string(p.round + 1) + "/" +
               std::to_string(p.rounds) + " " + num(100.0 * p.fraction) + "%>";
      });

  m.def(
      "align", &run_align, py::arg("motion"), py::arg("control"), py::kw_only(),
      py::arg("fps") = 30.0, py::arg("trim") = "auto", py::arg("loop") = d.loop,
      py::arg("alpha") = d.alpha, py::arg("lam") = d.lambda, py::arg("epsilon") = d.epsilon,
      py::arg("stages") = d.stages, py::arg("rounds") = d.rounds, py::arg("patch") = d.patch,
      py::arg("normalize") = std::string(al::to_string(d.normalize)),
      py::arg("iterations") = d.solver_iterations, py::arg("soft") = py::tuple(),
      py::arg("hard") = py::tuple(), py::arg("negative") = py::tuple(),
      py::arg("keyframes") = py::none(), py::arg("control_type") = py::none(),
      py::arg("control_fps") = py::none(), py::arg("seconds") = py::none(),
      py::arg("progress") = py::none(), py::arg("schedule") = std::string(al::to_string(d.schedule)),
      py::arg("precision") = std::string(al::to_string(d.precision)), py::arg("threads") = d.threads,
      py::arg("rank_x") = d.rank_x, py::arg("rank_y") = d.rank_y, py::arg("pca_dims") = d.pca_dims,
      R"doc(Metric-Aligning Motion Matching: re-times and re-composes `motion` to follow `control`.

The same chain as `mamm align`: the motion is resampled to `fps`, leading outlier frames are
trimmed, it is encoded to features X (F_x, C); the control is brought to `fps` (Y: F_y, dims);
mamm::align::align runs (without the GIL) and the output features are decoded on the original
skeleton at `fps`.

motion: a mamm.Motion or the path of a BVH file (any skeleton, any rate).
control: an array (F_y,) or (F_y, dims) sampled at control_fps (default fps); a mamm.Motion
  (encoded with its own features); or the path of a control file (see mamm.load_control;
  control_type and control_fps as there).
fps: the working rate (frames per second) of the original, the control and the output.
trim: 'auto' (drop leading outlier frames such as a T-pose), 'none' or a frame count.
seconds: stretch the control to this many seconds (default: its own length).
alpha, lam (lambda; math.inf = balanced), epsilon, stages, rounds, patch, normalize ('max' or
  'mean'), iterations (solver iterations per solve), loop, schedule ('fast' or 'exact'),
  precision ('auto': single for fast, double for exact; 'single'; 'double'), threads (solver
  threads, 0 = one per core; the output is bit-identical for any count), rank_x, rank_y, pca_dims (fast schedule):
  mamm::align::AlignOptions; defaults in mamm.ALIGN_DEFAULTS (read from the C++ struct).
soft: (control, frame) or (control, frame, weight) soft keyframes; control is a control frame
  (int, at fps) or a (dims,) control value.
hard: (control_frame, frame) hard keyframes: output frame control_frame (at fps) is the original's
  pose at `frame`.
negative: (first, last) original frames (inclusive) that must not appear.
  Keyframe `frame`, `first`, `last` count the given motion's own frames (at its own rate, before
  trimming), as the CLI's keyframes file does; keyframes: the path of such a JSON file.
progress: callable(mamm.Progress) called after every solve (with the GIL); return False to
  cancel (raises mamm.Cancelled); an exception it raises stops the alignment and propagates.

Returns (output, plan, report): output is a mamm.Motion of F_y frames at fps on the original
skeleton; plan is the final (#patches_y, #patches_x) plan (rows = output patches, columns =
original patches, each row summing to 1/#patches_y); report is a dict like `mamm align
--report`'s JSON: status, message, inputs (leading_frames_dropped, frames_used, control_type,
...), options (every option used), keyframes (counts), stages (frames_x, frames_y, patches_x,
patches_y, seconds, solves, gw_evaluations, losses {gw, w, kl, entropy, objective}), seconds, gw_evaluations,
quality (structure, spread, fidelity, static, jitter), output (frames, fps), and features
{original: X, control: Y, output: X'} as arrays.
Raises ValueError for invalid options or inputs (the C++ message), mamm.IoError for bad files,
mamm.Cancelled, mamm.NumericalIssue.)doc");

  m.def(
      "quality",
      [](const py::object& X_, const py::object& Xout_, const py::object& Y_, int patch,
         bool loop) {
        const Eigen::MatrixXd X = frames_matrix(X_, "X"), Xp = frames_matrix(Xout_, "Xout"),
                              Y = frames_matrix(Y_, "Y");
        if (Xp.cols() != X.cols()) {
          throw py::value_error("X and Xout need the same channels (got " +
                                std::to_string(X.cols()) + " and " + std::to_string(Xp.cols()) +
                                ")");
        }
        if (Xp.rows() != Y.rows()) {
          throw py::value_error("Xout and Y need the same frames (got " +
                                std::to_string(Xp.rows()) + " and " + std::to_string(Y.rows()) +
                                ")");
        }
        if (patch < 1 || X.rows() < patch || Y.rows() < patch) {
          throw py::value_error("patch must be >= 1 and no longer than X and Y (got " +
                                std::to_string(patch) + ")");
        }
        al::Quality q;
        {
          py::gil_scoped_release release;
          q = al::quality(X, Xp, Y, patch, loop);
        }
        return quality_dict(q);
      },
      py::arg("X"), py::arg("Xout"), py::arg("Y"), py::arg("patch") = d.patch,
      py::arg("loop") = d.loop,
      R"doc(Quality figures of an alignment (mamm::align::quality, ALGORITHM.md section 7).

X: (F_x, C) original features; Xout: (F_y, C) output features; Y: (F_y, dims) control, all at
one rate; patch in frames; loop: circular patches on the output and control sides.
Returns {structure, spread, fidelity, static, jitter} (see the report of mamm.align).)doc");

  m.def(
      "dominant_period",
      [](const py::object& X) { return al::dominant_period(frames_matrix(X, "X")); }, py::arg("X"),
      "Dominant period in frames of (F,) or (F, C) rows: the first autocorrelation peak reaching "
      "0.7 "
      "of the highest; 0 when there is none.");

  m.def(
      "patch_distances",
      [](const py::object& X_, int patch, bool loop) {
        const Eigen::MatrixXd X = frames_matrix(X_, "X");
        if (patch < 1 || (!loop && X.rows() < patch)) {
          throw py::value_error("patch must be >= 1 and no longer than X (got " +
                                std::to_string(patch) + ")");
        }
        return mamm::patch::self_distances(X, {patch, loop});
      },
      py::arg("X"), py::arg("patch") = d.patch, py::arg("loop") = d.loop,
      "(#patches, #patches) unnormalised L2 distances between the `patch`-frame patches of (F,) or "
      "(F, C) "
      "rows (stride 1; #patches = F - patch + 1, or F circular patches when loop): D_Y or D_X'.");
}
