// Internal to ot/: the checks of solve_fsugw's arguments and the constraint layout they imply.
#pragma once

#include <span>
#include <string>

#include "fsugw_internal.hpp"

namespace mamm::ot::detail {

/// Checks the arguments of solve_fsugw (shapes and values as documented there, the options, the
/// mask, the fixed rows, the shapes of the low-rank factors when given) and fills `layout`
/// (sizes, effective mask, fixed rows, reachable columns). Returns "" when they are valid, else
/// every problem found, joined by "; ", each naming the argument. Distances' values are checked
/// only when options.check_distances is set.
template <typename S>
std::string check_inputs(const Mat<S>& D_Y, const Mat<S>& D_X, const Mat<S>& C, const Vec<S>& a,
                         const Vec<S>& b, const FsugwOptions& options, const Mat<S>* initial_plan,
                         const PlanMask* mask, std::span<const FixedRow> fixed_rows,
                         const LowRankFactors<S>* factors, Layout& layout);

}  // namespace mamm::ot::detail
