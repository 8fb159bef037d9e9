#include "base_mapping.hpp"

#include <algorithm>
#include <cmath>

#include "errors.hpp"

namespace telemoma {

BaseMapper::BaseMapper(const std::string& kind, const Vec3& max_vel, const Vec3& max_acc, const std::string& lateral,
                       double lateral_gain, double max_reverse)
    : max_vel_(max_vel), max_acc_(max_acc), lateral_gain_(lateral_gain), max_reverse_(max_reverse) {
  if (kind == "omni") kind_ = Kind::Omni;
  else if (kind == "diff") kind_ = Kind::Diff;
  else throw std::invalid_argument("BaseMapper kind must be 'omni' or 'diff', got '" + kind + "'");
  if (lateral == "refuse") lateral_ = Lateral::Refuse;
  else if (lateral == "rotate") lateral_ = Lateral::Rotate;
  else throw std::invalid_argument("BaseMapper lateral must be 'refuse' or 'rotate', got '" + lateral + "'");
  require_finite(max_vel, "max_vel");
  require_finite(max_acc, "max_acc");
  require(max_vel[0] > 0 && max_vel[2] > 0 && (kind_ == Kind::Diff || max_vel[1] > 0),
          "max_vel must be positive (vx, vy, wz); vy may be 0 only for a diff-drive base");
  require(max_vel[1] >= 0, "max_vel vy must be >= 0");
  require((max_acc.array() > 0).all(), "max_acc must be three positive numbers (ax, ay, aw)");
  require(std::isfinite(lateral_gain) && lateral_gain >= 0, "lateral_gain must be a finite number >= 0");
  require(std::isfinite(max_reverse), "max_reverse must be finite");
  if (max_reverse_ <= 0.0) max_reverse_ = max_vel_[0];
  if (kind_ == Kind::Diff) max_vel_[1] = 0.0;
}

void BaseMapper::reset() {
  last_.setZero();
  lateral_refused_ = false;
  saturated_ = false;
}

Vec3 BaseMapper::step(const Vec3& twist, double dt) {
  require_finite(twist, "twist");
  require_positive_dt(dt);
  Vec3 want = twist;
  lateral_refused_ = false;
  if (kind_ == Kind::Diff) {
    if (want[1] != 0.0) {
      if (lateral_ == Lateral::Rotate) want[2] += lateral_gain_ * want[1];
      else lateral_refused_ = true;
      want[1] = 0.0;
    }
  }
  // Velocity limit: scale the whole twist so that its direction is kept.
  double s = 1.0;
  for (int i = 0; i < 3; ++i) {
    const double lim = (i == 0 && want[0] < 0) ? max_reverse_ : max_vel_[i];
    if (lim > 0) s = std::max(s, std::abs(want[i]) / lim);
  }
  saturated_ = s > 1.0;
  want /= s;
  // Acceleration limit per axis.
  Vec3 cmd;
  for (int i = 0; i < 3; ++i) {
    const double dmax = max_acc_[i] * dt;
    const double d = std::min(dmax, std::max(-dmax, want[i] - last_[i]));
    if (std::abs(want[i] - last_[i]) > dmax) saturated_ = true;
    cmd[i] = last_[i] + d;
  }
  last_ = cmd;
  return cmd;
}

TorsoMapper::TorsoMapper(double lower, double upper, double max_vel)
    : lower_(lower), upper_(upper), max_vel_(max_vel) {
  require(std::isfinite(lower) && std::isfinite(upper) && lower <= upper,
          "TorsoMapper needs finite lower <= upper");
  require(std::isfinite(max_vel) && max_vel > 0, "TorsoMapper max_vel must be a finite positive number");
}

double TorsoMapper::step(double current, double delta, double dt) const {
  require(std::isfinite(current), "torso current position must be finite");
  require(std::isfinite(delta), "torso delta must be finite");
  require_positive_dt(dt);
  const double dmax = max_vel_ * dt;
  const double d = std::min(dmax, std::max(-dmax, delta));
  const double c = std::min(upper_, std::max(lower_, current));
  // A torso outside its range may only move back toward it.
  double target = std::min(upper_, std::max(lower_, current + d));
  if (current > upper_ || current < lower_) target = std::abs(c - current) <= dmax ? c : current + (c > current ? dmax : -dmax);
  return target;
}

}  // namespace telemoma
