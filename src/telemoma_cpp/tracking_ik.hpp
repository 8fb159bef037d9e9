// Per-tick tracking IK for teleoperation: weighted damped least squares with joint position and
// velocity limits (saturation in the null space), self-collision distance constraints (optional), a
// posture task in the null space and a Cartesian step limit. One call = one control tick; a call
// allocates nothing.
#pragma once

#include <array>
#include <memory>

#include "collision.hpp"
#include "model.hpp"

namespace telemoma {

struct TrackingOptions {
  Eigen::VectorXd weights;       // per-variable cost (>0); larger = the joint moves less. Empty = ones.
  Eigen::VectorXd posture;       // preferred configuration (null-space task). Empty = nominal.
                                 // Only joints with weight <= 1 take part in the posture task.
  double damping = 1e-5;         // constant part of the squared damping (near singularities)
  double error_damping = 0.5;    // squared damping grows by this times the squared task step
  double posture_gain = 0.5;     // 1/s, pull toward the posture inside the null space
  double gain = 1.0;             // fraction of the remaining error corrected per tick (0, 1]
  double max_linear_speed = 1.0;   // m/s, EE speed limit of the commanded correction
  double max_angular_speed = 3.0;  // rad/s
  double collision_damping = 1e-3;  // extra squared task damping while a collision constraint is active
};

struct TrackingResult {
  Eigen::VectorXd q;         // next joint positions
  Eigen::VectorXd dq;        // q - q_in
  bool clamped = false;      // the step could not realise the requested correction (limits, reach, collision)
  bool collision = false;    // a self-collision constraint held the step back
  double pos_error = 0.0;    // m, after the step
  double rot_error = 0.0;    // rad, after the step
  double min_distance = INFINITY;  // m, nearest checked pair after the step (inf without a collision model)
  int min_pair = -1;               // index of that pair in the collision model
  Vec3 base_twist = Vec3::Zero();  // virtual-base chains: (vx, vy, wz) in base_footprint, else zeros
};

class TrackingIK {
 public:
  TrackingIK(ModelPtr model, const TrackingOptions& options, std::shared_ptr<SelfCollision> collision = nullptr);

  // q: current joints; (Rt, pt): target tip pose in the chain base frame; dt: tick length (s).
  void step(const double* q, const Mat3& Rt, const Vec3& pt, double dt, TrackingResult& out);
  // Target = FK(q) moved by dp and rotated by the rotation vector dw (base frame).
  void step_delta(const double* q, const Vec3& dp, const Vec3& dw, double dt, TrackingResult& out);

  const TrackingOptions& options() const { return opt_; }
  const Model& model() const { return *m_; }
  const ModelPtr& model_ptr() const { return m_; }
  SelfCollision* collision() const { return collision_.get(); }

 private:
  ModelPtr m_;
  TrackingOptions opt_;
  std::shared_ptr<SelfCollision> collision_;
  Data data_;
  Eigen::VectorXd winv_;
  CollisionRow rows_[kMaxCollisionRows * 2];
  CollisionWork work_;                              // collision broad-phase scratch (sized once)
  std::array<int, kMaxCollisionRows> active_pairs_{};  // pairs active at the end of the last tick
  int n_active_pairs_ = 0;
};

}  // namespace telemoma
