// Base and torso command mapping: holonomic twist -> the base's own command with velocity and
// acceleration limits; torso height deltas -> limited targets.
#pragma once

#include <string>

#include "model.hpp"

namespace telemoma {

class BaseMapper {
 public:
  enum class Kind { Omni, Diff };
  enum class Lateral { Refuse, Rotate };

  // max_vel (vx, vy, wz) > 0 (vy ignored for diff), max_acc (ax, ay, aw) > 0.
  // lateral_gain: for Diff + Rotate, rad/s of yaw added per m/s of requested lateral velocity.
  // max_reverse: limit of backward vx (m/s, > 0); <= 0 means the same as max_vel vx (e.g. Tiago's
  // diff base: +1.0 / -0.2 m/s).
  BaseMapper(const std::string& kind, const Vec3& max_vel, const Vec3& max_acc, const std::string& lateral,
             double lateral_gain, double max_reverse = 0.0);

  // twist (vx, vy, wz) in base_footprint -> the command to send this tick.
  Vec3 step(const Vec3& twist, double dt);
  void reset();

  Vec3 last_command() const { return last_; }
  bool lateral_refused() const { return lateral_refused_; }
  bool saturated() const { return saturated_; }
  std::string kind_name() const { return kind_ == Kind::Omni ? "omni" : "diff"; }
  std::string lateral_name() const { return lateral_ == Lateral::Refuse ? "refuse" : "rotate"; }
  Vec3 max_vel() const { return max_vel_; }
  Vec3 max_acc() const { return max_acc_; }
  double max_reverse() const { return max_reverse_; }

 private:
  Kind kind_;
  Lateral lateral_;
  Vec3 max_vel_, max_acc_;
  double lateral_gain_;
  double max_reverse_;
  Vec3 last_ = Vec3::Zero();
  bool lateral_refused_ = false;
  bool saturated_ = false;
};

class TorsoMapper {
 public:
  TorsoMapper(double lower, double upper, double max_vel);
  // current height + requested delta -> target height within [lower, upper], |target - current| <= max_vel*dt
  double step(double current, double delta, double dt) const;
  double lower() const { return lower_; }
  double upper() const { return upper_; }
  double max_vel() const { return max_vel_; }

 private:
  double lower_, upper_, max_vel_;
};

}  // namespace telemoma
