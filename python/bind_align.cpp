// mamm.align and the quality figures. Thin: Python values <-> the library's pipeline
// (mamm::pipeline: prepare_original, prepare_control, keyframes, run_alignment, report_json), the
// same calls `mamm align` and the studio make, so the three give the same output.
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
#include <mamm/control/sequence.hpp>
#include <mamm/io/error.hpp>
#include <mamm/io/read_bvh.hpp>
#include <mamm/motion/features.hpp>
#include <mamm/motion/motion.hpp>
#include <mamm/patch/patches.hpp>
#include <mamm/pipeline/library_cache.hpp>
#include <mamm/pipeline/prepared_control.hpp>
#include <mamm/pipeline/prepared_original.hpp>
#include <mamm/pipeline/report.hpp>
#include <mamm/pipeline/run_alignment.hpp>
#include <mamm/pipeline/run_options.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "py_util.hpp"

namespace py = pybind11;

namespace {

namespace al = mamm::align;
namespace ctl = mamm::control;
namespace io = mamm::io;
namespace mo = mamm::motion;
namespace pl = mamm::pipeline;
using namespace mamm::python;
using nlohmann::json;

// A Python value as the JSON value pipeline::set_option reads (numbers, booleans, strings, None,
// and (start, end) pairs for ranges).
json to_json(const py::handle& v, const std::string& key) {
  if (v.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  if (PyIndex_Check(v.ptr()) != 0 && !py::isinstance<py::array>(v)) return v.cast<long long>();
  if (py::isinstance<py::float_>(v)) return v.cast<double>();
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::isinstance<py::tuple>(v) || py::isinstance<py::list>(v)) {
    json a = json::array();
    for (const py::handle x : v) a.push_back(to_json(x, key));
    return a;
  }
  if (py::hasattr(v, "__float__")) return v.cast<double>();
  throw py::type_error(key + ": expected a number, a bool, a str or None, got " +
                       std::string(py::str(v.get_type().attr("__name__"))));
}

// The run's options from keyword arguments: the keys of pipeline::option_table ("lam" stands for
// "lambda", a Python keyword), through the library's parser.
pl::RunOptions options_from(const py::kwargs& kwargs) {
  pl::RunOptions o;
  for (const auto& [k, v] : kwargs) {
    std::string key = k.cast<std::string>();
    if (key == "lam") key = "lambda";
    try {
      pl::set_option(o, key, to_json(v, key));
    } catch (const pl::OptionError& e) {
      if (e.detail().rfind("unknown option", 0) == 0)
        throw py::type_error("align() got an unexpected keyword argument '" +
                             k.cast<std::string>() + "' (" + e.detail() + ")");
      throw py::value_error(e.what());
    }
  }
  if (const std::string m = o.validate(); !m.empty()) throw py::value_error(m);
  return o;
}

// A JSON value as Python objects (dicts, lists, floats, ...).
py::object to_python(const json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// Keyframe tuples on the keyframe timing of this run: frames of the given motion's own rate,
// output frames at the working rate, control values through the control's normalisation.
al::Constraints constraints_from(const py::iterable& soft, const py::iterable& hard,
                                 const py::iterable& negative, const ctl::KeyframeTiming& t) {
  al::Constraints c;
  for (const py::handle item : soft) {
    if (PySequence_Check(item.ptr()) == 0 || py::isinstance<py::str>(item)) {
      throw py::value_error("soft keyframes are (control, frame) or (control, frame, weight)");
    }
    const auto s = py::reinterpret_borrow<py::sequence>(item);
    if (s.size() != 2 && s.size() != 3)
      throw py::value_error("soft keyframes are (control, frame) or (control, frame, weight)");
    al::SoftKeyframe k;
    // An int (or numpy integer scalar) is an output frame; numpy arrays also pass PyIndex_Check.
    if (PyIndex_Check(s[0].ptr()) != 0 && !py::isinstance<py::array>(s[0])) {
      k.control_frame = s[0].cast<int>();
      if (k.control_frame < 0) throw py::value_error("soft keyframe control frame must be >= 0");
    } else {
      const auto v = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(s[0]);
      if (!v || v.ndim() != 1)
        throw py::value_error(
            "a soft keyframe's control is a control frame (int) or a 1-D control value");
      k.control_value = t.control_value(Eigen::Map<const Eigen::VectorXd>(v.data(), v.shape(0)));
    }
    k.frame = t.original_frame(static_cast<double>(s[1].cast<long long>()));
    if (s.size() == 3) k.weight = s[2].cast<double>();
    c.soft.push_back(std::move(k));
  }
  for (const py::handle item : hard) {
    const auto p = item.cast<std::pair<int, long long>>();
    c.hard.push_back({p.first, t.original_frame(static_cast<double>(p.second))});
  }
  for (const py::handle item : negative) {
    const auto p = item.cast<std::pair<long long, long long>>();
    c.negative.push_back({t.original_frame(static_cast<double>(p.first)),
                          t.original_frame(static_cast<double>(p.second))});
  }
  return c;
}

void append(al::Constraints& to, const al::Constraints& from) {
  to.soft.insert(to.soft.end(), from.soft.begin(), from.soft.end());
  to.hard.insert(to.hard.end(), from.hard.begin(), from.hard.end());
  to.negative.insert(to.negative.end(), from.negative.begin(), from.negative.end());
}

py::tuple run_align(const py::object& motion, const py::object& control, const py::iterable& soft,
                    const py::iterable& hard, const py::iterable& negative,
                    const py::object& keyframes, const py::object& progress,
                    const py::object& cache, const py::kwargs& kwargs) {
  const pl::RunOptions opt = options_from(kwargs);
  if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
    throw py::type_error("progress must be callable or None");
  const std::optional<std::string> cache_mode = as_path(cache);
  if (!cache_mode) throw py::type_error("cache must be 'auto', 'off' or the path of a cache file");

  // The original as the CLI prepares it: one motion, or a library (a list of motions and paths,
  // a folder path as its .bvh files in name order) on one skeleton.
  std::vector<mo::Motion> sources;
  std::vector<std::string> names;
  bool all_paths = true;
  auto add = [&](const py::handle& item, const std::string& name) {
    if (py::isinstance<mo::Motion>(item)) {
      sources.push_back(item.cast<const mo::Motion&>());
      names.push_back(name);
      all_paths = false;
    } else if (const std::optional<std::string> path =
                   as_path(py::reinterpret_borrow<py::object>(item))) {
      for (const std::string& p : pl::expand_motion_paths({*path})) {
        std::vector<std::string> warnings;
        sources.push_back(io::read_bvh(p, {}, &warnings));
        warn_all(warnings);
        names.push_back(p);
      }
    } else {
      throw py::type_error(
          "motion must be a mamm.Motion, the path of a BVH file or folder, or a list of them");
    }
  };
  const bool listed = py::isinstance<py::list>(motion) || py::isinstance<py::tuple>(motion);
  std::vector<py::object> items;
  if (listed) {
    for (const py::handle& h : py::reinterpret_borrow<py::sequence>(motion))
      items.push_back(py::reinterpret_borrow<py::object>(h));
    if (items.empty()) throw py::value_error("motion: the list of motions is empty");
  } else {
    items.push_back(motion);
  }
  // Only paths: read file by file, or from the library's cache (pipeline::read_library, as the
  // CLI). With a mamm.Motion among them, the sources as given (nothing to cache).
  std::vector<std::string> motion_args;
  for (const py::object& item : items) {
    const std::optional<std::string> path =
        py::isinstance<mo::Motion>(item) ? std::nullopt : as_path(item);
    if (!path) {
      motion_args.clear();
      break;
    }
    motion_args.push_back(*path);
  }
  pl::PreparedOriginal original;
  if (!motion_args.empty()) {
    const std::vector<std::string> paths = pl::expand_motion_paths(motion_args);
    std::vector<std::string> warnings;
    pl::LibraryRead read;
    try {
      read = pl::read_library(paths, opt, pl::library_cache_path({*cache_mode}, motion_args),
                              &warnings);
    } catch (...) {
      warn_all(warnings);  // the reader's warnings before the error, as for one file
      throw;
    }
    warn_all(warnings);
    original = std::move(read.original);
  } else {
    if (*cache_mode != "auto" && *cache_mode != "off")
      throw py::value_error("cache: a cache file holds a library read from files, not mamm.Motion");
    for (size_t i = 0; i < items.size(); ++i)
      add(items[i], listed ? "motion[" + std::to_string(i) + "]" : "motion");
    try {
      original = pl::prepare_library(sources, names, opt);
    } catch (const io::IoError& e) {
      if (all_paths) throw;
      throw py::value_error(e.what());
    }
  }

  // The control: a file (as the CLI loads it), a Motion (encoded with its own features at its
  // own rate) or an array at control_fps (default: the working rate).
  std::optional<std::string> control_path;
  pl::PreparedControl y;
  try {
    if (py::isinstance<mo::Motion>(control)) {
      if (opt.control_fps)
        throw py::value_error(
            "control_fps does not apply to a motion control (a Motion has its own rate)");
      const mo::Motion& c = control.cast<const mo::Motion&>();
      ctl::Sequence s;
      s.kind = "motion";
      s.fps = c.fps;
      s.values = mo::encode(c, mo::feature_layout(c));
      y = pl::prepare_control(s, opt, "control");
    } else if ((control_path = as_path(control))) {
      y = pl::prepare_control(*control_path, opt);
      warn_all(y.y.warnings);
    } else {
      ctl::Sequence s;
      s.values = frames_matrix(control, "control");
      s.fps = opt.control_fps.value_or(opt.fps);
      s.kind = opt.control_type ? ctl::to_string(*opt.control_type)
               : s.dims() == 1  ? "wave"
                                : "matrix";
      y = pl::prepare_control(s, opt, "control");
    }
  } catch (const io::IoError& e) {
    if (control_path) throw;
    throw py::value_error(e.what());
  }

  const ctl::KeyframeTiming timing = y.keyframe_timing(original, opt.fps);
  al::Constraints cons = constraints_from(soft, hard, negative, timing);
  if (original.library() && !cons.empty()) {
    throw py::value_error(
        "soft, hard and negative tuples count one motion's frames; with a library of " +
        std::to_string(original.clips.size()) +
        " clips give keyframes={...} whose entries name a \"clip\"");
  }
  append(cons, keyframes_argument(keyframes, timing));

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
  pl::Outcome outcome;
  {
    py::gil_scoped_release release;
    outcome = pl::run_alignment(original, y, opt, cons, callback);
  }
  if (callback_error) std::rethrow_exception(callback_error);
  const al::AlignResult& r = outcome.result;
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
  json j = pl::report_json(original, y, opt, cons, outcome);
  if (!all_paths && !original.library()) j["inputs"]["motion"] = nullptr;
  if (!control_path) j["inputs"]["control"] = nullptr;
  py::dict report = to_python(j);
  py::dict features;
  features["original"] = original.X;
  features["control"] = y.y.values;
  features["output"] = r.output;
  report["features"] = features;
  return py::make_tuple(outcome.output, r.plan, report);
}

}  // namespace

// The exception types, mamm.Progress, align, quality, dominant_period, patch_distances.
void bind_align(py::module_& m) {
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
  py::register_local_exception_translator(
      [](std::exception_ptr p) {  // NOLINT(performance-unnecessary-value-param)
        try {
          if (p) std::rethrow_exception(p);
        } catch (const io::IoError& e) {
          py::object exc = py::reinterpret_borrow<py::object>(g_io_error)(e.what());
          exc.attr("file") = e.file();
          exc.attr("line") = e.line();
          PyErr_SetObject(g_io_error, exc.ptr());
        }
      });

  // The run options' defaults, as the CLI's --help and the report print them (precision "auto",
  // threads 0: not yet resolved for a run).
  py::dict defaults = to_python(pl::options_json(pl::RunOptions{}, false));
  m.attr("ALIGN_DEFAULTS") = defaults;
  // Keyed as ALIGN_DEFAULTS ("lambda"), the one-line help texts of `mamm align --help`.
  py::dict option_help;
  for (const pl::OptionInfo& o : pl::option_table()) option_help[py::str(o.key)] = o.help;
  m.attr("ALIGN_OPTION_HELP") = option_help;
  std::string option_doc;
  for (const pl::OptionInfo& o : pl::option_table()) {
    option_doc +=
        "  " + (o.key == "lambda" ? std::string("lam (lambda)") : o.key) + ": " + o.help + "\n";
  }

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

  const std::string doc =
      R"doc(align(motion, control, *, soft=(), hard=(), negative=(), keyframes=None, progress=None, cache="auto", **options)

Metric-Aligning Motion Matching: re-times and re-composes `motion` to follow `control`, through the
library's pipeline, the same calls as `mamm align` (mamm::pipeline): the motion is resampled to
`fps`, leading outlier frames are trimmed, it is cut to `range` and encoded to features X (F_x, C);
the control is brought to `fps` (Y: F_y, dims) and stretched to `seconds`; the alignment runs
(without the GIL) and the output features are decoded on the original skeleton at `fps`.

motion: a mamm.Motion or the path of a BVH file (any skeleton, any rate); or a library: a list of
  them, a folder path standing for its .bvh files in name order (or a list mixing both), all on
  one skeleton (same joints and channels; else ValueError / mamm.IoError naming the first that
  differs). Each clip is resampled and trimmed on its own, no patch spans two clips, and a library
  takes its keyframes from `keyframes` only, each entry naming its "clip" (file name or 0-based
  index) and counting that clip's frames.
control: an array (F_y,) or (F_y, dims) sampled at control_fps (default fps); a mamm.Motion
  (encoded with its own features at its own rate); or the path of a control file (loaded as
  mamm.load_control and `mamm align --control` load it).
soft: (control, frame) or (control, frame, weight) soft keyframes; control is an output frame
  (int, at fps) or a (dims,) control value (a sketch's canvas point is mapped as the sketch is).
hard: (output_frame, frame) hard keyframes: output frame output_frame (at fps) is the original's
  pose at `frame`.
negative: (first, last) original frames (inclusive) that must not appear.
  Keyframe `frame`, `first`, `last` count the given motion's own frames (at its own rate, before
  trimming), as the keyframes file's original_frame does.
keyframes: the path of a keyframes file, or a dict of the same form ({"soft": [...], "hard": [...],
  "negative": [...]} with output_frame/output_time, original_frame/original_time, control, weight,
  original_frames/original_times).
progress: callable(mamm.Progress) called after every solve (with the GIL); return False to
  cancel (raises mamm.Cancelled); an exception it raises stops the alignment and propagates.
cache: the library's prepared features, reused while its files and the options that shape them
  are the same (as `mamm align --cache`): "auto" caches a motion given as one folder path in
  FOLDER/.mamm-cache/library.mammcache, "off" never caches, a path caches a motion given as paths
  in that file. A damaged cache is rebuilt, one that cannot be written is skipped, each with a
  warning (docs/libraries.md).
options: any of the run options below, by the names the report uses (`lam` for lambda); defaults
  in mamm.ALIGN_DEFAULTS (read from the C++ structs):
)doc" +
      option_doc + R"doc(
Returns (output, plan, report): output is a mamm.Motion of F_y frames at fps on the original
skeleton; plan is the final (#patches_y, #patches_x) plan (rows = output patches, columns =
original patches, each row summing to 1/#patches_y); report is the dict of `mamm align
--report`'s JSON (status, message, inputs, options, keyframes, stages, seconds, gw_evaluations,
warm_started, quality, output, provenance: per output frame the clip and frame it draws most from,
per clip its share of the output) plus features {original: X, control: Y, output: X'} as arrays.
Raises TypeError for an unknown option, ValueError for an invalid option or input (the library's
message), mamm.IoError for bad files, mamm.Cancelled, mamm.NumericalIssue.)doc";
  m.def("align", &run_align, py::arg("motion"), py::arg("control"), py::kw_only(),
        py::arg("soft") = py::tuple(), py::arg("hard") = py::tuple(),
        py::arg("negative") = py::tuple(), py::arg("keyframes") = py::none(),
        py::arg("progress") = py::none(), py::arg("cache") = "auto", doc.c_str());

  const al::AlignOptions d;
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
        return py::dict(to_python(pl::quality_json(q)));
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
