// Controls in Python: mamm.load_control, through the library's pipeline
// (pipeline::prepare_control), so a control loads as `mamm align --control` loads it.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <mamm/control/load.hpp>
#include <mamm/pipeline/prepared_control.hpp>
#include <mamm/pipeline/run_options.hpp>
#include <optional>
#include <string>

#include "py_util.hpp"

namespace py = pybind11;
using namespace mamm::python;

void bind_control(py::module_& m) {
  m.def(
      "load_control",
      [](const py::object& path, const std::optional<std::string>& type, double fps,
         std::optional<double> control_fps) {
        const std::optional<std::string> p = as_path(path);
        if (!p) throw py::type_error("load_control takes a path (str or os.PathLike)");
        mamm::pipeline::RunOptions o;
        try {
          mamm::pipeline::set_option(o, "fps", fps);
          if (type) mamm::pipeline::set_option(o, "control_type", *type);
          if (control_fps) mamm::pipeline::set_option(o, "control_fps", *control_fps);
        } catch (const mamm::pipeline::OptionError& e) {
          throw py::value_error(e.what());
        }
        const mamm::control::Sequence y = mamm::pipeline::load_control(*p, o);
        return py::make_tuple(y.values, y.fps, y.kind, y.labels);
      },
      py::arg("path"), py::arg("type") = py::none(), py::arg("fps") = 30.0,
      py::arg("control_fps") = py::none(),
      R"doc(Loads a control file at the working rate `fps`, as `mamm align --control` does.

type: 'wave', 'labels', 'matrix', 'motion', 'sketch' or 'audio'; None infers it from the file
(.bvh motion, .txt/.labels labels, .svg sketch, .wav/.flac/.ogg audio, .json sketch or wave,
.csv wave for one value per row else matrix).
control_fps: the rate of a file that states none (CSV, labels, untimed sketch points); default `fps`.
Returns (values, fps, kind, labels): values is (frames, dims) at `fps`; labels names the one-hot
dimensions of a labels control (empty otherwise). Raises mamm.IoError ("FILE:LINE: what was wrong").)doc");
}
