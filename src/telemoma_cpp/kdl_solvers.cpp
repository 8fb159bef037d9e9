#include "kdl_solvers.hpp"

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

#include <chrono>
#include <cmath>

#include "errors.hpp"
#include "kinematics.hpp"

namespace telemoma {

namespace {
KDL::Frame to_frame(const Mat3& R, const Vec3& t) {
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
                    KDL::Vector(t.x(), t.y(), t.z()));
}
void from_frame(const KDL::Frame& f, Mat3& R, Vec3& p) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = f.M(r, c);
  p = Vec3(f.p.x(), f.p.y(), f.p.z());
}
inline double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

KDL::Chain to_kdl_chain(const Model& m) {
  KDL::Chain chain;
  int expected_var = 0;
  for (const auto& j : m.joints) {
    if (j.var != expected_var || j.multiplier != 1.0 || j.offset != 0.0)
      throw std::invalid_argument("chain " + m.base + " -> " + m.tip + " has the mimic joint '" + j.name +
                                  "', which a KDL chain cannot express");
    ++expected_var;
    const KDL::Frame F = to_frame(j.R, j.t);
    const KDL::Vector axis = F.M * KDL::Vector(j.axis.x(), j.axis.y(), j.axis.z());
    const KDL::Joint kj(j.name, F.p, axis, j.type == JointType::Revolute ? KDL::Joint::RotAxis : KDL::Joint::TransAxis);
    chain.addSegment(KDL::Segment(j.child, kj, F));
  }
  chain.addSegment(KDL::Segment(m.tip + "_tip", KDL::Joint(KDL::Joint::Fixed), to_frame(m.tip_R, m.tip_t)));
  return chain;
}

void kdl_forward(const Model& m, const KDL::Chain& chain, const double* q, Mat3& R, Vec3& p) {
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::JntArray jq(m.dof);
  for (int i = 0; i < m.dof; ++i) jq(i) = q[i];
  KDL::Frame f;
  if (fk.JntToCart(jq, f) < 0) throw std::runtime_error("KDL forward kinematics failed");
  from_frame(f, R, p);
}

static constexpr int kLmaSlice = 5;  // LMA iterations between two deadline checks

struct KdlIK::Impl {
  ModelPtr model;
  const Model& m;
  Kind kind;
  double tol;
  KDL::Chain chain;
  KDL::JntArray qmin, qmax, qinit, qout, dq, qcur;
  KDL::Frame f;
  KDL::Twist delta;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::ChainIkSolverVel_pinv> vik;
  std::unique_ptr<KDL::ChainIkSolverPos_NR_JL> nrjl;
  std::unique_ptr<KDL::ChainIkSolverPos_LMA> lma;
  Data data;
  Rng rng;
  Impl(ModelPtr mp, Kind k, double t, uint64_t seed)
      : model(std::move(mp)), m(*model), kind(k), tol(t), chain(to_kdl_chain(m)), qmin(m.dof), qmax(m.dof),
        qinit(m.dof), qout(m.dof), dq(m.dof), qcur(m.dof), data(m), rng(seed) {
    for (int i = 0; i < m.dof; ++i) {
      qmin(i) = m.lower[i];
      qmax(i) = m.upper[i];
    }
    fk.reset(new KDL::ChainFkSolverPos_recursive(chain));
    if (kind == Kind::NR_JL) {
      vik.reset(new KDL::ChainIkSolverVel_pinv(chain));
    } else {
      Eigen::Matrix<double, 6, 1> L = Eigen::Matrix<double, 6, 1>::Ones();
      lma.reset(new KDL::ChainIkSolverPos_LMA(chain, L, tol, kLmaSlice, 1e-15));
    }
  }
  // Accept only solutions within the limits (revolute joints may be moved by 2*pi into range) and
  // with every error component <= tol, checked with this project's FK.
  bool accept(const Mat3& Rt, const Vec3& pt, double* q) {
    for (int i = 0; i < m.dof; ++i) {
      if (!std::isfinite(q[i])) return false;
      if (m.continuous[i]) {
        q[i] = std::remainder(q[i], 2.0 * M_PI);
        continue;
      }
      if (m.joints[i].type == JointType::Revolute) {  // KDL chains have joint i == variable i
        while (q[i] > m.upper[i] + 1e-12 && q[i] - 2 * M_PI >= m.lower[i] - 1e-12) q[i] -= 2 * M_PI;
        while (q[i] < m.lower[i] - 1e-12 && q[i] + 2 * M_PI <= m.upper[i] + 1e-12) q[i] += 2 * M_PI;
      }
      if (q[i] < m.lower[i] - 1e-9 || q[i] > m.upper[i] + 1e-9) return false;
    }
    forward(m, q, data);
    return pose_error(Rt, pt, data.R, data.p).cwiseAbs().maxCoeff() <= tol * (1 + 1e-6);
  }
};

KdlIK::KdlIK(ModelPtr m, Kind kind, double tol, uint64_t seed) : impl_(new Impl(std::move(m), kind, tol, seed)) {}
KdlIK::~KdlIK() = default;

bool KdlIK::solve(const Mat3& Rt, const Vec3& pt, const double* seed, double timeout_ms, double* q_out) {
  Impl& s = *impl_;
  const int n = s.m.dof;
  const double deadline = now_s() + timeout_ms * 1e-3;
  const KDL::Frame target = to_frame(Rt, pt);
  auto restart = [&]() {
    for (int i = 0; i < n; ++i) s.qcur(i) = s.rng.uniform(s.m.sample_lower(i), s.m.sample_upper(i));
  };
  for (int i = 0; i < n; ++i) s.qcur(i) = std::min(s.m.upper[i], std::max(s.m.lower[i], seed[i]));
  if (s.kind == Kind::NR_JL) {
    // KDL's ChainIkSolverPos_NR_JL iteration (FK, twist error, pseudo-inverse velocity IK, clamp into the
    // limits), with the deadline checked every iteration and a random restart when a step stalls.
    while (now_s() <= deadline) {
      s.fk->JntToCart(s.qcur, s.f);
      s.delta = KDL::diff(s.f, target);
      for (int i = 0; i < n; ++i) q_out[i] = s.qcur(i);
      if (s.accept(Rt, pt, q_out)) return true;
      s.vik->CartToJnt(s.qcur, s.delta, s.dq);
      double moved = 0.0;
      for (int i = 0; i < n; ++i) {
        double v = s.qcur(i) + s.dq(i);
        if (!s.m.continuous[i]) v = std::min(s.m.upper[i], std::max(s.m.lower[i], v));
        moved = std::max(moved, std::abs(v - s.qcur(i)));
        s.qcur(i) = v;
      }
      if (!(moved > 1e-12)) restart();
    }
    return false;
  }
  // LMA in slices of kLmaSlice iterations.
  double last_err = INFINITY;
  while (now_s() <= deadline) {
    s.lma->CartToJnt(s.qcur, target, s.qout);
    for (int i = 0; i < n; ++i) q_out[i] = s.qout(i);
    if (s.accept(Rt, pt, q_out)) return true;  // KDL's own code is not trusted: checked as ours
    const double err = s.lma->lastDifference;
    if (!(err < 0.999 * last_err) || s.lma->lastNrOfIter < kLmaSlice) {
      restart();  // stalled (or converged outside the limits): restart at random
      last_err = INFINITY;
    } else {
      s.qcur = s.qout;
      last_err = err;
    }
  }
  return false;
}

}  // namespace telemoma
