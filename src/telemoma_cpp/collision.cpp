#include "collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "errors.hpp"

namespace telemoma {

void closest_segment_points(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2, Vec3& c1, Vec3& c2) {
  // Ericson, Real-Time Collision Detection, 5.1.9.
  const double eps = 1e-14;
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  auto clamp01 = [](double x) { return x < 0 ? 0.0 : (x > 1 ? 1.0 : x); };
  if (a <= eps && e <= eps) {
    s = t = 0.0;
  } else if (a <= eps) {
    t = clamp01(f / e);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      s = clamp01(-c / a);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > eps ? clamp01((b * f - c * e) / denom) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = clamp01(-c / a);
      } else if (t > 1) {
        t = 1;
        s = clamp01((b - c) / a);
      }
    }
  }
  c1 = p1 + d1 * s;
  c2 = p2 + d2 * t;
}

SelfCollision::SelfCollision(TreePtr tree, ModelPtr chain, const CollisionSpec& spec)
    : tree_(std::move(tree)), chain_(std::move(chain)), spec_(spec) {
  require(tree_ && chain_, "SelfCollision needs a tree and a chain");
  require(std::isfinite(spec_.margin) && spec_.margin >= 0, "collision margin must be >= 0");
  require(std::isfinite(spec_.influence) && spec_.influence > 0, "collision influence must be > 0");
  const TreeModel& t = *tree_;
  const Model& m = *chain_;
  root_link_ = t.link(m.base);
  anchor_link_.assign(m.joints.size(), -1);
  for (size_t i = 0; i < m.joints.size(); ++i) {
    auto it = t.link_index.find(m.joints[i].child);
    if (it != t.link_index.end()) anchor_link_[i] = it->second;
  }
  const int frame_of_root = m.virtual_base ? 2 : -1;  // a virtual base carries the chain's base link
  for (size_t s = 0; s < spec_.shapes.size(); ++s) {
    const CollisionShape& sh = spec_.shapes[s];
    require(sh.a.allFinite() && sh.b.allFinite() && std::isfinite(sh.radius) && sh.radius >= 0,
            "collision shape of link '" + sh.link + "' must have finite points and a radius >= 0");
    Body b;
    b.shape = static_cast<int>(s);
    b.link = t.link(sh.link);
    b.anchor = frame_of_root;
    // Deepest chain joint whose child link is an ancestor of (or is) the body's link.
    for (int l = b.link; l >= 0;) {
      int found = -1;
      for (size_t i = 0; i < anchor_link_.size(); ++i)
        if (anchor_link_[i] == l) found = static_cast<int>(i);
      if (found >= 0) {
        b.anchor = found;
        break;
      }
      if (l == root_link_) break;
      const int pj = t.links[l].parent_joint;
      l = pj < 0 ? -1 : t.link(t.joints[pj].parent);
    }
    b.a = sh.a;
    b.b = sh.b;
    bodies_.push_back(b);
  }
  std::vector<int> placed{root_link_};  // what update() reads: the root, each body's link and anchor link
  for (const Body& b : bodies_) {
    placed.push_back(b.link);
    if (b.anchor >= 0 && anchor_link_[b.anchor] >= 0) placed.push_back(anchor_link_[b.anchor]);
  }
  fk_joints_ = t.joints_to(placed);
  for (const auto& pr : spec_.pairs) {
    const int l1 = t.link(pr.first), l2 = t.link(pr.second);
    for (size_t i = 0; i < bodies_.size(); ++i) {
      if (bodies_[i].link != l1) continue;
      for (size_t j = 0; j < bodies_.size(); ++j) {
        if (bodies_[j].link != l2 || i == j) continue;
        // Only pairs this chain can move relative to each other.
        if (bodies_[i].anchor == bodies_[j].anchor) continue;
        if (bodies_[i].anchor < 0 && bodies_[j].anchor < 0) continue;
        pairs_.push_back({static_cast<int>(i), static_cast<int>(j)});
      }
    }
  }
  q_tree_.assign(t.joints.size(), std::numeric_limits<double>::quiet_NaN());
  update();
}

void SelfCollision::set_position(int tree_joint, double value) {
  require(tree_joint >= 0 && tree_joint < static_cast<int>(q_tree_.size()), "tree joint index out of range");
  require(std::isfinite(value), "joint position must be finite");
  q_tree_[tree_joint] = value;
}

void SelfCollision::update() {
  const TreeModel& t = *tree_;
  q_full_ = q_tree_;  // same size: no allocation after the first call
  t.complete(q_full_);
  t.link_poses_along(fk_joints_, q_full_, link_R_, link_p_);
  const Mat3 Rr = link_R_[root_link_];
  const Vec3 pr = link_p_[root_link_];
  for (Body& b : bodies_) {
    const CollisionShape& sh = spec_.shapes[b.shape];
    // anchor frame in the tree: the chain joint's child link, or the chain's base link
    const int al = b.anchor >= 0 && anchor_link_[b.anchor] >= 0 ? anchor_link_[b.anchor] : root_link_;
    const Mat3 Ra = al == root_link_ ? Rr : link_R_[al];
    const Vec3 pa = al == root_link_ ? pr : link_p_[al];
    const Mat3& Rl = link_R_[b.link];
    const Vec3& pl = link_p_[b.link];
    b.a = Ra.transpose() * (pl + Rl * sh.a - pa);
    b.b = Ra.transpose() * (pl + Rl * sh.b - pa);
    b.half = 0.5 * (b.b - b.a).norm();
  }
}

CollisionWork SelfCollision::make_work() const {
  CollisionWork w;
  const size_t n = bodies_.size();
  w.a.assign(n, Vec3::Zero());
  w.b.assign(n, Vec3::Zero());
  w.c.assign(n, Vec3::Zero());
  w.R.assign(n, 0.0);
  return w;
}

void SelfCollision::place_all(const Data& data, CollisionWork& w) const {
  // (no std::string built on the hot path: require() would allocate its message)
  if (w.a.size() != bodies_.size()) throw std::invalid_argument("CollisionWork was not made by this SelfCollision");
  for (size_t i = 0; i < bodies_.size(); ++i) {
    const Body& b = bodies_[i];
    place(b, data, w.a[i], w.b[i]);
    w.c[i] = 0.5 * (w.a[i] + w.b[i]);
    w.R[i] = b.half + spec_.shapes[b.shape].radius;
  }
}

double SelfCollision::pair_distance_placed(const Pair& pr, const CollisionWork& w, Vec3& c1, Vec3& c2) const {
  closest_segment_points(w.a[pr.b1], w.b[pr.b1], w.a[pr.b2], w.b[pr.b2], c1, c2);
  return (c1 - c2).norm() - spec_.shapes[bodies_[pr.b1].shape].radius - spec_.shapes[bodies_[pr.b2].shape].radius;
}

int SelfCollision::insert_row(const Data& data, int i, double d, const Vec3& c1, const Vec3& c2, const Vec3& mid1,
                              const Vec3& mid2, CollisionRow* out, int k, int max_rows) const {
  const int n = chain_->dof;
  int pos = k;
  while (pos > 0 && out[pos - 1].distance > d) --pos;
  if (pos >= max_rows) return k;
  const int last = std::min(k, max_rows - 1);
  for (int s = last; s > pos; --s) out[s] = out[s - 1];
  if (k < max_rows) ++k;
  CollisionRow& r = out[pos];
  r.distance = d;
  r.pair = i;
  r.grad.head(n).setZero();
  Vec3 nrm = c1 - c2;
  const double len = nrm.norm();
  if (len > 1e-9) {
    nrm /= len;
  } else {  // segments intersect: push apart along the line between the two bodies' midpoints
    nrm = mid1 - mid2;
    nrm = nrm.norm() > 1e-9 ? Vec3(nrm.normalized()) : Vec3::UnitZ();
  }
  add_grad(bodies_[pairs_[i].b1], data, c1, nrm, 1.0, r.grad.data());
  add_grad(bodies_[pairs_[i].b2], data, c2, nrm, -1.0, r.grad.data());
  return k;
}

int SelfCollision::rows(const Data& data, CollisionWork& w, double below, CollisionRow* out, int max_rows) const {
  place_all(data, w);
  int k = 0;
  for (size_t i = 0; i < pairs_.size(); ++i) {
    const Pair& pr = pairs_[i];
    // broad phase: the bounding spheres' distance is a lower bound of the surface distance
    if ((w.c[pr.b1] - w.c[pr.b2]).norm() - w.R[pr.b1] - w.R[pr.b2] >= below) {
      ++w.culled;
      continue;
    }
    ++w.narrow;
    Vec3 c1, c2;
    const double d = pair_distance_placed(pr, w, c1, c2);
    if (!(d < below) || max_rows <= 0) continue;
    k = insert_row(data, static_cast<int>(i), d, c1, c2, w.c[pr.b1], w.c[pr.b2], out, k, max_rows);
  }
  return k;
}

double SelfCollision::min_distance(const Data& data, CollisionWork& w, int* min_pair) const {
  place_all(data, w);
  double dmin = std::numeric_limits<double>::infinity();
  int pmin = -1;
  Vec3 c1, c2;
  if (w.hint >= 0 && w.hint < static_cast<int>(pairs_.size())) {
    dmin = pair_distance_placed(pairs_[w.hint], w, c1, c2);
    pmin = w.hint;
    ++w.narrow;
  }
  for (size_t i = 0; i < pairs_.size(); ++i) {
    if (static_cast<int>(i) == w.hint) continue;
    const Pair& pr = pairs_[i];
    if ((w.c[pr.b1] - w.c[pr.b2]).norm() - w.R[pr.b1] - w.R[pr.b2] >= dmin) {
      ++w.culled;
      continue;
    }
    ++w.narrow;
    const double d = pair_distance_placed(pr, w, c1, c2);
    if (d < dmin) {
      dmin = d;
      pmin = static_cast<int>(i);
    }
  }
  w.hint = pmin;
  if (min_pair) *min_pair = pmin;
  return dmin;
}

void SelfCollision::place(const Body& body, const Data& data, Vec3& a, Vec3& b) const {
  if (body.anchor < 0) {
    a = body.a;
    b = body.b;
    return;
  }
  const Mat3& R = data.frame_R[body.anchor];
  const Vec3& p = data.frame_p[body.anchor];
  a = p + R * body.a;
  b = p + R * body.b;
}

// g += sign * d(n . point)/dq for a point fixed to body's anchor (n held constant).
void SelfCollision::add_grad(const Body& body, const Data& data, const Vec3& point, const Vec3& n, double sign,
                             double* g) const {
  const Model& m = *chain_;
  for (int j = 0; j <= body.anchor; ++j) {
    const JointModel& jm = m.joints[j];
    const Vec3& ax = data.axis_w[j];
    double v;
    if (jm.type == JointType::Revolute) v = n.dot(ax.cross(point - data.pos_w[j]));
    else v = n.dot(ax);
    g[jm.var] += sign * jm.multiplier * v;
  }
}

double SelfCollision::pair_distance(const Pair& pr, const Data& data, Vec3& c1, Vec3& c2) const {
  const Body& b1 = bodies_[pr.b1];
  const Body& b2 = bodies_[pr.b2];
  Vec3 a1, e1, a2, e2;
  place(b1, data, a1, e1);
  place(b2, data, a2, e2);
  closest_segment_points(a1, e1, a2, e2, c1, c2);
  return (c1 - c2).norm() - spec_.shapes[b1.shape].radius - spec_.shapes[b2.shape].radius;
}

int SelfCollision::rows(const Data& data, double below, CollisionRow* out, int max_rows, double* min_distance,
                        int* min_pair) const {
  int k = 0;
  double dmin = std::numeric_limits<double>::infinity();
  int pmin = -1;
  for (size_t i = 0; i < pairs_.size(); ++i) {
    Vec3 c1, c2;
    const double d = pair_distance(pairs_[i], data, c1, c2);
    if (d < dmin) {
      dmin = d;
      pmin = static_cast<int>(i);
    }
    if (!(d < below) || max_rows <= 0) continue;
    Vec3 a1, e1, a2, e2;  // the midpoints give the normal when the segments intersect
    place(bodies_[pairs_[i].b1], data, a1, e1);
    place(bodies_[pairs_[i].b2], data, a2, e2);
    k = insert_row(data, static_cast<int>(i), d, c1, c2, 0.5 * (a1 + e1), 0.5 * (a2 + e2), out, k, max_rows);
  }
  if (min_distance) *min_distance = dmin;
  if (min_pair) *min_pair = pmin;
  return k;
}

double SelfCollision::min_distance(const Data& data, int* min_pair) const {
  double d;
  rows(data, -std::numeric_limits<double>::infinity(), nullptr, 0, &d, min_pair);
  return d;
}

double SelfCollision::closest_points(const Data& data, int i, Vec3& c1, Vec3& c2) const {
  require(i >= 0 && i < static_cast<int>(pairs_.size()), "pair index out of range");
  return pair_distance(pairs_[i], data, c1, c2);
}

std::pair<std::string, std::string> SelfCollision::pair_links(int i) const {
  require(i >= 0 && i < static_cast<int>(pairs_.size()), "pair index out of range");
  return {spec_.shapes[bodies_[pairs_[i].b1].shape].link, spec_.shapes[bodies_[pairs_[i].b2].shape].link};
}

int SelfCollision::anchor_of_pair_body(int i, int which) const {
  require(i >= 0 && i < static_cast<int>(pairs_.size()), "pair index out of range");
  return bodies_[which == 0 ? pairs_[i].b1 : pairs_[i].b2].anchor;
}

TreeCollision::TreeCollision(TreePtr tree, const CollisionSpec& spec) : tree_(std::move(tree)), spec_(spec) {
  require(tree_ != nullptr, "TreeCollision needs a tree");
  for (const auto& sh : spec_.shapes) {
    require(sh.a.allFinite() && sh.b.allFinite() && std::isfinite(sh.radius) && sh.radius >= 0,
            "collision shape of link '" + sh.link + "' must have finite points and a radius >= 0");
    link_of_shape_.push_back(tree_->link(sh.link));
  }
  for (const auto& pr : spec_.pairs) {
    const int l1 = tree_->link(pr.first), l2 = tree_->link(pr.second);
    for (size_t i = 0; i < link_of_shape_.size(); ++i)
      for (size_t j = 0; j < link_of_shape_.size(); ++j)
        if (i != j && link_of_shape_[i] == l1 && link_of_shape_[j] == l2)
          pairs_.push_back({static_cast<int>(i), static_cast<int>(j)});
  }
}

double TreeCollision::min_distance(const std::vector<double>& q, int* min_pair) {
  require(q.size() == tree_->joints.size(), "one position per URDF joint expected");
  q_ = q;
  tree_->complete(q_);
  tree_->link_poses(q_, R_, p_);
  double dmin = std::numeric_limits<double>::infinity();
  int pmin = -1;
  for (size_t k = 0; k < pairs_.size(); ++k) {
    const CollisionShape& s1 = spec_.shapes[pairs_[k].first];
    const CollisionShape& s2 = spec_.shapes[pairs_[k].second];
    const int l1 = link_of_shape_[pairs_[k].first], l2 = link_of_shape_[pairs_[k].second];
    Vec3 c1, c2;
    closest_segment_points(p_[l1] + R_[l1] * s1.a, p_[l1] + R_[l1] * s1.b, p_[l2] + R_[l2] * s2.a,
                           p_[l2] + R_[l2] * s2.b, c1, c2);
    const double d = (c1 - c2).norm() - s1.radius - s2.radius;
    if (d < dmin) {
      dmin = d;
      pmin = static_cast<int>(k);
    }
  }
  if (min_pair) *min_pair = pmin;
  return dmin;
}

std::pair<std::string, std::string> TreeCollision::pair_links(int i) const {
  require(i >= 0 && i < static_cast<int>(pairs_.size()), "pair index out of range");
  return {spec_.shapes[pairs_[i].first].link, spec_.shapes[pairs_[i].second].link};
}

}  // namespace telemoma
