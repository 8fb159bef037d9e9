// Timing loops for `telemoma bench ik` (run in C++ so that Python call overhead is not measured).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "model.hpp"
#include "tracking_ik.hpp"

namespace telemoma {

struct BenchRun {
  std::vector<double> ms;  // wall time per query
  std::vector<char> ok;    // solved within tol, limits and timeout
};

// targets: N x 7 (x, y, z, qx, qy, qz, qw); seeds: N x dof. solver: "telemoma", "kdl_nr_jl", "kdl_lma".
BenchRun bench_global(const ModelPtr& mp, const std::string& solver, const Eigen::MatrixXd& targets,
                      const Eigen::MatrixXd& seeds, double tol, double timeout_ms, uint64_t rng_seed,
                      int max_iterations = 20);

struct TrackingBench {
  std::vector<double> first_tick_us;  // wall time of the first tick of each query
  std::vector<double> tick_us;        // wall time of every tick
  std::vector<double> tick_cpu_us;    // CPU time of the thread for every tick (preemption excluded)
  std::vector<int> ticks;             // ticks until pos_error <= pos_tol and rot_error <= rot_tol (or max_ticks)
  std::vector<double> final_pos_error, final_rot_error;
};

TrackingBench bench_tracking(TrackingIK& ik, const Eigen::MatrixXd& targets, const Eigen::MatrixXd& seeds, double dt,
                             int max_ticks, double pos_tol, double rot_tol);

}  // namespace telemoma
