#include "hjarl/sim/random.hpp"

namespace hjarl::sim {

RandomStream::RandomStream(std::uint64_t seed) {
  std::uint64_t sm = seed;
  for (auto& word : s_) word = splitmix64(sm);
  // SplitMix64 outputs are a bijection of distinct counters, so the four words are never all zero (the one
  // state xoshiro cannot leave); the check documents that invariant rather than guarding a real case.
  if ((s_[0] | s_[1] | s_[2] | s_[3]) == 0) s_[0] = 1;
}

RandomStream RandomStream::for_stream(std::uint64_t run_seed, std::uint64_t index) {
  RandomStream r(run_seed);
  for (std::uint64_t k = 0; k < index; ++k) r.jump();
  return r;
}

RandomStream RandomStream::from_state(const std::array<std::uint64_t, 4>& state) {
  if ((state[0] | state[1] | state[2] | state[3]) == 0)
    throw std::invalid_argument("RandomStream::from_state: the all-zero state is not a xoshiro256** state");
  RandomStream r;
  r.s_ = state;
  return r;
}

void RandomStream::jump() {
  static constexpr std::uint64_t kJump[] = {0x180ec6d33cfd0abaull, 0xd5a61266f0c9392cull, 0xa9582618e03fc9aaull,
                                            0x39abdc4529b1661cull};
  std::array<std::uint64_t, 4> t{};
  for (const std::uint64_t word : kJump)
    for (int b = 0; b < 64; ++b) {
      if (word & (std::uint64_t{1} << b))
        for (int i = 0; i < 4; ++i) t[i] ^= s_[i];
      next();
    }
  s_ = t;
}

}  // namespace hjarl::sim
