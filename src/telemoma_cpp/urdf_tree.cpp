#include "urdf_tree.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "errors.hpp"
#include "urdf_reader.hpp"

namespace telemoma {

namespace {
Mat3 rot_of(const urdf::Rotation& r) { return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix(); }
Vec3 vec_of(const urdf::Vector3& v) { return Vec3(v.x, v.y, v.z); }

const char* type_name(int t) {
  switch (t) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}
}  // namespace

int TreeModel::link(const std::string& name) const {
  auto it = link_index.find(name);
  if (it == link_index.end()) throw std::invalid_argument("unknown link '" + name + "' in the URDF '" + robot_name + "'");
  return it->second;
}

int TreeModel::joint(const std::string& name) const {
  auto it = joint_index.find(name);
  if (it == joint_index.end()) throw std::invalid_argument("unknown joint '" + name + "' in the URDF '" + robot_name + "'");
  return it->second;
}

void TreeModel::complete(std::vector<double>& q) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (q.size() != joints.size()) q.assign(joints.size(), nan);
  for (size_t i = 0; i < joints.size(); ++i) {
    const TreeJoint& j = joints[i];
    if (!j.movable()) {
      q[i] = j.fixed_revolute ? j.hard_lower : 0.0;  // zero-range revolute: its fixed angle
      continue;
    }
    if (!j.mimic.empty() || std::isfinite(q[i])) continue;
    q[i] = std::min(std::max(0.0, j.lower), j.upper);
  }
  for (int pass = 0; pass < 16; ++pass) {  // mimic chains
    bool changed = false;
    for (size_t i = 0; i < joints.size(); ++i) {
      const TreeJoint& j = joints[i];
      if (j.mimic.empty() || !j.movable()) continue;
      const double v = j.multiplier * q[j.mimic_joint] + j.offset;
      if (!(q[i] == v)) {
        q[i] = v;
        changed = true;
      }
    }
    if (!changed) break;
  }
}

void TreeModel::link_poses(const std::vector<double>& q, std::vector<Mat3>& R, std::vector<Vec3>& p) const {
  link_poses_along(order, q, R, p);
}

std::vector<int> TreeModel::joints_to(const std::vector<int>& wanted) const {
  std::vector<char> need(joints.size(), 0);
  for (int l : wanted)
    for (int j = links.at(static_cast<size_t>(l)).parent_joint; j >= 0; j = links[joints[j].parent_link].parent_joint)
      need[j] = 1;
  std::vector<int> out;
  for (int ji : order)
    if (need[ji]) out.push_back(ji);
  return out;
}

void TreeModel::link_poses_along(const std::vector<int>& along, const std::vector<double>& q, std::vector<Mat3>& R,
                                 std::vector<Vec3>& p) const {
  R.resize(links.size());
  p.resize(links.size());
  R[root_link].setIdentity();
  p[root_link].setZero();
  for (int ji : along) {
    const TreeJoint& j = joints[ji];
    const int pi = j.parent_link, ci = j.child_link;
    Mat3 Rj = R[pi] * j.R;
    Vec3 pj = p[pi] + R[pi] * j.t;
    const double v = q[ji];
    if (j.type == TreeJointType::Revolute || j.type == TreeJointType::Continuous) {
      Rj = Rj * Eigen::AngleAxisd(v, j.axis).toRotationMatrix();
    } else if (j.type == TreeJointType::Prismatic) {
      pj += Rj * (j.axis * v);
    } else if (j.fixed_revolute && v != 0.0) {
      Rj = Rj * Eigen::AngleAxisd(v, j.axis).toRotationMatrix();
    }
    R[ci] = Rj;
    p[ci] = pj;
  }
}

TreePtr build_tree(const std::string& urdf_xml, bool soft_limits) {
  urdf::ModelInterfaceSharedPtr um = parse_urdf(urdf_xml);
  auto tree = std::make_shared<TreeModel>();
  TreeModel& t = *tree;
  t.robot_name = um->getName();
  require(um->getRoot() != nullptr, "URDF '" + t.robot_name + "' has no root link");
  t.root = um->getRoot()->name;
  std::vector<std::string> link_names;
  for (const auto& kv : um->links_) link_names.push_back(kv.first);
  std::sort(link_names.begin(), link_names.end());
  for (const auto& n : link_names) {
    TreeLink l;
    l.name = n;
    const urdf::Link& ul = *um->links_.at(n);
    for (const auto& c : ul.collision_array) {
      if (!c || !c->geometry) continue;
      TreePrimitive pr;
      pr.R = rot_of(c->origin.rotation);
      pr.t = vec_of(c->origin.position);
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& b = static_cast<const urdf::Box&>(*c->geometry);
          pr.kind = "box";
          pr.size = vec_of(b.dim);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cy = static_cast<const urdf::Cylinder&>(*c->geometry);
          pr.kind = "cylinder";
          pr.size = Vec3(cy.radius, cy.length, 0);
          break;
        }
        case urdf::Geometry::SPHERE: {
          pr.kind = "sphere";
          pr.size = Vec3(static_cast<const urdf::Sphere&>(*c->geometry).radius, 0, 0);
          break;
        }
        default:
          pr.kind = "mesh";
      }
      l.collision.push_back(pr);
    }
    t.link_index[n] = static_cast<int>(t.links.size());
    t.links.push_back(l);
  }
  // Joints in the URDF's order is not kept by urdfdom (a map): sort by name for a stable order.
  std::vector<std::string> joint_names;
  for (const auto& kv : um->joints_) joint_names.push_back(kv.first);
  std::sort(joint_names.begin(), joint_names.end());
  const double inf = std::numeric_limits<double>::infinity();
  for (const auto& n : joint_names) {
    const urdf::Joint& uj = *um->joints_.at(n);
    TreeJoint j;
    j.name = n;
    j.parent = uj.parent_link_name;
    j.child = uj.child_link_name;
    j.urdf_type = type_name(uj.type);
    j.R = rot_of(uj.parent_to_joint_origin_transform.rotation);
    j.t = vec_of(uj.parent_to_joint_origin_transform.position);
    Vec3 a = vec_of(uj.axis);
    j.axis = a.norm() > 1e-12 ? Vec3(a.normalized()) : Vec3::UnitX();
    j.lower = j.hard_lower = -inf;
    j.upper = j.hard_upper = inf;
    j.velocity = j.effort = inf;
    if (uj.limits) {
      if (uj.limits->velocity > 0) j.velocity = uj.limits->velocity;
      if (uj.limits->effort > 0) j.effort = uj.limits->effort;
    }
    if (uj.safety && uj.safety->soft_lower_limit < uj.safety->soft_upper_limit) {
      j.has_soft_limits = true;
      j.soft_lower = uj.safety->soft_lower_limit;
      j.soft_upper = uj.safety->soft_upper_limit;
    }
    switch (uj.type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::PRISMATIC:
        require(uj.limits != nullptr, "joint '" + n + "': " + j.urdf_type + " joint without <limit>");
        j.hard_lower = uj.limits->lower;
        j.hard_upper = uj.limits->upper;
        require(j.hard_lower <= j.hard_upper, "joint '" + n + "' has lower limit above upper limit");
        joint_position_limits(uj, soft_limits, j.lower, j.upper);
        if (uj.type == urdf::Joint::REVOLUTE && j.hard_upper - j.hard_lower <= 0.0) j.type = TreeJointType::Fixed;
        else j.type = uj.type == urdf::Joint::REVOLUTE ? TreeJointType::Revolute : TreeJointType::Prismatic;
        break;
      case urdf::Joint::CONTINUOUS:
        j.type = TreeJointType::Continuous;
        break;
      default:
        j.type = TreeJointType::Fixed;
    }
    if (uj.mimic && j.movable()) {
      j.mimic = uj.mimic->joint_name;
      j.multiplier = uj.mimic->multiplier;
      j.offset = uj.mimic->offset;
      require(um->joints_.count(j.mimic), "joint '" + n + "' mimics unknown joint '" + j.mimic + "'");
    }
    t.joint_index[n] = static_cast<int>(t.joints.size());
    t.joints.push_back(j);
  }
  t.root_link = t.link_index.at(t.root);
  for (size_t i = 0; i < t.joints.size(); ++i) {
    TreeJoint& j = t.joints[i];
    j.parent_link = t.link_index.at(j.parent);
    j.child_link = t.link_index.at(j.child);
    j.fixed_revolute = !j.movable() && j.urdf_type == "revolute";
    t.links[j.child_link].parent_joint = static_cast<int>(i);
    t.links[j.parent_link].child_joints.push_back(static_cast<int>(i));
  }
  // Breadth-first order from the root.
  std::vector<int> frontier{t.link_index.at(t.root)};
  while (!frontier.empty()) {
    std::vector<int> next;
    for (int li : frontier)
      for (int ji : t.links[li].child_joints) {
        t.order.push_back(ji);
        next.push_back(t.link_index.at(t.joints[ji].child));
      }
    frontier.swap(next);
  }
  for (size_t i = 0; i < t.joints.size(); ++i) {
    TreeJoint& j = t.joints[i];
    if (j.mimic.empty()) continue;
    j.mimic_joint = t.joint_index.at(j.mimic);
    if (!t.joints[j.mimic_joint].movable())
      throw std::invalid_argument("joint '" + t.joints[i].name + "' mimics the fixed joint '" + j.mimic + "'");
  }
  return tree;
}

}  // namespace telemoma
