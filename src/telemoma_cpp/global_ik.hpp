// Global 6-D IK with joint limits: damped Levenberg-Marquardt with bound projection and random restarts.
#pragma once

#include "model.hpp"

namespace telemoma {

struct GlobalIkStats {
  int iterations = 0;
  int restarts = 0;
  double max_error = 0.0;  // max |component| of the final 6-D error (m / rad)
};

class GlobalIK {
 public:
  explicit GlobalIK(ModelPtr model, uint64_t seed = 1);

  // Solves for the tip pose (Rt, pt) starting at `seed` (clamped into the limits). Writes the best
  // configuration found to q_out (within limits; continuous joints wrapped to [-pi, pi]). Succeeds when
  // every component of the position error (m) and rotation-vector error (rad) is <= tol.
  bool solve(const Mat3& Rt, const Vec3& pt, const double* seed, double tol, double timeout_ms, double* q_out,
             GlobalIkStats* stats = nullptr);

  int max_iterations_per_attempt = 20;

 private:
  bool descend(const Mat3& Rt, const Vec3& pt, VecX& q, double tol, double deadline_s, int& iterations,
               double& final_err);
  void random_config(VecX& q);
  void clamp(VecX& q) const;

  ModelPtr model_;  // keeps the model alive as long as the solver
  const Model& m_;
  Data data_;
  Rng rng_;
};

}  // namespace telemoma
