#include "robobim/calibration/geometry.h"

namespace robobim {
namespace calibration {

Eigen::Matrix3d rpyToLeftRotationJacobian(const Eigen::Vector3d& rpy) {
  // R = Rz(y) Ry(p) Rx(r); a change d of (r, p, y) rotates R on the left by
  // ez*dy + Rz(y) ey*dp + Rz(y) Ry(p) ex*dr.
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()).toRotationMatrix();
  Eigen::Matrix3d E;
  E.col(0) = Rz * Ry * Eigen::Vector3d::UnitX();
  E.col(1) = Rz * Eigen::Vector3d::UnitY();
  E.col(2) = Eigen::Vector3d::UnitZ();
  return E;
}

}  // namespace calibration
}  // namespace robobim
