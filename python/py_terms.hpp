// Shared by the module's binding files: the solver's loss terms as a Python dict.
#pragma once

#include <pybind11/pybind11.h>

#include "mamm/ot/fsugw_result.hpp"

namespace mamm::python {

/// {"gw", "w", "kl", "entropy", "objective"} of one set of FSUGW terms.
inline pybind11::dict terms_dict(const mamm::ot::FsugwTerms& t) {
  pybind11::dict d;
  d["gw"] = t.gw;
  d["w"] = t.w;
  d["kl"] = t.kl;
  d["entropy"] = t.entropy;
  d["objective"] = t.objective;
  return d;
}

}  // namespace mamm::python
