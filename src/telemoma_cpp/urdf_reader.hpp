// URDF text -> Model for the path base -> tip (urdfdom parser; kdl_parser is not used).
#pragma once

#include <string>

#include "model.hpp"

namespace telemoma {

struct ChainOptions {
  bool virtual_planar_base = false;
  double base_range = 2.0;                // +- m for base_x / base_y
  Vec3 base_velocity = Vec3(0.3, 0.3, 1.0);  // m/s, m/s, rad/s
};

// Throws std::invalid_argument on malformed URDF, unknown links, a tip that is not below the base,
// unsupported joint types on the path, or more than kMaxDof variables.
Model build_model(const std::string& urdf_xml, const std::string& base, const std::string& tip,
                  const ChainOptions& options = ChainOptions());

}  // namespace telemoma
