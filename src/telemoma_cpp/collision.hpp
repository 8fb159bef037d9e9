// Self-collision model for the tracking IK: capsules (spheres = zero-length capsules) attached to links,
// a list of link pairs to keep apart, distances and their gradients w.r.t. a chain's variables.
// Bodies that move with the chain are placed from the chain's FK each tick; the others (the other arm,
// torso, base, head) are placed from the whole joint tree at the positions last given to set_positions().
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "model.hpp"
#include "urdf_tree.hpp"

namespace telemoma {

struct CollisionShape {
  std::string link;
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();  // segment end points in the link frame (a == b: sphere)
  double radius = 0.0;
};

struct CollisionSpec {
  std::vector<CollisionShape> shapes;
  std::vector<std::pair<std::string, std::string>> pairs;  // link pairs to check
  double margin = 0.03;     // m, minimum distance the IK keeps between the surfaces of a checked pair
  double influence = 0.05;  // m beyond the margin within which a pair enters the IK as a constraint
};

// Closest points of segments [p1, q1] and [p2, q2].
void closest_segment_points(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2, Vec3& c1, Vec3& c2);

constexpr int kMaxCollisionRows = 6;  // constraints the IK takes per tick (the nearest pairs)

struct CollisionRow {
  double distance = 0.0;              // surface distance (negative: penetration)
  Eigen::Matrix<double, kMaxDof, 1> grad;  // d distance / d q (first dof entries)
  int pair = -1;
};

// Per-caller scratch of SelfCollision's fast path (make_work() sizes it; then no allocation): every body
// placed once per query in the chain base frame, with its bounding sphere (broad phase).
struct CollisionWork {
  std::vector<Vec3> a, b, c;  // segment end points and midpoint per body
  std::vector<double> R;      // bounding-sphere radius per body (half length + capsule radius)
  int hint = -1;              // nearest pair of the last min_distance() (checked first: tighter culling)
  long narrow = 0, culled = 0;  // pair tests done exactly / skipped by the bounding-sphere bound (counters)
};

class SelfCollision {
 public:
  SelfCollision(TreePtr tree, ModelPtr chain, const CollisionSpec& spec);

  // Tree joint positions (radians / metres) for joints outside the chain; call update() after.
  void set_position(int tree_joint, double value);
  void update();  // re-place the bodies (mimics resolved); no allocation after the first call

  // After forward(model, q, data): rows for the checked pairs nearer than `below`, nearest first (at
  // most max_rows); returns their number. min_distance/min_pair: the nearest of all checked pairs.
  int rows(const Data& data, double below, CollisionRow* out, int max_rows, double* min_distance, int* min_pair) const;
  double min_distance(const Data& data, int* min_pair) const;
  // The same with the broad phase: bodies placed once into `work`, a pair whose bounding spheres are
  // farther apart than `below` (rows) or than the nearest pair found so far (min_distance) is skipped.
  CollisionWork make_work() const;
  int rows(const Data& data, CollisionWork& work, double below, CollisionRow* out, int max_rows) const;
  double min_distance(const Data& data, CollisionWork& work, int* min_pair) const;
  // Closest points (chain base frame) of pair i; returns the surface distance.
  double closest_points(const Data& data, int i, Vec3& c1, Vec3& c2) const;

  const CollisionSpec& spec() const { return spec_; }
  const TreeModel& tree() const { return *tree_; }
  const Model& chain() const { return *chain_; }
  int num_pairs() const { return static_cast<int>(pairs_.size()); }
  std::pair<std::string, std::string> pair_links(int i) const;
  int anchor_of_pair_body(int i, int which) const;
  const std::vector<double>& positions() const { return q_tree_; }

 private:
  struct Body {
    int shape;   // index into spec_.shapes
    int link;    // tree link
    int anchor;  // chain joint whose child frame carries the body, -1: the chain's root frame
    Vec3 a, b;   // end points in the anchor frame (update())
    double half = 0.0;  // half the segment length
  };
  struct Pair {
    int b1, b2;
  };
  void place(const Body& body, const Data& data, Vec3& a, Vec3& b) const;
  void add_grad(const Body& body, const Data& data, const Vec3& point, const Vec3& n, double sign, double* g) const;
  double pair_distance(const Pair& pr, const Data& data, Vec3& c1, Vec3& c2) const;
  void place_all(const Data& data, CollisionWork& w) const;
  double pair_distance_placed(const Pair& pr, const CollisionWork& w, Vec3& c1, Vec3& c2) const;
  // One candidate row (sorted insert into the nearest max_rows); returns the new count.
  int insert_row(const Data& data, int i, double d, const Vec3& c1, const Vec3& c2, const Vec3& mid1,
                 const Vec3& mid2, CollisionRow* out, int k, int max_rows) const;

  TreePtr tree_;
  ModelPtr chain_;
  CollisionSpec spec_;
  std::vector<Body> bodies_;
  std::vector<Pair> pairs_;
  std::vector<double> q_tree_, q_full_;
  std::vector<Mat3> link_R_;
  std::vector<Vec3> link_p_;
  std::vector<int> fk_joints_;  // the tree joints that place the bodies' links and anchors (update())
  std::vector<int> anchor_link_;  // tree link of each chain joint's child (-1 for virtual joints)
  int root_link_ = -1;            // tree link of the chain base
};

// The same shapes and pairs for the whole robot at given joint positions (the simulator's safe_command
// check): no chain, every checked pair.
class TreeCollision {
 public:
  TreeCollision(TreePtr tree, const CollisionSpec& spec);
  // q: one position per tree joint (NaN: 0 clamped into the limits); mimics are resolved here.
  double min_distance(const std::vector<double>& q, int* min_pair);
  std::pair<std::string, std::string> pair_links(int i) const;
  const TreeModel& tree() const { return *tree_; }
  int num_pairs() const { return static_cast<int>(pairs_.size()); }

 private:
  TreePtr tree_;
  CollisionSpec spec_;
  std::vector<int> link_of_shape_;
  std::vector<std::pair<int, int>> pairs_;  // shape indices
  std::vector<double> q_;
  std::vector<Mat3> R_;
  std::vector<Vec3> p_;
};

}  // namespace telemoma
