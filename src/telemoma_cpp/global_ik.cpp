#include "global_ik.hpp"

#include <chrono>
#include <cmath>

#include "kinematics.hpp"

namespace telemoma {

namespace {
inline double now_s() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}
inline double wrap_pi(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}
}  // namespace

GlobalIK::GlobalIK(ModelPtr model, uint64_t seed)
    : model_(std::move(model)), m_(*model_), data_(*model_), rng_(seed) {}

void GlobalIK::random_config(VecX& q) {
  for (int i = 0; i < m_.dof; ++i) q[i] = rng_.uniform(m_.sample_lower(i), m_.sample_upper(i));
}

void GlobalIK::clamp(VecX& q) const {
  for (int i = 0; i < m_.dof; ++i) {
    if (q[i] < m_.lower[i]) q[i] = m_.lower[i];
    if (q[i] > m_.upper[i]) q[i] = m_.upper[i];
  }
}

// One local descent from q. Levenberg-Marquardt on the 6-D error with adaptive damping; joints that sit
// on a bound and are pushed outward are frozen for the step (active-set projection), then the step is
// clamped into the box. Gives up early when the damping explodes (local minimum / stuck on limits).
bool GlobalIK::descend(const Mat3& Rt, const Vec3& pt, VecX& q, double tol, double deadline_s, int& iterations,
                       double& final_err) {
  const int n = m_.dof;
  forward(m_, q.data(), data_);
  Vec6 e = pose_error(Rt, pt, data_.R, data_.p);
  double E = e.squaredNorm();
  double lambda = 1e-3;
  Mat6X J(6, n), Jf(6, n);
  VecX dq(n), qn(n);
  int slow = 0;
  for (int it = 0; it < max_iterations_per_attempt; ++it) {
    final_err = e.cwiseAbs().maxCoeff();
    if (final_err <= tol) return true;
    if ((it & 7) == 7 && now_s() > deadline_s) return false;
    ++iterations;
    jacobian(m_, data_, J);
    Jf = J;
    for (int pass = 0; pass < 2; ++pass) {
      Mat6 A = Jf * Jf.transpose();
      A.diagonal().array() += lambda;
      dq.noalias() = Jf.transpose() * A.ldlt().solve(e);
      bool changed = false;
      for (int i = 0; i < n; ++i) {
        if ((q[i] >= m_.upper[i] && dq[i] > 0) || (q[i] <= m_.lower[i] && dq[i] < 0)) {
          if (Jf.col(i).squaredNorm() > 0) {
            Jf.col(i).setZero();
            changed = true;
          }
        }
      }
      if (!changed) break;
    }
    qn = q + dq;
    clamp(qn);
    forward(m_, qn.data(), data_);
    Vec6 en = pose_error(Rt, pt, data_.R, data_.p);
    const double En = en.squaredNorm();
    if (En < E) {
      slow = (En > 0.9 * E && E > 1e-6) ? slow + 1 : 0;
      q = qn;
      e = en;
      E = En;
      lambda = std::max(lambda * 0.2, 1e-9);
      if (slow > 8) return false;
    } else {
      forward(m_, q.data(), data_);  // restore joint frames of q for the next Jacobian
      lambda *= 8.0;
      if (lambda > 1e2) return false;
    }
  }
  final_err = e.cwiseAbs().maxCoeff();
  return final_err <= tol;
}

bool GlobalIK::solve(const Mat3& Rt, const Vec3& pt, const double* seed, double tol, double timeout_ms,
                     double* q_out, GlobalIkStats* stats) {
  const int n = m_.dof;
  const double deadline = now_s() + timeout_ms * 1e-3;
  VecX q(n), best(n);
  for (int i = 0; i < n; ++i) q[i] = seed[i];
  clamp(q);
  double best_err = INFINITY;
  int iterations = 0, restarts = 0;
  bool ok = false;
  while (true) {
    double err = INFINITY;
    ok = descend(Rt, pt, q, tol, deadline, iterations, err);
    if (err < best_err) {
      best_err = err;
      best = q;
    }
    if (ok || now_s() > deadline) break;
    random_config(q);
    ++restarts;
  }
  for (int i = 0; i < n; ++i) q_out[i] = (m_.continuous[i] && !m_.has_mimic[i]) ? wrap_pi(best[i]) : best[i];
  if (stats) {
    stats->iterations = iterations;
    stats->restarts = restarts;
    stats->max_error = best_err;
  }
  return ok;
}

}  // namespace telemoma
