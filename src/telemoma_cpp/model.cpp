#include "model.hpp"

#include <cmath>

namespace telemoma {

Eigen::VectorXd Model::nominal() const {
  Eigen::VectorXd q(dof);
  for (int i = 0; i < dof; ++i) q[i] = continuous[i] ? 0.0 : 0.5 * (lower[i] + upper[i]);
  return q;
}

double Model::sample_lower(int i) const { return continuous[i] ? -M_PI : lower[i]; }
double Model::sample_upper(int i) const { return continuous[i] ? M_PI : upper[i]; }

static uint64_t splitmix(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Rng::Rng(uint64_t seed) {
  for (auto& s : s_) s = splitmix(seed);
}

uint64_t Rng::next() {
  auto rotl = [](uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
  const uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

}  // namespace telemoma
