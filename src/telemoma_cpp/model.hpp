// Kinematic chain model (immutable after construction) and the per-call workspace (Data),
// in the spirit of pinocchio's model/data split.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace telemoma {

// Upper bound on the number of joint variables of a chain; lets the solvers use stack storage.
constexpr int kMaxDof = 32;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using VecX = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using Mat6X = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxDof>;

enum class JointType { Revolute, Prismatic };

// One moving joint of the chain. Fixed joints (and zero-range revolute joints) are folded into
// the placement of the next moving joint or into the tip placement.
struct JointModel {
  std::string name;   // URDF joint name
  std::string child;  // URDF child link name
  JointType type = JointType::Revolute;
  Mat3 R = Mat3::Identity();  // placement w.r.t. the previous moving frame (after its motion)
  Vec3 t = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();  // unit axis in the joint frame
  int var = 0;                // index of the driving variable in q
  double multiplier = 1.0;    // joint value = multiplier * q[var] + offset (mimic joints)
  double offset = 0.0;
};

struct Model {
  std::string robot_name;
  std::string base, tip;
  bool virtual_base = false;  // base_x, base_y, base_yaw prepended in front of `base`
  std::vector<JointModel> joints;
  Mat3 tip_R = Mat3::Identity();
  Vec3 tip_t = Vec3::Zero();
  int dof = 0;
  std::vector<std::string> names;  // one per variable
  Eigen::VectorXd lower, upper, velocity;  // lower/upper: the soft limits where the URDF has them
  Eigen::VectorXd hard_lower, hard_upper;  // the URDF's <limit> (equal to lower/upper without soft limits)
  std::vector<char> continuous;  // 1 where the variable has no position limits
  std::vector<char> has_mimic;   // 1 where some other joint of the chain mimics this variable

  // Nominal configuration: mid-limits, 0 for continuous joints.
  Eigen::VectorXd nominal() const;
  // Range used to draw random configurations ([-pi, pi] for continuous joints).
  double sample_lower(int i) const;
  double sample_upper(int i) const;
};

using ModelPtr = std::shared_ptr<const Model>;

// Workspace for FK/Jacobian of one chain. Not thread-safe; one per solver/thread. Sized once from the
// model; forward() and jacobian() never allocate.
struct Data {
  std::vector<Vec3> axis_w;   // joint axes in the base frame (per JointModel)
  std::vector<Vec3> pos_w;    // joint origins in the base frame
  std::vector<Mat3> frame_R;  // frame of each joint's child link (after the joint's motion), base frame
  std::vector<Vec3> frame_p;
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  explicit Data(const Model& m)
      : axis_w(m.joints.size()), pos_w(m.joints.size()), frame_R(m.joints.size()), frame_p(m.joints.size()) {}
};

// Small fast random generator (xoshiro256**) for restarts and benchmarks.
class Rng {
 public:
  explicit Rng(uint64_t seed = 0x9E3779B97F4A7C15ull);
  uint64_t next();
  double uniform(double lo, double hi) { return lo + (hi - lo) * ((next() >> 11) * 0x1.0p-53); }

 private:
  uint64_t s_[4];
};

}  // namespace telemoma
