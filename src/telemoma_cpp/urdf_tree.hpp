// The whole joint tree of a URDF (every link and joint, limits with soft limits, collision primitives)
// and forward kinematics of every link: what the simulator, the joint limits of parts without a chain
// and the self-collision model read, from one parser (urdfdom).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "model.hpp"

namespace telemoma {

enum class TreeJointType { Fixed, Revolute, Continuous, Prismatic };

struct TreeJoint {
  std::string name, parent, child;
  TreeJointType type = TreeJointType::Fixed;  // floating/planar and zero-range revolute joints read as fixed
  std::string urdf_type;                       // the type as written in the URDF
  Mat3 R = Mat3::Identity();                   // origin (parent link -> joint frame)
  Vec3 t = Vec3::Zero();
  Vec3 axis = Vec3::UnitX();
  double lower = 0, upper = 0;            // effective: soft limits where present (-inf/inf: continuous)
  double hard_lower = 0, hard_upper = 0;  // <limit>
  bool has_soft_limits = false;
  double soft_lower = 0, soft_upper = 0;
  double velocity = 0, effort = 0;  // inf when not given
  std::string mimic;                // master joint ("" = none)
  double multiplier = 1.0, offset = 0.0;
  // Indices resolved once by build_tree (the per-tick FK looks nothing up by name)
  int parent_link = -1, child_link = -1, mimic_joint = -1;
  bool fixed_revolute = false;  // a zero-range revolute joint: a fixed rotation by its position
  bool movable() const { return type != TreeJointType::Fixed; }
};

// A collision primitive of a link, in the link frame. kind: "box" (size), "cylinder" (radius, length along
// z), "sphere" (radius), "mesh" (not used for distances).
struct TreePrimitive {
  std::string kind;
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  Vec3 size = Vec3::Zero();  // box: edge lengths; cylinder: (radius, length, 0); sphere: (radius, 0, 0)
};

struct TreeLink {
  std::string name;
  int parent_joint = -1;  // index into joints (-1: the root)
  std::vector<int> child_joints;
  std::vector<TreePrimitive> collision;
};

struct TreeModel {
  std::string robot_name, root;
  std::vector<TreeLink> links;
  std::vector<TreeJoint> joints;  // in document order
  std::map<std::string, int> link_index, joint_index;
  std::vector<int> order;  // joints in parent-before-child order
  int root_link = -1;

  int link(const std::string& name) const;   // throws invalid_argument naming the link
  int joint(const std::string& name) const;  // throws invalid_argument naming the joint
  // Position of every joint (index = joints) from values of the movable, non-mimic ones: unset ones are
  // 0 clamped into their limits, mimics follow their master.
  void complete(std::vector<double>& q) const;
  // Pose of every link in the root frame for joint positions q (one per joint; mimics already resolved).
  void link_poses(const std::vector<double>& q, std::vector<Mat3>& R, std::vector<Vec3>& p) const;
  // The joints (in `order`) that place `links` in the root frame: link_poses_along() with them fills the
  // poses of those links (and their ancestors) only, for per-tick users that need a few links.
  std::vector<int> joints_to(const std::vector<int>& links) const;
  void link_poses_along(const std::vector<int>& joints, const std::vector<double>& q, std::vector<Mat3>& R,
                        std::vector<Vec3>& p) const;
};

using TreePtr = std::shared_ptr<const TreeModel>;

// Throws std::invalid_argument on malformed URDF.
TreePtr build_tree(const std::string& urdf_xml, bool soft_limits = true);

}  // namespace telemoma
