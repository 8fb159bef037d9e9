// KDL side: KDL::Chain built from a Model (for the parse cross-check and the benchmark comparison
// with KDL's ChainIkSolverPos_NR_JL / ChainIkSolverPos_LMA).
#pragma once

#include <kdl/chain.hpp>
#include <memory>
#include <string>

#include "model.hpp"

namespace telemoma {

// Throws std::invalid_argument when the chain has mimic (coupled) joints, which KDL chains cannot express.
KDL::Chain to_kdl_chain(const Model& m);

// Tip pose from KDL's ChainFkSolverPos_recursive (independent of forward()).
void kdl_forward(const Model& m, const KDL::Chain& chain, const double* q, Mat3& R, Vec3& p);

// KDL position IK as TRAC-IK's benchmark runs it: one deadline per query, checked inside the solve loop
// (every Newton-Raphson iteration for NR_JL: KDL's velocity solver + FK, joint-limit clamping, random
// restart when stuck; LMA: KDL's solver in slices of a few iterations, continued from where it stopped
// and restarted at random when a slice makes no progress).
class KdlIK {
 public:
  enum class Kind { NR_JL, LMA };
  KdlIK(ModelPtr m, Kind kind, double tol, uint64_t seed = 7);
  ~KdlIK();
  bool solve(const Mat3& Rt, const Vec3& pt, const double* seed, double timeout_ms, double* q_out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace telemoma
