// Constraint hooks of the FSUGW plan: a mask of entries forced to zero, and fixed rows.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace mamm::ot {

/// #patches_y by #patches_x mask of a plan: an entry that is 0 is forced to zero in every
/// iteration; any other value leaves the entry free. One byte per entry (an eighth of a double
/// plan), read once per pass. Used for the soft-keyframe block structure (example rows couple only
/// to their example columns) and for hard negative keyframes (columns zero for every row).
using PlanMask = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>;

/// A hard keyframe: plan row `row` (a control/output patch) is a[row] times the one-hot vector of
/// column `column` (an original patch) through every iteration.
struct FixedRow {
  Eigen::Index row = 0;     ///< Plan row, in [0, #patches_y). Default: 0.
  Eigen::Index column = 0;  ///< Plan column, in [0, #patches_x). Default: 0.
};

}  // namespace mamm::ot
