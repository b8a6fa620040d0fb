#pragma once
// Random streams: one run seed gives every environment its own stream, reproducible bit for bit.
//
// Generator: xoshiro256** (Blackman and Vigna), state seeded from SplitMix64 as its authors recommend.
// Streams: stream k of a run is the run's base generator advanced by k jumps of 2^128 draws, so the streams
// of one run never overlap (each has 2^128 draws before it would run into the next). The stream index is
// the environment's global number (worker id x envs per worker + env), so any machine derives any stream
// from the run seed alone, without talking to the others.
//
// The authors' code reseeded every environment with the same counter, so parallel environments replayed
// identical starts (REFERENCE.md 1, fix): never share a stream between environments.
#include <array>
#include <cstdint>
#include <stdexcept>

namespace hjarl::sim {

// SplitMix64 step: advances `state` and returns the next output (Steele, Lea and Flood 2014).
inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class RandomStream {
 public:
  // The base stream of `seed` (stream 0 of the run).
  explicit RandomStream(std::uint64_t seed = 0);
  // Stream `index` of the run `run_seed`: the base stream advanced by `index` jumps of 2^128 draws.
  // Costs O(index) jumps (about 1 us each), paid once when an environment is set up.
  static RandomStream for_stream(std::uint64_t run_seed, std::uint64_t index);
  // The stream whose state() is `state` (a saved stream, e.g. from a checkpoint). Throws std::invalid_argument
  // on the all-zero state, which xoshiro256** never reaches and cannot leave.
  static RandomStream from_state(const std::array<std::uint64_t, 4>& state);

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform on [0, 1) with 53 random bits (every double of the form k / 2^53).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Uniform on [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // A seed for a child generator (e.g. a disturbance source's in-episode stream), drawn from this stream.
  std::uint64_t seed() { return next(); }

  // Advances the state by 2^128 draws (xoshiro256**'s jump polynomial).
  void jump();
  const std::array<std::uint64_t, 4>& state() const { return s_; }
  bool operator==(const RandomStream&) const = default;

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{};
};

}  // namespace hjarl::sim
