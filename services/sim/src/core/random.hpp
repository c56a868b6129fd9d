#pragma once
// Counter-based random numbers of the simulated world: a value is a pure function of a key and
// a counter, so the world is reproducible for any order of queries and any step sizes.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

namespace iwm::sim::detail {

/// splitmix64: a portable, well-mixed hash of a 64-bit state (identical on every platform,
/// unlike the std distributions).
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

inline std::uint64_t hash_string(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

/// Uniform in [0, 1) from (key, n).
inline double uniform(std::uint64_t key, std::uint64_t n) {
  return static_cast<double>(mix(key ^ mix(n)) >> 11) * 0x1.0p-53;
}

/// Standard normal (Box-Muller) from (key, n).
inline double normal(std::uint64_t key, std::uint64_t n) {
  const double u1 = std::max(uniform(key, 2 * n), 1e-300);
  const double u2 = uniform(key, 2 * n + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace iwm::sim::detail
