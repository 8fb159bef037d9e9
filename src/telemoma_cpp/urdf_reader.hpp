// URDF text -> Model for the path base -> tip (urdfdom parser; kdl_parser is not used).
#pragma once

#include <string>
#include <urdf_model/model.h>
#include <urdf_world/types.h>

#include "model.hpp"

namespace telemoma {

struct ChainOptions {
  // Take <safety_controller> soft_lower_limit / soft_upper_limit where present (as TRAC-IK's and
  // MoveIt's loaders do): the limits the robot's controllers enforce.
  bool soft_limits = true;
  bool virtual_planar_base = false;
  double base_range = 2.0;                // +- m for base_x / base_y
  Vec3 base_velocity = Vec3(0.3, 0.3, 1.0);  // m/s, m/s, rad/s
};

// Throws std::invalid_argument on malformed URDF, unknown links, a tip that is not below the base,
// unsupported joint types on the path, or more than kMaxDof variables.
// Parses URDF text with urdfdom; urdfdom's error messages become the exception text.
urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& urdf_xml);

// Position limits of a bounded joint: <limit>, narrowed by the soft limits when `soft` and present.
void joint_position_limits(const urdf::Joint& j, bool soft, double& lower, double& upper);

Model build_model(const std::string& urdf_xml, const std::string& base, const std::string& tip,
                  const ChainOptions& options = ChainOptions());

}  // namespace telemoma
