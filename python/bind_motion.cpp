// mamm.Motion and BVH reading and writing. Thin: numpy <-> Eigen.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <mamm/io/error.hpp>
#include <mamm/io/read_bvh.hpp>
#include <mamm/io/write_bvh.hpp>
#include <mamm/motion/features.hpp>
#include <mamm/motion/forward_kinematics.hpp>
#include <mamm/motion/motion.hpp>
#include <mamm/motion/resample.hpp>
#include <mamm/motion/trim.hpp>
#include <string>
#include <vector>

#include "py_util.hpp"

namespace py = pybind11;

namespace {

namespace io = mamm::io;
namespace mo = mamm::motion;
using namespace mamm::python;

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

void bind_motion_class(py::module_& m) {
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
          "(F, 4 + 9R) heading-invariant frame features X of ALGORITHM.md section 1, R = joints "
          "with rotation channels: [root height, ground-plane step in the previous frame's heading "
          "frame (2), heading change x 30, root rotation without its heading (9), each other "
          "joint's local rotation matrix row-major (9) ...] (lengths times 1 / ceil(max "
          "|OFFSET|)); "
          "the up axis read from the file (mamm::motion::guess_up_axis).")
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
          "Inverse of features() on this skeleton and fps: (F', 4 + 9R) features -> a Motion of F' "
          "frames starting at this motion's first ground position and heading, heights as given "
          "(3x3 blocks projected to rotations).")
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

}  // namespace

// mamm.Motion and read_bvh/parse_bvh/write_bvh/format_bvh.
void bind_motion(py::module_& m) {
  bind_motion_class(m);
  m.def(
      "read_bvh",
      [](const py::object& path) {
        const std::optional<std::string> p = as_path(path);
        if (!p) throw py::type_error("read_bvh takes a path (str or os.PathLike)");
        std::vector<std::string> warnings;
        mo::Motion motion = io::read_bvh(*p, {}, &warnings);
        warn_all(warnings);
        return motion;
      },
      py::arg("path"),
      "Reads a BVH file into a mamm.Motion. Raises mamm.IoError ('FILE:LINE: what was expected'); "
      "frame lines beyond the 'Frames:' count are ignored with a UserWarning naming the line.");
  m.def(
      "parse_bvh",
      [](const std::string& text, const std::string& name) {
        std::vector<std::string> warnings;
        mo::Motion motion = io::parse_bvh(text, name, {}, &warnings);
        warn_all(warnings);
        return motion;
      },
      py::arg("text"), py::arg("name") = "<string>",
      "Parses BVH text into a mamm.Motion; `name` stands for the file in error messages. Raises "
      "mamm.IoError ('NAME:LINE: what was expected'); frame lines beyond the 'Frames:' count are "
      "ignored with a UserWarning naming the line.");
  m.def(
      "write_bvh",
      [](const py::object& path, const mo::Motion& motion) {
        const std::optional<std::string> p = as_path(path);
        if (!p) throw py::type_error("write_bvh takes a path (str or os.PathLike)");
        io::write_bvh(*p, motion);
      },
      py::arg("path"), py::arg("motion"),
      "Writes a motion as BVH (through a temporary file and a rename) that Blender and three.js "
      "read alike: ROOT OFFSET 0 0 0 with 6 channels, 3 rotation channels elsewhere in each "
      "joint's original order (and position channels, with OFFSET 0 0 0, only where a joint's "
      "translation leaves its OFFSET), End Sites kept.");
  m.def("format_bvh", &io::format_bvh, py::arg("motion"), "The BVH text write_bvh would write.");
}
