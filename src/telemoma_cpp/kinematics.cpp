#include "kinematics.hpp"

#include <cmath>

namespace telemoma {

namespace {
// Rotation about a unit axis (Rodrigues).
inline Mat3 axis_rotation(const Vec3& a, double angle) {
  const double c = std::cos(angle), s = std::sin(angle), v = 1.0 - c;
  Mat3 R;
  R << c + a.x() * a.x() * v, a.x() * a.y() * v - a.z() * s, a.x() * a.z() * v + a.y() * s,
      a.y() * a.x() * v + a.z() * s, c + a.y() * a.y() * v, a.y() * a.z() * v - a.x() * s,
      a.z() * a.x() * v - a.y() * s, a.z() * a.y() * v + a.x() * s, c + a.z() * a.z() * v;
  return R;
}
}  // namespace

void forward(const Model& m, const double* q, Data& d) {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  const size_t n = m.joints.size();
  for (size_t i = 0; i < n; ++i) {
    const JointModel& j = m.joints[i];
    p.noalias() += R * j.t;
    R = R * j.R;
    const Vec3 aw = R * j.axis;
    d.axis_w[i] = aw;
    d.pos_w[i] = p;
    const double v = j.multiplier * q[j.var] + j.offset;
    if (j.type == JointType::Revolute) {
      R = R * axis_rotation(j.axis, v);
    } else {
      p.noalias() += aw * v;
    }
    d.frame_R[i] = R;
    d.frame_p[i] = p;
  }
  p.noalias() += R * m.tip_t;
  d.R = R * m.tip_R;
  d.p = p;
}

void jacobian(const Model& m, const Data& d, Mat6X& J) {
  J.setZero(6, m.dof);
  const size_t n = m.joints.size();
  for (size_t i = 0; i < n; ++i) {
    const JointModel& j = m.joints[i];
    const Vec3& a = d.axis_w[i];
    if (j.type == JointType::Revolute) {
      J.block<3, 1>(0, j.var) += j.multiplier * a.cross(d.p - d.pos_w[i]);
      J.block<3, 1>(3, j.var) += j.multiplier * a;
    } else {
      J.block<3, 1>(0, j.var) += j.multiplier * a;
    }
  }
}

Vec3 log3(const Mat3& R) {
  Eigen::Quaterniond qe(R);
  if (qe.w() < 0) qe.coeffs() = -qe.coeffs();
  const Vec3 v = qe.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  const double angle = 2.0 * std::atan2(s, qe.w());
  return v * (angle / s);
}

}  // namespace telemoma
