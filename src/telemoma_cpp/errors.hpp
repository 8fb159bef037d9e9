// Input validation helpers: every failure becomes std::invalid_argument (ValueError in Python).
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>

namespace telemoma {

inline void require(bool cond, const std::string& msg) {
  if (!cond) throw std::invalid_argument(msg);
}

// For literal messages: no std::string is built unless the check fails (checks run per joint per tick).
inline void require(bool cond, const char* msg) {
  if (!cond) throw std::invalid_argument(msg);
}

template <typename Derived>
inline void require_finite(const Eigen::MatrixBase<Derived>& v, const std::string& what) {
  if (!v.allFinite()) throw std::invalid_argument(what + " contains a non-finite value (NaN or inf)");
}

template <typename Derived>
inline void require_size(const Eigen::MatrixBase<Derived>& v, long n, const std::string& what) {
  if (v.size() != n)
    throw std::invalid_argument(what + " must have length " + std::to_string(n) + ", got " +
                                std::to_string(v.size()));
}

inline void require_positive_dt(double dt) {
  if (!std::isfinite(dt) || dt <= 0.0)
    throw std::invalid_argument("dt must be a finite positive number of seconds, got " + std::to_string(dt));
}

}  // namespace telemoma
