#include "urdf_reader.hpp"

#include <console_bridge/console.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <functional>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "errors.hpp"

namespace telemoma {
namespace {

Mat3 to_rot(const urdf::Rotation& r) {
  return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
}
Vec3 to_vec(const urdf::Vector3& v) { return Vec3(v.x, v.y, v.z); }

struct PathJoint {
  urdf::JointConstSharedPtr joint;
  std::string child;
};

// Collects urdfdom's error messages (console_bridge) during parsing, so that the exception can say
// what is wrong instead of only "could not parse"; also keeps them off stderr.
class CollectingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!errors.empty()) errors += "; ";
      errors += text;
    }
  }
  std::string errors;
};

std::string known_links_hint(const urdf::ModelInterface& model) {
  std::vector<std::string> names;
  for (const auto& kv : model.links_) names.push_back(kv.first);
  std::sort(names.begin(), names.end());
  std::ostringstream os;
  os << " (the URDF '" << model.getName() << "' has " << names.size() << " links";
  if (!names.empty()) {
    os << ", e.g. ";
    for (size_t i = 0; i < names.size() && i < 8; ++i) os << (i ? ", " : "") << names[i];
    if (names.size() > 8) os << ", ...";
  }
  os << ")";
  return os.str();
}

}  // namespace

urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& urdf_xml) {
  require(!urdf_xml.empty(), "URDF text is empty");
  urdf::ModelInterfaceSharedPtr urdf_model;
  CollectingOutputHandler handler;
  console_bridge::useOutputHandler(&handler);
  try {
    urdf_model = urdf::parseURDF(urdf_xml);
  } catch (const std::exception& e) {
    console_bridge::restorePreviousOutputHandler();
    throw std::invalid_argument(std::string("malformed URDF: ") + e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  require(urdf_model != nullptr,
          "malformed URDF: " + (handler.errors.empty() ? std::string("urdfdom could not parse it") : handler.errors));
  return urdf_model;
}

void joint_position_limits(const urdf::Joint& j, bool soft, double& lower, double& upper) {
  lower = j.limits->lower;
  upper = j.limits->upper;
  // A <safety_controller> without soft limits parses as soft_lower = soft_upper = 0: not a range.
  if (soft && j.safety && j.safety->soft_lower_limit < j.safety->soft_upper_limit) {
    lower = std::max(lower, j.safety->soft_lower_limit);
    upper = std::min(upper, j.safety->soft_upper_limit);
    if (lower > upper) lower = upper = std::min(std::max(0.5 * (lower + upper), j.limits->lower), j.limits->upper);
  }
}

Model build_model(const std::string& urdf_xml, const std::string& base, const std::string& tip,
                  const ChainOptions& options) {
  urdf::ModelInterfaceSharedPtr urdf_model = parse_urdf(urdf_xml);
  const urdf::ModelInterface& um = *urdf_model;
  require(um.getLink(base) != nullptr, "unknown base link '" + base + "'" + known_links_hint(um));
  require(um.getLink(tip) != nullptr, "unknown tip link '" + tip + "'" + known_links_hint(um));

  // Walk from the tip up to the base.
  std::vector<PathJoint> path;
  urdf::LinkConstSharedPtr link = um.getLink(tip);
  while (link->name != base) {
    urdf::JointConstSharedPtr pj = link->parent_joint;
    if (!pj)
      throw std::invalid_argument("link '" + base + "' is not an ancestor of link '" + tip +
                                  "' in the URDF '" + um.getName() + "' (no kinematic chain from base to tip)");
    path.push_back({pj, link->name});
    link = um.getLink(pj->parent_link_name);
    require(link != nullptr, "joint '" + pj->name + "' has an unknown parent link");
  }
  std::reverse(path.begin(), path.end());

  Model m;
  m.robot_name = um.getName();
  m.base = base;
  m.tip = tip;
  m.virtual_base = options.virtual_planar_base;

  std::vector<std::string> names;
  std::vector<double> lower, upper, vel, hard_lower, hard_upper;
  std::vector<char> cont;
  auto add_var = [&](const std::string& n, double lo, double hi, double v, bool c, double hlo, double hhi) {
    names.push_back(n);
    lower.push_back(lo);
    upper.push_back(hi);
    hard_lower.push_back(hlo);
    hard_upper.push_back(hhi);
    vel.push_back(v);
    cont.push_back(c ? 1 : 0);
    return static_cast<int>(names.size()) - 1;
  };
  const double inf = std::numeric_limits<double>::infinity();

  if (options.virtual_planar_base) {
    require(std::isfinite(options.base_range) && options.base_range > 0, "base_range must be positive");
    require(options.base_velocity.allFinite() && (options.base_velocity.array() > 0).all(),
            "base_velocity must be three positive numbers");
    const char* vn[3] = {"base_x", "base_y", "base_yaw"};
    for (int i = 0; i < 3; ++i) {
      JointModel jm;
      jm.name = vn[i];
      jm.child = std::string(vn[i]) + "_link";
      jm.type = i < 2 ? JointType::Prismatic : JointType::Revolute;
      jm.axis = i == 0 ? Vec3::UnitX() : (i == 1 ? Vec3::UnitY() : Vec3::UnitZ());
      jm.var = i < 2 ? add_var(vn[i], -options.base_range, options.base_range, options.base_velocity[i], false,
                               -options.base_range, options.base_range)
                     : add_var(vn[i], -inf, inf, options.base_velocity[i], true, -inf, inf);
      m.joints.push_back(jm);
    }
  }

  // Names of the movable joints on the path (to resolve mimic masters inside the chain).
  std::map<std::string, const urdf::Joint*> on_path;
  for (const auto& pj : path) on_path[pj.joint->name] = pj.joint.get();

  auto is_zero_range = [](const urdf::Joint& j) {
    return j.type == urdf::Joint::REVOLUTE && j.limits && j.limits->upper - j.limits->lower <= 0.0;
  };
  auto is_moving = [&](const urdf::Joint& j) {
    return (j.type == urdf::Joint::REVOLUTE && !is_zero_range(j)) || j.type == urdf::Joint::CONTINUOUS ||
           j.type == urdf::Joint::PRISMATIC;
  };

  // First pass: variables for the independent joints (and for mimic joints whose master is not in the chain).
  std::map<std::string, int> var_of;
  for (const auto& pj : path) {
    const urdf::Joint& j = *pj.joint;
    if (j.type == urdf::Joint::FLOATING || j.type == urdf::Joint::PLANAR)
      throw std::invalid_argument("joint '" + j.name + "' on the chain " + base + " -> " + tip +
                                  " is floating/planar, which a serial chain cannot represent");
    if (j.type == urdf::Joint::UNKNOWN)
      throw std::invalid_argument("joint '" + j.name + "' has an unknown type");
    if (!is_moving(j)) continue;
    const bool mimic_in_chain = j.mimic && on_path.count(j.mimic->joint_name) &&
                                is_moving(*on_path[j.mimic->joint_name]);
    if (mimic_in_chain) continue;
    const bool c = j.type == urdf::Joint::CONTINUOUS;
    double lo = -inf, hi = inf, v = inf, hlo = -inf, hhi = inf;
    if (j.limits) {
      v = j.limits->velocity > 0 ? j.limits->velocity : inf;
      if (!c) {
        require(j.limits->lower <= j.limits->upper, "joint '" + j.name + "' has lower limit above upper limit");
        hlo = j.limits->lower;
        hhi = j.limits->upper;
        joint_position_limits(j, options.soft_limits, lo, hi);
      }
    } else if (!c) {
      throw std::invalid_argument("joint '" + j.name + "' (" +
                                  (j.type == urdf::Joint::PRISMATIC ? "prismatic" : "revolute") +
                                  ") has no <limit> element");
    }
    require(lo <= hi, "joint '" + j.name + "' has lower limit above upper limit");
    var_of[j.name] = add_var(j.name, lo, hi, v, c, hlo, hhi);
  }
  require(static_cast<int>(names.size()) <= kMaxDof,
          "chain " + base + " -> " + tip + " has " + std::to_string(names.size()) + " joint variables; at most " +
              std::to_string(kMaxDof) + " are supported");

  // Resolve (possibly nested) mimic relations to (var, multiplier, offset).
  std::function<void(const urdf::Joint&, int&, double&, double&, int)> resolve;
  resolve = [&](const urdf::Joint& j, int& var, double& mult, double& off, int depth) {
    require(depth < 16, "mimic joints form a cycle around '" + j.name + "'");
    auto it = var_of.find(j.name);
    if (it != var_of.end()) {
      var = it->second;
      mult = 1.0;
      off = 0.0;
      return;
    }
    const urdf::Joint& master = *on_path.at(j.mimic->joint_name);
    int mv;
    double mm, mo;
    resolve(master, mv, mm, mo, depth + 1);
    var = mv;
    mult = j.mimic->multiplier * mm;
    off = j.mimic->multiplier * mo + j.mimic->offset;
  };

  // Second pass: build the moving joints, folding fixed transforms into the next placement.
  Mat3 accR = Mat3::Identity();
  Vec3 acct = Vec3::Zero();
  for (const auto& pj : path) {
    const urdf::Joint& j = *pj.joint;
    const Mat3 oR = to_rot(j.parent_to_joint_origin_transform.rotation);
    const Vec3 ot = to_vec(j.parent_to_joint_origin_transform.position);
    acct = acct + accR * ot;
    accR = accR * oR;
    if (!is_moving(j)) {
      if (is_zero_range(j) && j.limits->lower != 0.0) {
        Vec3 a = to_vec(j.axis);
        require(a.norm() > 1e-12, "joint '" + j.name + "' has a zero axis");
        accR = accR * Eigen::AngleAxisd(j.limits->lower, a.normalized()).toRotationMatrix();
      }
      continue;
    }
    JointModel jm;
    jm.name = j.name;
    jm.child = pj.child;
    jm.type = j.type == urdf::Joint::PRISMATIC ? JointType::Prismatic : JointType::Revolute;
    jm.R = accR;
    jm.t = acct;
    Vec3 a = to_vec(j.axis);
    require(a.allFinite() && a.norm() > 1e-12, "joint '" + j.name + "' has a zero or invalid axis");
    jm.axis = a.normalized();
    resolve(j, jm.var, jm.multiplier, jm.offset, 0);
    m.joints.push_back(jm);
    accR.setIdentity();
    acct.setZero();
  }
  m.tip_R = accR;
  m.tip_t = acct;

  m.dof = static_cast<int>(names.size());
  m.names = names;
  m.lower = Eigen::Map<Eigen::VectorXd>(lower.data(), m.dof);
  m.upper = Eigen::Map<Eigen::VectorXd>(upper.data(), m.dof);
  m.velocity = Eigen::Map<Eigen::VectorXd>(vel.data(), m.dof);
  m.hard_lower = Eigen::Map<Eigen::VectorXd>(hard_lower.data(), m.dof);
  m.hard_upper = Eigen::Map<Eigen::VectorXd>(hard_upper.data(), m.dof);
  m.continuous = cont;
  m.has_mimic.assign(m.dof, 0);
  for (const auto& jm : m.joints)
    if (jm.multiplier != 1.0 || jm.offset != 0.0 || m.names[jm.var] != jm.name) m.has_mimic[jm.var] = 1;
  return m;
}

}  // namespace telemoma
