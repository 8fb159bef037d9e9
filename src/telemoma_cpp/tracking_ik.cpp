#include "tracking_ik.hpp"

#include <array>
#include <cmath>

#include "errors.hpp"
#include "kinematics.hpp"

// Profiling counters (build with -DTELEMOMA_PROFILE): histograms of the active-set rounds, the active
// constraints and the candidates per tick, printed to stderr at exit. Compiled out otherwise.
#ifdef TELEMOMA_PROFILE
#include <cstdio>
namespace {
struct Prof {
  long hist_rounds[64] = {}, hist_k[16] = {}, hist_ncand[16] = {};
  long steps = 0, releases = 0;
  static void print(const char* name, const long* h, int n) {
    std::fprintf(stderr, "%s:", name);
    for (int i = 0; i < n; ++i)
      if (h[i]) std::fprintf(stderr, " %d:%ld", i, h[i]);
    std::fprintf(stderr, "\n");
  }
  ~Prof() {
    std::fprintf(stderr, "steps %ld releases %ld\n", steps, releases);
    print("rounds", hist_rounds, 64);
    print("active", hist_k, 16);
    print("candidates", hist_ncand, 16);
  }
} g_prof;
}  // namespace
#define PROF(x) x
#else
#define PROF(x)
#endif

namespace telemoma {

namespace {
constexpr int kMaxRows = 6 + kMaxCollisionRows;
using MatA = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxRows>;
using MatJ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxDof>;
using VecR = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;
constexpr double kCollisionBuffer = 2e-3;  // m the constraint aims above the margin (linearisation slack)
// Inputs of the stacked solve (collision rows above the EE task; none on the fixed-size fast path).
struct StackInput {
  const Model& m;
  const Mat6X& J;
  const Vec6& dx;
  const VecX& lo;
  const VecX& hi;
  const VecX& posture_step;
  const Eigen::VectorXd& winv;
  const Eigen::VectorXd& weights;
  double lambda2, collision_damping, posture_gain, dt;
  const CollisionRow* rows;
  const double* target;
  int ncand;
  const int* warm;  // candidates active at the start (the last tick's active pairs), nwarm of them
  int nwarm;
  int* active_out;  // the final active candidates (kMaxCollisionRows)
};
// Hard bound on the active-set rounds of one tick (saturations + constraint rounds + releases); the
// clamp and the safety net after the solve keep the step inside the box and out of the margin.
constexpr int kMaxRounds = 8;

// Returns the number of collision constraints taken (k); dq: the step before the final clamp.
// kLatePosture (the collision path): the posture is added once after the active set is found, scaled
// down where it would leave the box or break a candidate constraint (one factorisation per round
// instead of two).
template <typename MA, typename MJ, typename VR, bool kLatePosture>
int solve_stack(const StackInput& in, VecX& dq) {
  const int n = in.m.dof;
  std::array<int, kMaxCollisionRows> active{};
  std::array<char, kMaxCollisionRows * 2> is_active{};  // 1: active, 2: released this tick (not re-added)
  int k = 0;
  for (int w = 0; w < in.nwarm && k < kMaxCollisionRows; ++w) {
    active[k++] = in.warm[w];
    is_active[in.warm[w]] = 1;
  }
  int releases = 0;

  // Weighted damped least squares; joints that would leave the box are saturated one at a time and the
  // remaining joints re-solve the rest of the task (saturation in the null space); violated collision
  // constraints join the stacked task as (almost undamped) rows above the EE task.
  VecX dq_sat = VecX::Zero(n), wf(n), z(n), wp(n);
  dq.resize(n);
  std::array<char, kMaxDof> free_;
  for (int i = 0; i < n; ++i) free_[i] = 1;
  MJ Ja(6, n);
  VR t(6), r(6), y(6);
  MA A(6, 6), B(6, 6);
  MJ JW(6, n), JP(6, n);
  Eigen::LDLT<MA> ldlt;
  for (int round = 0; round < kMaxRounds; ++round) {
    const int rows = k + 6;
    Ja.resize(rows, n);
    t.resize(rows);
    for (int c = 0; c < k; ++c) {
      Ja.row(c) = in.rows[active[c]].grad.head(n).transpose();
      t[c] = in.target[active[c]];
    }
    Ja.bottomRows(6) = in.J;
    t.template tail<6>() = in.dx;
    for (int i = 0; i < n; ++i) wf[i] = free_[i] ? in.winv[i] : 0.0;
    r.noalias() = t - Ja * dq_sat;
    JW.noalias() = Ja * wf.asDiagonal();
    A.resize(rows, rows);
    A.noalias() = JW * Ja.transpose();
    for (int c = 0; c < k; ++c) A(c, c) += 1e-9;
    // With a constraint active the stacked task is nearly square: more damping keeps the joints from
    // large, alternating motions that try to realise every component at once.
    A.diagonal().template tail<6>().array() += k > 0 ? in.lambda2 + in.collision_damping : in.lambda2;
    // Only primary joints (weight <= 1, i.e. not the base or a heavily weighted torso) take part in the
    // posture task, so that the posture never makes the base/torso move.
    for (int i = 0; i < n; ++i) {
      const bool primary = free_[i] && in.weights[i] <= 1.0;
      z[i] = primary ? in.posture_step[i] : 0.0;
      wp[i] = primary ? in.winv[i] : 0.0;
    }
    // Task: damped (robust near singularities). Posture: projected with an almost undamped projector
    // so that it does not leak into the task (no steady-state EE error from the posture pull).
    ldlt.compute(A);
    y.noalias() = ldlt.solve(r);
    dq.noalias() = dq_sat + JW.transpose() * y;
    // A constraint whose multiplier is negative holds the step back from moving away from the obstacle
    // (it would be satisfied without it): release it, the most negative first (a warm start from the last
    // tick, or one made unnecessary by a later one).
    int release = -1;
    double most_negative = -1e-12;
    for (int c = 0; c < k; ++c)
      if (y[c] < most_negative) {
        most_negative = y[c];
        release = c;
      }
    if (release >= 0) {
      is_active[active[release]] = 2;
      for (int c = release; c + 1 < k; ++c) active[c] = active[c + 1];
      --k;
      ++releases;
      continue;
    }
    if (in.posture_gain > 0 && !kLatePosture) {
      JP.noalias() = Ja * wp.asDiagonal();
      B.resize(rows, rows);
      B.noalias() = JP * Ja.transpose();
      B.diagonal().array() += 1e-10;
      ldlt.compute(B);
      y.noalias() = Ja * z;
      r.noalias() = ldlt.solve(y);
      dq.noalias() += z - JP.transpose() * r;
    }
    int worst = -1;
    double worst_excess = 0.0;
    for (int i = 0; i < n; ++i) {
      if (!free_[i]) continue;
      const double ex = dq[i] > in.hi[i] ? dq[i] - in.hi[i] : (dq[i] < in.lo[i] ? in.lo[i] - dq[i] : 0.0);
      const double scale = std::isfinite(in.m.velocity[i]) ? in.m.velocity[i] * in.dt : 1.0;
      if (ex / scale > worst_excess) {
        worst_excess = ex / scale;
        worst = i;
      }
    }
    if (worst >= 0) {
      dq_sat[worst] = dq[worst] > in.hi[worst] ? in.hi[worst] : in.lo[worst];
      free_[worst] = 0;
      continue;
    }
    // Every violated constraint joins at once (the most violated first while there is room).
    std::array<double, kMaxCollisionRows * 2> viol{};
    for (int c = 0; c < in.ncand; ++c)
      viol[c] = is_active[c] ? 0.0 : in.target[c] - in.rows[c].grad.head(n).dot(dq);
    int added = 0;
    while (k < kMaxCollisionRows) {
      int violated = -1;
      double worst_v = 1e-9;
      for (int c = 0; c < in.ncand; ++c)
        if (!is_active[c] && viol[c] > worst_v) {
          worst_v = viol[c];
          violated = c;
        }
      if (violated < 0) break;
      is_active[violated] = 1;
      active[k++] = violated;
      ++added;
    }
    if (added == 0) {
      PROF(g_prof.hist_rounds[round]++;)
      break;
    }
  }
  if (kLatePosture && in.posture_gain > 0) {
    const int rows = k + 6;  // Ja, wp: as in the last round (a release re-solves before it ends)
    Ja.resize(rows, n);
    for (int c = 0; c < k; ++c) Ja.row(c) = in.rows[active[c]].grad.head(n).transpose();
    Ja.bottomRows(6) = in.J;
    for (int i = 0; i < n; ++i) {
      const bool primary = free_[i] && in.weights[i] <= 1.0;
      z[i] = primary ? in.posture_step[i] : 0.0;
      wp[i] = primary ? in.winv[i] : 0.0;
    }
    JP.noalias() = Ja * wp.asDiagonal();
    B.resize(rows, rows);
    B.noalias() = JP * Ja.transpose();
    B.diagonal().array() += 1e-10;
    ldlt.compute(B);
    y.resize(rows);
    y.noalias() = Ja * z;
    r.resize(rows);
    r.noalias() = ldlt.solve(y);
    VecX zp = z - JP.transpose() * r;
    double alpha = 1.0;
    for (int i = 0; i < n; ++i) {
      if (zp[i] > 1e-15 && dq[i] + zp[i] > in.hi[i]) alpha = std::min(alpha, std::max(0.0, (in.hi[i] - dq[i]) / zp[i]));
      if (zp[i] < -1e-15 && dq[i] + zp[i] < in.lo[i]) alpha = std::min(alpha, std::max(0.0, (in.lo[i] - dq[i]) / zp[i]));
    }
    for (int c = 0; c < in.ncand; ++c) {
      if (is_active[c] == 1) continue;
      const double g = in.rows[c].grad.head(n).dot(zp);
      const double slack = in.rows[c].grad.head(n).dot(dq) - in.target[c];
      if (g < -1e-15 && slack + g < 0) alpha = std::min(alpha, std::max(0.0, slack / -g));
    }
    dq.noalias() += alpha * zp;
  }
  PROF(g_prof.releases += releases;)
  (void)releases;
  for (int c = 0; c < k; ++c) in.active_out[c] = active[c];
  return k;
}

}  // namespace

TrackingIK::TrackingIK(ModelPtr model, const TrackingOptions& options, std::shared_ptr<SelfCollision> collision)
    : m_(std::move(model)), opt_(options), collision_(std::move(collision)), data_(*m_) {
  require(m_ != nullptr, "TrackingIK needs a model");
  if (collision_) require(&collision_->chain() == m_.get(), "the collision model was built for another chain");
  const int n = m_->dof;
  if (opt_.weights.size() == 0) opt_.weights = Eigen::VectorXd::Ones(n);
  require_size(opt_.weights, n, "weights");
  require_finite(opt_.weights, "weights");
  require((opt_.weights.array() > 0).all(), "weights must all be > 0");
  if (opt_.posture.size() == 0) opt_.posture = m_->nominal();
  require_size(opt_.posture, n, "posture");
  require_finite(opt_.posture, "posture");
  auto positive = [](double v, const char* what) {
    require(std::isfinite(v) && v > 0, std::string(what) + " must be a finite positive number");
  };
  positive(opt_.damping, "damping");
  positive(opt_.max_linear_speed, "max_linear_speed");
  positive(opt_.max_angular_speed, "max_angular_speed");
  require(std::isfinite(opt_.error_damping) && opt_.error_damping >= 0, "error_damping must be >= 0");
  require(std::isfinite(opt_.posture_gain) && opt_.posture_gain >= 0, "posture_gain must be >= 0");
  require(std::isfinite(opt_.gain) && opt_.gain > 0 && opt_.gain <= 1, "gain must be in (0, 1]");
  require(std::isfinite(opt_.collision_damping) && opt_.collision_damping >= 0, "collision_damping must be >= 0");
  winv_ = opt_.weights.cwiseInverse();
  if (collision_) work_ = collision_->make_work();
}

void TrackingIK::step_delta(const double* q, const Vec3& dp, const Vec3& dw, double dt, TrackingResult& out) {
  forward(*m_, q, data_);
  const double angle = dw.norm();
  const Mat3 dR = angle > 0 ? Mat3(Eigen::AngleAxisd(angle, dw / angle)) : Mat3::Identity();
  const Mat3 Rt = dR * data_.R;
  const Vec3 pt = data_.p + dp;
  step(q, Rt, pt, dt, out);
}

void TrackingIK::step(const double* q_in, const Mat3& Rt, const Vec3& pt, double dt, TrackingResult& out) {
  const Model& m = *m_;
  const int n = m.dof;
  Eigen::Map<const Eigen::VectorXd> q(q_in, n);
  forward(m, q_in, data_);
  Mat6X J(6, n);
  jacobian(m, data_, J);
  const Vec6 e = pose_error(Rt, pt, data_.R, data_.p);

  // Requested correction this tick, limited in Cartesian speed.
  Vec6 dx = opt_.gain * e;
  bool clamped = false;
  const double lin = dx.head<3>().norm(), ang = dx.tail<3>().norm();
  const double lin_max = opt_.max_linear_speed * dt, ang_max = opt_.max_angular_speed * dt;
  if (lin > lin_max) {
    dx.head<3>() *= lin_max / lin;
    clamped = true;
  }
  if (ang > ang_max) {
    dx.tail<3>() *= ang_max / ang;
    clamped = true;
  }

  // Box for dq: velocity limits and position limits (a joint outside its limits may only move back).
  VecX lo(n), hi(n);
  for (int i = 0; i < n; ++i) {
    const double vmax = std::isfinite(m.velocity[i]) ? m.velocity[i] * dt : INFINITY;
    lo[i] = std::max(-vmax, m.lower[i] - q[i]);
    hi[i] = std::min(vmax, m.upper[i] - q[i]);
    if (lo[i] > hi[i]) {
      if (q[i] > m.upper[i]) hi[i] = lo[i];
      else lo[i] = hi[i];
    }
  }

  const double lambda2 = opt_.damping + opt_.error_damping * dx.squaredNorm();
  VecX posture_step(n);
  for (int i = 0; i < n; ++i) posture_step[i] = opt_.posture_gain * dt * (opt_.posture[i] - q[i]);
  if (m.virtual_base) posture_step.head<3>().setZero();  // the base has no preferred pose

  // Velocity scaling: if the unconstrained weighted solution would exceed a joint velocity limit, the
  // whole correction is scaled down (direction and joint distribution kept) instead of recruiting the
  // heavily weighted joints (base, torso) to go faster.
  {
    const Mat6X JW0 = J * winv_.asDiagonal();
    Mat6 A0 = JW0 * J.transpose();
    A0.diagonal().array() += lambda2;
    const VecX dq0 = JW0.transpose() * A0.ldlt().solve(dx);
    double scale = 1.0;
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(m.velocity[i])) continue;
      scale = std::max(scale, std::abs(dq0[i]) / (m.velocity[i] * dt));
    }
    if (scale > 1.0 + 1e-9) {
      dx /= scale;
      clamped = true;
    }
  }

  // Self-collision: pairs nearer than margin + influence become candidate constraints
  //   d_i + grad_i . dq >= margin (+ buffer),
  // taken into the solve (as hard rows) only when the step would violate them: the arm slides along.
  int ncand = 0;
  std::array<double, kMaxCollisionRows * 2> target{};
  if (collision_) {
    const CollisionSpec& cs = collision_->spec();
    ncand = collision_->rows(data_, work_, cs.margin + cs.influence, rows_, kMaxCollisionRows * 2);
    const double push_max = 0.5 * opt_.max_linear_speed * dt;  // how fast a pair inside the margin is pushed out
    for (int c = 0; c < ncand; ++c)
      target[c] = std::min(cs.margin + kCollisionBuffer - rows_[c].distance, push_max);
  }
  // Warm start: the pairs that were active constraints last tick and are candidates again.
  std::array<int, kMaxCollisionRows> warm{}, active{};
  int nwarm = 0;
  for (int w = 0; w < n_active_pairs_; ++w)
    for (int c = 0; c < ncand; ++c)
      if (rows_[c].pair == active_pairs_[w]) warm[nwarm++] = c;
  VecX dq(n);
  const StackInput in{m, J, dx, lo, hi, posture_step, winv_, opt_.weights, lambda2, opt_.collision_damping,
                      opt_.posture_gain, dt, rows_, target.data(), ncand, warm.data(), nwarm, active.data()};
  // No pair near: the fixed-size 6-row solve (as fast as without a collision model).
  int k = ncand == 0 ? solve_stack<Mat6, Mat6X, Vec6, false>(in, dq)
                      : solve_stack<MatA, MatJ, VecR, true>(in, dq);
  n_active_pairs_ = k;
  for (int c = 0; c < k; ++c) active_pairs_[c] = rows_[active[c]].pair;
  for (int i = 0; i < n; ++i) dq[i] = std::min(hi[i], std::max(lo[i], dq[i]));
  PROF(g_prof.steps++; g_prof.hist_k[k]++; g_prof.hist_ncand[ncand]++;)

  // Safety net: saturation after a constraint was taken may leave a pair approaching past its margin;
  // then the whole step is shortened until no checked pair does (to first order).
  if (ncand > 0) {
    double s = 1.0;
    for (int c = 0; c < ncand; ++c) {
      const double rate = rows_[c].grad.head(n).dot(dq);
      const double allowed = std::min(target[c], 0.0);  // a pair inside the margin may not go deeper
      if (rate < 0 && allowed - rate > 1e-6) s = std::min(s, std::max(0.0, allowed / rate));  // 1 um slack
    }
    if (s < 1.0) {
      dq *= s;
      ++k;  // reported as held back by a collision
    }
  }

  // Did the step realise the requested correction (to first order)?
  const double residual = (J * dq - dx).norm();
  if (residual > 0.2 * dx.norm() + 1e-7) clamped = true;

  out.q.resize(n);
  out.dq.resize(n);
  bool finite = dq.allFinite();
  if (finite) {
    out.q = q + dq;
    out.dq = dq;
  } else {  // cannot happen with finite inputs; hold position rather than emit NaN
    out.q = q;
    out.dq.setZero();
    clamped = true;
  }
  forward(m, out.q.data(), data_);
  const Vec6 e_after = pose_error(Rt, pt, data_.R, data_.p);
  out.pos_error = e_after.head<3>().norm();
  out.rot_error = e_after.tail<3>().norm();
  out.collision = k > 0;
  out.clamped = clamped || k > 0;
  out.min_distance = INFINITY;
  out.min_pair = -1;
  if (collision_) out.min_distance = collision_->min_distance(data_, work_, &out.min_pair);
  out.base_twist.setZero();
  if (m.virtual_base) {
    const double yaw = q[2], c = std::cos(yaw), s = std::sin(yaw);
    const double vx = out.dq[0] / dt, vy = out.dq[1] / dt;
    out.base_twist = Vec3(c * vx + s * vy, -s * vx + c * vy, out.dq[2] / dt);
  }
}

}  // namespace telemoma
