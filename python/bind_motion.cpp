// mamm.Motion and BVH reading and writing. Thin: numpy <-> Eigen.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <mamm/io/error.hpp>
#include <mamm/io/read_bvh.hpp>
#include <mamm/io/write_bvh.hpp>
#include <mamm/io/write_gltf.hpp>
#include <mamm/motion/features.hpp>
#include <mamm/motion/forward_kinematics.hpp>
#include <mamm/motion/motion.hpp>
#include <mamm/motion/resample.hpp>
#include <mamm/motion/trim.hpp>
#include <mamm/motion/up_axis.hpp>
#include <mamm/pipeline/run_options.hpp>
#include <optional>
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

// A Motion from arrays (the inverse of the read-only properties): the skeleton is checked with
// Skeleton::validate, the shapes against it, and every rotation must be a finite non-zero
// quaternion (scaled to unit length).
mo::Motion motion_from_arrays(const std::vector<std::string>& names,
                              const std::vector<int>& parents, const Eigen::MatrixXd& offsets,
                              const std::vector<std::vector<std::string>>& channels,
                              const Eigen::MatrixXd& translations, const py::object& rotations,
                              double fps, const std::optional<py::list>& end_sites) {
  const size_t nj = names.size();
  if (nj == 0) throw py::value_error("a Motion needs at least one joint");
  if (parents.size() != nj || channels.size() != nj || static_cast<size_t>(offsets.rows()) != nj ||
      offsets.cols() != 3) {
    throw py::value_error(
        "joint_names, parents, offsets (J, 3) and channels must describe the same " +
        std::to_string(nj) + " joints");
  }
  if (end_sites && end_sites->size() != nj)
    throw py::value_error("end_sites needs one entry (None or 3 numbers) per joint");
  check_fps(fps, "fps");
  mo::Motion m;
  m.fps = fps;
  for (size_t j = 0; j < nj; ++j) {
    mo::Joint joint;
    joint.name = names[j];
    joint.parent = parents[j];
    joint.offset = offsets.row(static_cast<Eigen::Index>(j)).transpose();
    for (const std::string& c : channels[j]) {
      bool found = false;
      for (const mo::Channel k :
           {mo::Channel::Xposition, mo::Channel::Yposition, mo::Channel::Zposition,
            mo::Channel::Xrotation, mo::Channel::Yrotation, mo::Channel::Zrotation}) {
        if (c == mo::channel_name(k)) {
          joint.channels.push_back(k);
          found = true;
        }
      }
      if (!found) {
        throw py::value_error("channels[" + std::to_string(j) + "]: unknown channel '" + c +
                              "' (expected Xposition, ..., Zrotation)");
      }
    }
    if (end_sites && !(*end_sites)[j].is_none()) {
      const auto e = (*end_sites)[j].cast<std::vector<double>>();
      if (e.size() != 3)
        throw py::value_error("end_sites[" + std::to_string(j) + "] must be 3 numbers or None");
      joint.end_site = Eigen::Vector3d(e[0], e[1], e[2]);
    }
    m.skeleton.joints.push_back(std::move(joint));
  }
  if (const std::string msg = m.skeleton.validate(); !msg.empty()) throw py::value_error(msg);
  const auto J = static_cast<Eigen::Index>(nj);
  if (translations.cols() != 3 * J || translations.rows() < 1 || !translations.allFinite()) {
    throw py::value_error("translations must be a finite (F, 3J) array with F >= 1 and 3J = " +
                          std::to_string(3 * J));
  }
  const auto q = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(rotations);
  if (!q || q.ndim() != 3 || q.shape(0) != translations.rows() || q.shape(1) != J ||
      q.shape(2) != 4) {
    throw py::value_error("rotations must be an (F, J, 4) array of (w, x, y, z) with F = " +
                          std::to_string(translations.rows()) + ", J = " + std::to_string(J));
  }
  m.translations = translations;
  m.rotations.resize(static_cast<size_t>(translations.rows()) * nj);
  auto r = q.unchecked<3>();
  for (py::ssize_t f = 0; f < q.shape(0); ++f) {
    for (py::ssize_t j = 0; j < J; ++j) {
      Eigen::Quaterniond v(r(f, j, 0), r(f, j, 1), r(f, j, 2), r(f, j, 3));
      const double n = v.norm();
      if (!std::isfinite(n) || n < 1e-12) {
        throw py::value_error("rotations[" + std::to_string(f) + ", " + std::to_string(j) +
                              "] is not a finite non-zero quaternion");
      }
      // Unit ones kept bit for bit (a Motion's own rotations round-trip exactly).
      m.rotation(static_cast<int>(f), static_cast<int>(j)) =
          std::abs(n - 1.0) <= 1e-12 ? v : v.normalized();
    }
  }
  return m;
}

void bind_motion_class(py::module_& m) {
  py::class_<mo::Motion>(m, "Motion", R"doc(A sampled skeletal animation (mamm::motion::Motion).

Made by mamm.read_bvh / mamm.parse_bvh, Motion.resample, slicing (motion[a:b]) and mamm.align.
Lengths are in the BVH file's unit, angles in degrees in the file, quaternions here. Array
properties are read-only copies.)doc")
      .def(py::init(&motion_from_arrays), py::arg("joint_names"), py::arg("parents"),
           py::arg("offsets"), py::arg("channels"), py::arg("translations"), py::arg("rotations"),
           py::arg("fps"), py::arg("end_sites") = py::none(),
           R"doc(A Motion from arrays, as the properties of the same names return them.

joint_names: J names; parents: J indices (-1 for the root, a parent before its children);
offsets: (J, 3) OFFSETs in the parent's frame; channels: per joint its BVH CHANNELS
('Xposition', ..., 'Zrotation'; they decide what write_bvh writes and the rotation order);
translations: (F, 3J) local translations (file units); rotations: (F, J, 4) local rotations as
(w, x, y, z) quaternions (scaled to unit length; those within 1e-12 of it kept as
given); fps: frames per second; end_sites: J entries, each
None or the (3,) OFFSET of the joint's End Site. Raises ValueError naming the field that is wrong.)doc")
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
          "end_sites",
          [](const mo::Motion& x) {
            py::list e;
            for (const mo::Joint& j : x.skeleton.joints) {
              if (j.end_site) {
                e.append(py::make_tuple((*j.end_site)[0], (*j.end_site)[1], (*j.end_site)[2]));
              } else {
                e.append(py::none());
              }
            }
            return e;
          },
          "Per joint, the (x, y, z) OFFSET of its End Site child, or None (file units).")
      .def_property_readonly(
          "up_axis",
          [](const mo::Motion& x) {
            const mo::UpAxis u = mo::guess_up_axis(x);
            return std::string(u.positive ? "" : "-") + "xyz"[u.axis];
          },
          "The guessed up axis ('x', 'y', 'z', '-x', '-y' or '-z'; mamm::motion::guess_up_axis, "
          "what the option up='auto' uses).")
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

// The glTF conversion from Python's scale= and up= ("y", "-z", ..., None or "auto" to guess), the
// up axis parsed as the alignment's `up` option is (pipeline::set_option).
io::GltfOptions gltf_options(std::optional<double> scale, const std::optional<std::string>& up) {
  io::GltfOptions o;
  if (scale) {
    if (!std::isfinite(*scale) || *scale <= 0.0)
      throw py::value_error("scale: expected metres per file unit > 0, or None to pick one");
    o.scale = *scale;
  }
  mamm::pipeline::RunOptions ro;
  try {
    if (up) mamm::pipeline::set_option(ro, "up", *up);
  } catch (const mamm::pipeline::OptionError& e) {
    throw py::value_error(e.what());
  }
  o.up = ro.up;
  return o;
}

}  // namespace

// mamm.Motion and read_bvh/parse_bvh/write_bvh/format_bvh/write_gltf/format_gltf.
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
  m.def(
      "format_bvh", [](const mamm::motion::Motion& motion) { return io::format_bvh(motion); },
      py::arg("motion"), "The BVH text write_bvh would write.");
  m.def(
      "write_gltf",
      [](const py::object& path, const mo::Motion& motion, std::optional<double> scale,
         const std::optional<std::string>& up) {
        const std::optional<std::string> p = as_path(path);
        if (!p) throw py::type_error("write_gltf takes a path (str or os.PathLike)");
        const io::GltfOptions o = gltf_options(scale, up);
        py::gil_scoped_release release;
        io::write_gltf(*p, motion, o);
      },
      py::arg("path"), py::arg("motion"), py::kw_only(), py::arg("scale") = py::none(),
      py::arg("up") = py::none(),
      R"doc(Writes a motion as glTF 2.0 (through a temporary file and a rename): binary for a path
ending in .glb, JSON with the buffer embedded for .gltf (anything else raises mamm.IoError).
A skinned armature (one node per joint, End Site nodes, an octahedron per bone) and one
animation at the motion's frame times, in metres with +Y up. `scale`: metres per file unit
(None: picked from the skeleton's size, see docs/gltf.md); `up`: the motion's up axis, "x", "y",
"z", "-x", "-y" or "-z" (None or "auto": guessed, Y for CMU files, Z for Blender exports).)doc");
  m.def(
      "format_gltf",
      [](const mo::Motion& motion, const std::string& container, std::optional<double> scale,
         const std::optional<std::string>& up) {
        io::GltfContainer c = io::GltfContainer::Glb;
        if (container == "gltf") {
          c = io::GltfContainer::Gltf;
        } else if (container != "glb") {
          throw py::value_error("container: expected 'glb' or 'gltf', got '" + container + "'");
        }
        const io::GltfOptions o = gltf_options(scale, up);
        std::string bytes;
        {
          py::gil_scoped_release release;
          bytes = io::format_gltf(motion, c, o);
        }
        return py::bytes(bytes);
      },
      py::arg("motion"), py::arg("container") = "glb", py::kw_only(), py::arg("scale") = py::none(),
      py::arg("up") = py::none(),
      "The bytes write_gltf would write: container 'glb' (binary) or 'gltf' (JSON text).");
}
