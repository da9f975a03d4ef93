// SE(2)/SE(3) helpers of the calibration core beyond common/geometry.h (which
// has rpy, SO(3) exp/log, adjoints, planar poses and wrapAngle for everyone).
// Eigen only.
#pragma once

#include "robobim/common/geometry.h"

namespace robobim {
namespace calibration {

// Jacobian E(rpy) of the left (parent-frame) rotation vector w.r.t. rpy:
// R(rpy + d) ~= Exp(E d) R(rpy).
Eigen::Matrix3d rpyToLeftRotationJacobian(const Eigen::Vector3d& rpy);

}  // namespace calibration
}  // namespace robobim
