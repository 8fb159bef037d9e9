// Forward kinematics, geometric Jacobian and pose error of a Model (own Eigen code, no KDL).
#pragma once

#include "model.hpp"

namespace telemoma {

// Tip pose for joint variables q (length m.dof); fills data.R, data.p and the joint frames.
void forward(const Model& m, const double* q, Data& data);

// Geometric Jacobian (rows: linear velocity, angular velocity; base frame, reference point = tip)
// from the joint frames of the last forward() call.
void jacobian(const Model& m, const Data& data, Mat6X& J);

// Rotation vector of R (log map), robust near 0 and pi.
Vec3 log3(const Mat3& R);

// Error (target - current): position difference and rotation vector of R_target * R^T, base frame.
inline Vec6 pose_error(const Mat3& Rt, const Vec3& pt, const Mat3& R, const Vec3& p) {
  Vec6 e;
  e.head<3>() = pt - p;
  e.tail<3>() = log3(Rt * R.transpose());
  return e;
}

}  // namespace telemoma
