#pragma once
// The byte format of hjarl_nn: what the learner broadcasts (DDS sequence<octet>) and what checkpoints hold.
// Parameters and Adam state are separate buffers (workers need only the former). Little-endian throughout.
//
//   offset  bytes  field
//   0       8      magic "HJARLNN\0"
//   8       4      u32 format version (kFormatVersion)
//   12      4      u32 kind (BufferKind): 1 = actor-critic parameters, 2 = Adam state, 3 = running mean/std
//   16      8      u64 total size of the buffer in bytes, checksum included
//   24      4      u32 scalar size: 4 = IEEE-754 binary32 (float), 8 = binary64 (double)
//   kind 1 (parameters):
//   28      4      u32 activation (Activation's value)
//           4+4k   u32 k, then the k actor widths (obs_dim, hidden..., act_dim)
//           4+4k   u32 k, then the k critic widths (obs_dim, hidden..., 1)
//           8      u64 number of parameters P
//           P*s    theta in ActorCritic's layout ([actor MLP | log_std | critic MLP], mlp.hpp's order)
//   kind 2 (Adam state):
//   28      8      u64 number of parameters P
//           8      i64 step count t
//           2P*s   m then v
//   kind 3 (hjarl_rl's RunningMeanStd, running_mean_std.hpp): its body, written through seal()
//   last    4      u32 CRC-32C (Castagnoli) of every byte before it
//
// Loading checks, in this order, size of the fixed header, magic, version, declared size against the
// buffer (truncation or trailing bytes), checksum, kind, scalar type, then the architecture (against the
// receiving model's, when there is one) and throws SerialisationError naming the first problem found.
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/nn/adam.hpp"

namespace hjarl::nn {

inline constexpr std::uint32_t kFormatVersion = 1;

// Every kind of buffer of the learner's state, one envelope. Values are part of the format: never renumber.
enum class BufferKind : std::uint32_t {
  actor_critic_parameters = 1,
  adam_state = 2,
  running_mean_std = 3,
};

enum class SerialisationProblem {
  truncated,              // shorter than its header says (or than any header)
  trailing_bytes,         // longer than its header says
  bad_magic,              // not an hjarl_nn buffer
  unsupported_version,    // written by another format version
  checksum_mismatch,      // corrupted in transit or on disk
  wrong_kind,             // parameters where Adam state was expected, or the reverse
  scalar_type_mismatch,   // float buffer into a double model, or the reverse
  architecture_mismatch,  // widths, activation or parameter count differ from the receiving model's
  malformed,              // internally inconsistent although the checksum matches
};

const char* to_string(SerialisationProblem problem);

class SerialisationError : public std::runtime_error {
 public:
  SerialisationError(SerialisationProblem problem, const std::string& detail);
  SerialisationProblem problem() const { return problem_; }

 private:
  SerialisationProblem problem_;
};

using Bytes = std::vector<std::uint8_t>;
using ByteView = std::span<const std::uint8_t>;

// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), initial value and final xor 0xFFFFFFFF.
std::uint32_t crc32c(ByteView bytes);

template <class S>
Bytes save_parameters(const ActorCritic<S>& model);
// Overwrites model's parameters; the buffer's architecture and scalar type must be model's. Allocates
// nothing, so a worker can take each broadcast into the model it acts with.
template <class S>
void load_parameters(ActorCritic<S>& model, ByteView bytes);
// A new model with the buffer's architecture (a checkpoint or an exported policy).
template <class S>
ActorCritic<S> load_actor_critic(ByteView bytes);
// The architecture alone (validated as fully as load_actor_critic), and the buffer's scalar size in bytes.
ActorCriticSpec read_actor_critic_spec(ByteView bytes, std::uint32_t* scalar_bytes = nullptr);

template <class S>
Bytes save_adam_state(const Adam<S>& adam);
// Restores t, m and v; the buffer's parameter count and scalar type must be adam's. The betas and eps are not
// in the buffer: they belong to the experiment's configuration, from which the resumed run builds adam.
template <class S>
void load_adam_state(Adam<S>& adam, ByteView bytes);

// The envelope alone, for the learner state kept outside hjarl_nn (normaliser statistics): seal() wraps a body
// in the prefix and checksum; unseal() makes every check above but the architecture (the scalar size must be 4 or 8)
// and returns the body, a view into bytes.
Bytes seal(BufferKind kind, std::uint32_t scalar_bytes, ByteView body);
ByteView unseal(ByteView bytes, BufferKind expected, std::uint32_t* scalar_bytes = nullptr);

}  // namespace hjarl::nn
