// Forward kinematics: global joint positions of every frame.
#pragma once

#include <Eigen/Core>

#include "mamm/motion/motion.hpp"

namespace mamm::motion {

/// #frames by 3·#joints global joint positions (file units): joint j in columns 3j..3j+2.
/// P_j = P_parent + G_parent · t_j and G_j = G_parent · R_j, with the root's translation global.
Eigen::MatrixXd forward_kinematics(const Motion& motion);

/// #frames by 3·#end-sites global positions of the End Site points, in joint order.
Eigen::MatrixXd end_site_positions(const Motion& motion);

}  // namespace mamm::motion
