// Shared by the module's binding files: paths, arrays, the module's exception types.
#pragma once

#include <Python.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <mamm/control/keyframes.hpp>
#include <mamm/pipeline/format_number.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace mamm::python {

namespace py = pybind11;

/// The module's exception types (bind_errors makes them; the handles are never released).
inline PyObject* g_io_error = nullptr;
inline PyObject* g_cancelled = nullptr;
inline PyObject* g_numerical = nullptr;

[[noreturn]] inline void raise_as(PyObject* type, const std::string& message) {
  PyErr_SetString(type, message.c_str());
  throw py::error_already_set();
}

inline std::string num(double v) { return mamm::pipeline::format_number(v); }

/// Each of a reader's warnings (io::read_bvh's) as a Python UserWarning (an exception where the
/// warnings filter makes it one).
inline void warn_all(const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings) {
    if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 1) != 0) throw py::error_already_set();
  }
}

// A numpy copy the caller cannot mistake for a view: writing to it raises.
inline py::array frozen(py::array a) {
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

// A path from str or os.PathLike; nullopt for anything else.
inline std::optional<std::string> as_path(const py::handle& h) {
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
inline Eigen::MatrixXd frames_matrix(const py::handle& h, const char* what) {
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

inline void check_fps(double fps, const char* what) {
  if (!(fps > 0.0) || !std::isfinite(fps))
    throw py::value_error(std::string(what) + " must be > 0 (got " + num(fps) + ")");
}

/// The `keyframes=` argument of mamm.align and mamm.Stream: the path of a keyframes file or a
/// dict of the same form (control::keyframes_from_json on `timing`); None gives none. Raises
/// ValueError naming the field ("keyframes.hard[0].output_frame: ..."), TypeError for anything
/// else; a file's errors are the module's IoError naming the file.
inline mamm::align::Constraints keyframes_argument(const py::object& keyframes,
                                                   const mamm::control::KeyframeTiming& timing) {
  if (keyframes.is_none()) return {};
  if (const std::optional<std::string> path = as_path(keyframes))
    return mamm::control::load_keyframes(*path, timing);
  if (!py::isinstance<py::dict>(keyframes)) {
    throw py::type_error(
        "keyframes must be the path of a keyframes file or a dict of the same form");
  }
  try {
    return mamm::control::keyframes_from_json(
        nlohmann::json::parse(
            py::module_::import("json").attr("dumps")(keyframes).cast<std::string>()),
        timing);
  } catch (const mamm::control::KeyframeError& e) {
    throw py::value_error(std::string("keyframes.") + e.what());
  }
}

}  // namespace mamm::python
