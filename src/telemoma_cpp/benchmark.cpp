#include "benchmark.hpp"

#include <chrono>
#include <ctime>
#include <memory>

#include "errors.hpp"
#include "global_ik.hpp"
#include "kdl_solvers.hpp"

namespace telemoma {

namespace {
using clock_type = std::chrono::steady_clock;
inline double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}
inline double elapsed_us(clock_type::time_point a, clock_type::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}
void pose_of_row(const Eigen::MatrixXd& targets, long i, Mat3& R, Vec3& p) {
  p = targets.row(i).head<3>().transpose();
  Eigen::Quaterniond qt(targets(i, 6), targets(i, 3), targets(i, 4), targets(i, 5));
  R = qt.normalized().toRotationMatrix();
}
void check_inputs(const Model& m, const Eigen::MatrixXd& targets, const Eigen::MatrixXd& seeds) {
  require(targets.cols() == 7, "targets must be N x 7 (x, y, z, qx, qy, qz, qw)");
  require(seeds.cols() == m.dof, "seeds must be N x dof");
  require(targets.rows() == seeds.rows(), "targets and seeds must have the same number of rows");
  require(targets.allFinite() && seeds.allFinite(), "targets and seeds must be finite");
}
}  // namespace

BenchRun bench_global(const ModelPtr& mp, const std::string& solver, const Eigen::MatrixXd& targets,
                      const Eigen::MatrixXd& seeds, double tol, double timeout_ms, uint64_t rng_seed,
                      int max_iterations) {
  const Model& m = *mp;
  check_inputs(m, targets, seeds);
  const long N = targets.rows();
  BenchRun out;
  out.ms.resize(N);
  out.ok.resize(N);
  std::unique_ptr<GlobalIK> ours;
  std::unique_ptr<KdlIK> kdl;
  if (solver == "telemoma") {
    ours.reset(new GlobalIK(mp, rng_seed));
    ours->max_iterations_per_attempt = max_iterations;
  }
  else if (solver == "kdl_nr_jl") kdl.reset(new KdlIK(mp, KdlIK::Kind::NR_JL, tol, rng_seed));
  else if (solver == "kdl_lma") kdl.reset(new KdlIK(mp, KdlIK::Kind::LMA, tol, rng_seed));
  else throw std::invalid_argument("unknown solver '" + solver + "' (telemoma, kdl_nr_jl, kdl_lma)");
  Eigen::VectorXd seed(m.dof), q(m.dof);
  for (long i = 0; i < N; ++i) {
    Mat3 R;
    Vec3 p;
    pose_of_row(targets, i, R, p);
    seed = seeds.row(i).transpose();
    const auto t0 = clock_type::now();
    bool ok = ours ? ours->solve(R, p, seed.data(), tol, timeout_ms, q.data())
                   : kdl->solve(R, p, seed.data(), timeout_ms, q.data());
    const auto t1 = clock_type::now();
    out.ms[i] = elapsed_us(t0, t1) * 1e-3;
    out.ok[i] = ok && out.ms[i] <= timeout_ms;
  }
  return out;
}

TrackingBench bench_tracking(TrackingIK& ik, const Eigen::MatrixXd& targets, const Eigen::MatrixXd& seeds, double dt,
                             int max_ticks, double pos_tol, double rot_tol) {
  const Model& m = ik.model();
  check_inputs(m, targets, seeds);
  require_positive_dt(dt);
  require(max_ticks >= 1, "max_ticks must be >= 1");
  const long N = targets.rows();
  TrackingBench out;
  TrackingResult res;
  Eigen::VectorXd q(m.dof);
  for (long i = 0; i < N; ++i) {
    Mat3 R;
    Vec3 p;
    pose_of_row(targets, i, R, p);
    q = seeds.row(i).transpose();
    int t = 0;
    for (; t < max_ticks; ++t) {
      const double c0 = thread_cpu_us();
      const auto t0 = clock_type::now();
      ik.step(q.data(), R, p, dt, res);
      const auto t1 = clock_type::now();
      const double c1 = thread_cpu_us();
      const double us = elapsed_us(t0, t1);
      out.tick_cpu_us.push_back(c1 - c0);
      if (t == 0) out.first_tick_us.push_back(us);
      out.tick_us.push_back(us);
      q = res.q;
      if (res.pos_error <= pos_tol && res.rot_error <= rot_tol) {
        ++t;
        break;
      }
    }
    out.ticks.push_back(t);
    out.final_pos_error.push_back(res.pos_error);
    out.final_rot_error.push_back(res.rot_error);
  }
  return out;
}

}  // namespace telemoma
