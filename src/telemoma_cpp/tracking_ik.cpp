#include "tracking_ik.hpp"

#include <cmath>

#include "errors.hpp"
#include "kinematics.hpp"

namespace telemoma {

TrackingIK::TrackingIK(const Model& model, const TrackingOptions& options)
    : m_(model), opt_(options), data_(model) {
  const int n = m_.dof;
  if (opt_.weights.size() == 0) opt_.weights = Eigen::VectorXd::Ones(n);
  require_size(opt_.weights, n, "weights");
  require_finite(opt_.weights, "weights");
  require((opt_.weights.array() > 0).all(), "weights must all be > 0");
  if (opt_.posture.size() == 0) opt_.posture = m_.nominal();
  require_size(opt_.posture, n, "posture");
  require_finite(opt_.posture, "posture");
  auto positive = [](double v, const char* what) {
    require(std::isfinite(v) && v > 0, std::string(what) + " must be a finite positive number");
  };
  positive(opt_.damping, "damping");
  positive(opt_.max_linear_speed, "max_linear_speed");
  positive(opt_.max_angular_speed, "max_angular_speed");
  require(std::isfinite(opt_.error_damping) && opt_.error_damping >= 0, "error_damping must be >= 0");
  require(std::isfinite(opt_.posture_gain) && opt_.posture_gain >= 0, "posture_gain must be >= 0");
  require(std::isfinite(opt_.gain) && opt_.gain > 0 && opt_.gain <= 1, "gain must be in (0, 1]");
  winv_ = opt_.weights.cwiseInverse();
}

void TrackingIK::step(const double* q_in, const Mat3& Rt, const Vec3& pt, double dt, TrackingResult& out) {
  const int n = m_.dof;
  Eigen::Map<const Eigen::VectorXd> q(q_in, n);
  forward(m_, q_in, data_);
  Mat6X J(6, n);
  jacobian(m_, data_, J);
  const Vec6 e = pose_error(Rt, pt, data_.R, data_.p);

  // Requested correction this tick, limited in Cartesian speed.
  Vec6 dx = opt_.gain * e;
  bool clamped = false;
  const double lin = dx.head<3>().norm(), ang = dx.tail<3>().norm();
  const double lin_max = opt_.max_linear_speed * dt, ang_max = opt_.max_angular_speed * dt;
  if (lin > lin_max) {
    dx.head<3>() *= lin_max / lin;
    clamped = true;
  }
  if (ang > ang_max) {
    dx.tail<3>() *= ang_max / ang;
    clamped = true;
  }

  // Box for dq: velocity limits and position limits (a joint outside its limits may only move back).
  VecX lo(n), hi(n);
  for (int i = 0; i < n; ++i) {
    const double vmax = std::isfinite(m_.velocity[i]) ? m_.velocity[i] * dt : INFINITY;
    lo[i] = std::max(-vmax, m_.lower[i] - q[i]);
    hi[i] = std::min(vmax, m_.upper[i] - q[i]);
    if (lo[i] > hi[i]) {
      if (q[i] > m_.upper[i]) hi[i] = lo[i];
      else lo[i] = hi[i];
    }
  }

  const double lambda2 = opt_.damping + opt_.error_damping * dx.squaredNorm();
  VecX posture_step(n);
  for (int i = 0; i < n; ++i) posture_step[i] = opt_.posture_gain * dt * (opt_.posture[i] - q[i]);
  if (m_.virtual_base) posture_step.head<3>().setZero();  // the base has no preferred pose

  // Velocity scaling: if the unconstrained weighted solution would exceed a joint velocity limit, the
  // whole correction is scaled down (direction and joint distribution kept) instead of recruiting the
  // heavily weighted joints (base, torso) to go faster.
  {
    const Mat6X JW0 = J * winv_.asDiagonal();
    Mat6 A0 = JW0 * J.transpose();
    A0.diagonal().array() += lambda2;
    const VecX dq0 = JW0.transpose() * A0.ldlt().solve(dx);
    double scale = 1.0;
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(m_.velocity[i])) continue;
      scale = std::max(scale, std::abs(dq0[i]) / (m_.velocity[i] * dt));
    }
    if (scale > 1.0 + 1e-9) {
      dx /= scale;
      clamped = true;
    }
  }

  // Weighted damped least squares; joints that would leave the box are saturated one at a time and the
  // remaining joints re-solve the rest of the task (saturation in the null space).
  VecX dq(n), dq_sat = VecX::Zero(n), wf(n);
  std::vector<char> free_(n, 1);
  for (int round = 0; round <= n; ++round) {
    for (int i = 0; i < n; ++i) wf[i] = free_[i] ? winv_[i] : 0.0;
    const Vec6 r = dx - J * dq_sat;
    const Mat6X JW = J * wf.asDiagonal();
    Mat6 A = JW * J.transpose();
    A.diagonal().array() += lambda2;
    // Only primary joints (weight <= 1, i.e. not the base or a heavily weighted torso) take part in the
    // posture task, so that the posture never makes the base/torso move.
    VecX z(n), wp(n);
    for (int i = 0; i < n; ++i) {
      const bool primary = free_[i] && opt_.weights[i] <= 1.0;
      z[i] = primary ? posture_step[i] : 0.0;
      wp[i] = primary ? winv_[i] : 0.0;
    }
    // Task: damped (robust near singularities). Posture: projected with an almost undamped projector
    // so that it does not leak into the task (no steady-state EE error from the posture pull).
    const Vec6 y = A.ldlt().solve(r);
    dq = dq_sat + JW.transpose() * y;
    if (opt_.posture_gain > 0) {
      const Mat6X JP = J * wp.asDiagonal();
      Mat6 B = JP * J.transpose();
      B.diagonal().array() += 1e-10;
      dq += z - JP.transpose() * B.ldlt().solve(J * z);
    }
    int worst = -1;
    double worst_excess = 0.0;
    for (int i = 0; i < n; ++i) {
      if (!free_[i]) continue;
      const double ex = dq[i] > hi[i] ? dq[i] - hi[i] : (dq[i] < lo[i] ? lo[i] - dq[i] : 0.0);
      const double scale = std::isfinite(m_.velocity[i]) ? m_.velocity[i] * dt : 1.0;
      if (ex / scale > worst_excess) {
        worst_excess = ex / scale;
        worst = i;
      }
    }
    if (worst < 0) break;
    dq_sat[worst] = dq[worst] > hi[worst] ? hi[worst] : lo[worst];
    free_[worst] = 0;
  }
  for (int i = 0; i < n; ++i) dq[i] = std::min(hi[i], std::max(lo[i], dq[i]));

  // Did the step realise the requested correction (to first order)?
  const double residual = (J * dq - dx).norm();
  if (residual > 0.2 * dx.norm() + 1e-7) clamped = true;

  out.q.resize(n);
  out.dq.resize(n);
  bool finite = dq.allFinite();
  if (finite) {
    out.q = q + dq;
    out.dq = dq;
  } else {  // cannot happen with finite inputs; hold position rather than emit NaN
    out.q = q;
    out.dq.setZero();
    clamped = true;
  }
  forward(m_, out.q.data(), data_);
  const Vec6 e_after = pose_error(Rt, pt, data_.R, data_.p);
  out.pos_error = e_after.head<3>().norm();
  out.rot_error = e_after.tail<3>().norm();
  out.clamped = clamped;
  out.base_twist.setZero();
  if (m_.virtual_base) {
    const double yaw = q[2], c = std::cos(yaw), s = std::sin(yaw);
    const double vx = out.dq[0] / dt, vy = out.dq[1] / dt;
    out.base_twist = Vec3(c * vx + s * vy, -s * vx + c * vy, out.dq[2] / dt);
  }
}

}  // namespace telemoma
