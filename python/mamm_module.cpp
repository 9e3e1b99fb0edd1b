// The Python module `mamm`: thin numpy <-> Eigen bindings of the library. Each stage's bindings
// live in their own bind_<stage>() function, called from the module definition at the bottom.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <limits>
#include <mamm/ot/fsugw_options.hpp>
#include <mamm/ot/gw_gradient.hpp>
#include <mamm/ot/solve_fsugw.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "py_terms.hpp"

namespace py = pybind11;

namespace {

using mamm::python::terms_dict;

mamm::ot::StepRule parse_step(const std::string& s) {
  if (s == mamm::ot::to_string(mamm::ot::StepRule::Capped)) return mamm::ot::StepRule::Capped;
  if (s == mamm::ot::to_string(mamm::ot::StepRule::InverseEpsilon)) {
    return mamm::ot::StepRule::InverseEpsilon;
  }
  throw py::value_error("step must be 'capped' or 'inverse_epsilon' (got '" + s + "')");
}

mamm::ot::GradientMarginal parse_marginal(const std::string& s) {
  using mamm::ot::GradientMarginal;
  if (s == mamm::ot::to_string(GradientMarginal::Current)) return GradientMarginal::Current;
  if (s == mamm::ot::to_string(GradientMarginal::Target)) return GradientMarginal::Target;
  throw py::value_error("gradient_marginal must be 'current' or 'target' (got '" + s + "')");
}

}  // namespace

// mamm.fsugw and mamm.gw_gradient; defaults are read from a default-constructed FsugwOptions.
void bind_ot(py::module_& m) {
  using Eigen::MatrixXd;
  using Eigen::VectorXd;
  const mamm::ot::FsugwOptions defaults;

  py::dict default_dict;
  default_dict["alpha"] = defaults.alpha;
  default_dict["lam"] = defaults.lambda;
  default_dict["eps"] = defaults.epsilon;
  default_dict["iterations"] = defaults.iterations;
  default_dict["tolerance"] = defaults.tolerance;
  default_dict["step"] = mamm::ot::to_string(defaults.step_rule);
  default_dict["scale_by_rows"] = defaults.scale_by_rows;
  default_dict["gradient_marginal"] = mamm::ot::to_string(defaults.gradient_marginal);
  default_dict["sinkhorn_iterations"] = defaults.sinkhorn_iterations;
  default_dict["sinkhorn_tolerance"] = defaults.sinkhorn_tolerance;
  m.attr("FSUGW_DEFAULTS") = default_dict;

  m.def(
      "fsugw",
      [](const MatrixXd& DY, const MatrixXd& DX, std::optional<MatrixXd> C,
         std::optional<VectorXd> a, std::optional<VectorXd> b, double alpha, double lam, double eps,
         int iterations, const std::string& step, double tolerance, bool scale_by_rows,
         const std::string& gradient_marginal, int sinkhorn_iterations, double sinkhorn_tolerance,
         std::optional<py::array> mask, std::optional<py::object> fixed,
         std::optional<MatrixXd> init) {
        mamm::ot::FsugwOptions o;
        o.alpha = alpha;
        o.lambda = lam;
        o.epsilon = eps;
        o.iterations = iterations;
        o.step_rule = parse_step(step);
        o.tolerance = tolerance;
        o.scale_by_rows = scale_by_rows;
        o.gradient_marginal = parse_marginal(gradient_marginal);
        o.sinkhorn_iterations = sinkhorn_iterations;
        o.sinkhorn_tolerance = sinkhorn_tolerance;
        const Eigen::Index ny = DY.rows(), nx = DX.rows();
        const VectorXd av =
            a ? *a : VectorXd::Constant(ny, ny > 0 ? 1.0 / static_cast<double>(ny) : 0.0);
        const VectorXd bv =
            b ? *b : VectorXd::Constant(nx, nx > 0 ? 1.0 / static_cast<double>(nx) : 0.0);
        const MatrixXd Cm = C ? *C : MatrixXd();
        mamm::ot::PlanMask mask_m;
        if (mask) {
          auto arr =
              py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(*mask);
          if (!arr || arr.ndim() != 2) throw py::value_error("mask must be a 2-D array");
          mask_m.resize(arr.shape(0), arr.shape(1));
          auto r = arr.unchecked<2>();
          for (py::ssize_t i = 0; i < arr.shape(0); ++i) {
            for (py::ssize_t k = 0; k < arr.shape(1); ++k) mask_m(i, k) = r(i, k) != 0 ? 1 : 0;
          }
        }
        std::vector<mamm::ot::FixedRow> fixed_rows;
        if (fixed && !fixed->is_none()) {
          for (const py::handle item : *fixed) {
            const auto pair = item.cast<std::vector<Eigen::Index>>();
            if (pair.size() != 2) throw py::value_error("fixed must hold (row, column) pairs");
            fixed_rows.push_back({pair[0], pair[1]});
          }
        }
        mamm::ot::FsugwResult<double> r;
        {
          py::gil_scoped_release release;
          r = mamm::ot::solve_fsugw<double>(DY, DX, Cm, av, bv, o, init ? &*init : nullptr,
                                            mask ? &mask_m : nullptr, fixed_rows);
        }
        if (r.status == mamm::ot::FsugwStatus::InvalidInput) throw py::value_error(r.message);
        py::dict info;
        info["status"] = mamm::ot::to_string(r.status);
        info["message"] = r.message;
        info["iterations"] = r.iterations;
        info["gw"] = r.final.gw;
        info["w"] = r.final.w;
        info["kl"] = r.final.kl;
        info["entropy"] = r.final.entropy;
        info["objective"] = r.final.objective;
        info["initial"] = terms_dict(r.initial);
        info["trace"] = r.trace;
        info["kappa"] = r.kappa;
        info["step"] = r.step;
        info["last_change"] = r.last_change;
        info["sinkhorn_iterations"] = r.sinkhorn_iterations;
        info["brief_report"] = r.brief_report();
        return py::make_tuple(r.plan, info);
      },
      py::arg("DY"), py::arg("DX"), py::arg("C") = py::none(), py::arg("a") = py::none(),
      py::arg("b") = py::none(), py::arg("alpha") = defaults.alpha,
      py::arg("lam") = defaults.lambda, py::arg("eps") = defaults.epsilon,
      py::arg("iterations") = defaults.iterations,
      py::arg("step") = std::string(mamm::ot::to_string(defaults.step_rule)),
      py::arg("tolerance") = defaults.tolerance, py::arg("scale_by_rows") = defaults.scale_by_rows,
      py::arg("gradient_marginal") = std::string(mamm::ot::to_string(defaults.gradient_marginal)),
      py::arg("sinkhorn_iterations") = defaults.sinkhorn_iterations,
      py::arg("sinkhorn_tolerance") = defaults.sinkhorn_tolerance, py::arg("mask") = py::none(),
      py::arg("fixed") = py::none(), py::arg("init") = py::none(),
      R"doc(Entropic fused semi-unbalanced Gromov-Wasserstein plan (mamm::ot::solve_fsugw).

DY: (L_Y, L_Y) control patch distances; DX: (L_X, L_X) original patch distances;
C: (L_Y, L_X) linear cost, None for no W term (needs alpha = 1); a: (L_Y,) hard row marginal,
default uniform 1/L_Y; b: (L_X,) soft column marginal, default uniform 1/L_X.
lam = float('inf') selects the balanced Sinkhorn path. step: 'capped' or 'inverse_epsilon'.
mask: (L_Y, L_X) array, 0/False = entry forced to zero. fixed: iterable of (row, column) hard
keyframes. init: (L_Y, L_X) warm start. Defaults are mamm.FSUGW_DEFAULTS (from the C++ struct).

Returns (plan, info): plan is (L_Y, L_X), rows = control patches; info holds status, message,
iterations, gw, w, kl, entropy, objective, initial (terms), trace, kappa, step, last_change,
sinkhorn_iterations, brief_report. Raises ValueError on invalid input (the C++ message).)doc");

  m.def(
      "gw_gradient",
      [](const MatrixXd& DY, const MatrixXd& DX, const MatrixXd& T) {
        if (DY.rows() != DY.cols() || DX.rows() != DX.cols() || T.rows() != DY.rows() ||
            T.cols() != DX.rows()) {
          throw py::value_error("gw_gradient needs DY (L_Y, L_Y), DX (L_X, L_X), T (L_Y, L_X)");
        }
        return mamm::ot::gw_gradient<double>(DY, DX, T);
      },
      py::arg("DY"), py::arg("DX"), py::arg("T"),
      "Exact square-loss GW gradient 2[(DY*DY) mu 1^T + 1 ((DX*DX) nu)^T - 2 DY T DX], "
      "mu = T 1, nu = T^T 1.");
}

void bind_motion(py::module_& m);   // bind_motion.cpp
void bind_control(py::module_& m);  // bind_control.cpp
void bind_align(py::module_& m);    // bind_align.cpp
void bind_stream(py::module_& m);   // bind_stream.cpp

PYBIND11_MODULE(mamm, m) {
  m.doc() = "mamm: Metric-Aligning Motion Matching (C++ library bindings)";
  bind_ot(m);
  bind_align(m);  // first: the exception types the others raise
  bind_motion(m);
  bind_control(m);
  bind_stream(m);
}
