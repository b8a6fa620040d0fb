#include "hjarl/nn/serialisation.hpp"

#include <array>
#include <bit>
#include <cstring>
#include <limits>
#include <type_traits>

namespace hjarl::nn {

static_assert(std::endian::native == std::endian::little,
              "the byte format is little-endian and is written by memcpy: add byte swapping for this target");

const char* to_string(SerialisationProblem problem) {
  switch (problem) {
    case SerialisationProblem::truncated: return "truncated";
    case SerialisationProblem::trailing_bytes: return "trailing bytes";
    case SerialisationProblem::bad_magic: return "bad magic";
    case SerialisationProblem::unsupported_version: return "unsupported format version";
    case SerialisationProblem::checksum_mismatch: return "checksum mismatch";
    case SerialisationProblem::wrong_kind: return "wrong kind";
    case SerialisationProblem::scalar_type_mismatch: return "float type mismatch";
    case SerialisationProblem::architecture_mismatch: return "architecture mismatch";
    case SerialisationProblem::malformed: return "malformed";
  }
  return "unknown";
}

SerialisationError::SerialisationError(SerialisationProblem problem, const std::string& detail)
    : std::runtime_error(std::string("hjarl_nn buffer: ") + to_string(problem) + ": " + detail), problem_(problem) {}

namespace {

constexpr std::array<std::uint8_t, 8> kMagic{'H', 'J', 'A', 'R', 'L', 'N', 'N', '\0'};
constexpr auto kKindParameters = static_cast<std::uint32_t>(BufferKind::actor_critic_parameters);
constexpr auto kKindAdam = static_cast<std::uint32_t>(BufferKind::adam_state);
constexpr auto kKindRunningMeanStd = static_cast<std::uint32_t>(BufferKind::running_mean_std);
constexpr std::size_t kTotalSizeOffset = 16;
constexpr std::size_t kPrefixSize = 28;  // magic, version, kind, total size, scalar size
constexpr std::size_t kChecksumSize = 4;

const char* kind_name(std::uint32_t kind) {
  switch (kind) {
    case kKindParameters: return "actor-critic parameters";
    case kKindAdam: return "Adam state";
    case kKindRunningMeanStd: return "running mean/std statistics";
  }
  return "unknown kind";
}

constexpr std::array<std::uint32_t, 256> make_crc32c_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr auto kCrc32cTable = make_crc32c_table();

class Writer {
 public:
  explicit Writer(std::uint32_t kind, std::uint32_t scalar_bytes) {
    out_.insert(out_.end(), kMagic.begin(), kMagic.end());
    put(kFormatVersion);
    put(kind);
    put(std::uint64_t{0});  // total size, patched by finish()
    put(scalar_bytes);
  }
  template <class T>
  void put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&value);
    out_.insert(out_.end(), p, p + sizeof(T));
  }
  template <class S>
  void put_array(const S* data, Index count) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(data);
    out_.insert(out_.end(), p, p + static_cast<std::size_t>(count) * sizeof(S));
  }
  Bytes finish() {
    const std::uint64_t total = out_.size() + kChecksumSize;
    std::memcpy(out_.data() + kTotalSizeOffset, &total, sizeof(total));
    put(crc32c(out_));
    return std::move(out_);
  }

 private:
  Bytes out_;
};

// Reads the body of a buffer whose prefix and checksum have been verified; the body ends before the checksum.
class Reader {
 public:
  Reader(ByteView bytes, std::size_t pos) : bytes_(bytes), pos_(pos), end_(bytes.size() - kChecksumSize) {}
  template <class T>
  T get(const char* field) {
    if (end_ - pos_ < sizeof(T)) {
      throw SerialisationError(SerialisationProblem::malformed, std::string("field '") + field +
                                                                    "' runs past the end of the body");
    }
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::uint32_t u32_at(std::size_t offset) const {
    std::uint32_t value;
    std::memcpy(&value, bytes_.data() + offset, sizeof(value));
    return value;
  }
  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return end_ - pos_; }

 private:
  ByteView bytes_;
  std::size_t pos_;
  std::size_t end_;
};

std::uint64_t u64_at(ByteView bytes, std::size_t offset) {
  std::uint64_t value;
  std::memcpy(&value, bytes.data() + offset, sizeof(value));
  return value;
}
std::uint32_t u32_at(ByteView bytes, std::size_t offset) {
  std::uint32_t value;
  std::memcpy(&value, bytes.data() + offset, sizeof(value));
  return value;
}

// Checks everything up to and including the scalar size; returns that size (4 or 8).
std::uint32_t verify_prefix(ByteView bytes, std::uint32_t expected_kind) {
  if (bytes.size() < kPrefixSize + kChecksumSize) {
    throw SerialisationError(SerialisationProblem::truncated,
                             std::to_string(bytes.size()) + " bytes, less than the " +
                                 std::to_string(kPrefixSize + kChecksumSize) + "-byte minimum of any buffer");
  }
  if (std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0) {
    throw SerialisationError(SerialisationProblem::bad_magic, "the first 8 bytes are not \"HJARLNN\\0\"");
  }
  const std::uint32_t version = u32_at(bytes, 8);
  if (version != kFormatVersion) {
    throw SerialisationError(SerialisationProblem::unsupported_version,
                             "format version " + std::to_string(version) + ", this build reads version " +
                                 std::to_string(kFormatVersion));
  }
  const std::uint64_t total = u64_at(bytes, kTotalSizeOffset);
  if (total > bytes.size()) {
    throw SerialisationError(SerialisationProblem::truncated, "the header says " + std::to_string(total) +
                                                                  " bytes, the buffer has " + std::to_string(bytes.size()));
  }
  if (total < bytes.size()) {
    throw SerialisationError(SerialisationProblem::trailing_bytes,
                             "the header says " + std::to_string(total) + " bytes, the buffer has " +
                                 std::to_string(bytes.size()));
  }
  const std::size_t body = bytes.size() - kChecksumSize;
  const std::uint32_t stored = u32_at(bytes, body);
  const std::uint32_t computed = crc32c(bytes.first(body));
  if (stored != computed) {
    throw SerialisationError(SerialisationProblem::checksum_mismatch,
                             "stored CRC-32C " + std::to_string(stored) + ", computed " + std::to_string(computed) +
                                 " (corrupted in transit or on disk)");
  }
  const std::uint32_t kind = u32_at(bytes, 12);
  if (kind != expected_kind) {
    throw SerialisationError(SerialisationProblem::wrong_kind, std::string("the buffer holds ") + kind_name(kind) +
                                                                   ", expected " + kind_name(expected_kind));
  }
  const std::uint32_t scalar_bytes = u32_at(bytes, 24);
  if (scalar_bytes != 4 && scalar_bytes != 8) {
    throw SerialisationError(SerialisationProblem::malformed,
                             "scalar size " + std::to_string(scalar_bytes) + " (only 4 and 8 exist)");
  }
  return scalar_bytes;
}

const char* scalar_name(std::uint32_t scalar_bytes) { return scalar_bytes == 4 ? "float32" : "float64"; }

void check_scalar(std::uint32_t buffer_bytes, std::size_t model_bytes, const char* model) {
  if (buffer_bytes != model_bytes) {
    throw SerialisationError(SerialisationProblem::scalar_type_mismatch,
                             std::string("the buffer holds ") + scalar_name(buffer_bytes) + ", the " + model +
                                 " is " + scalar_name(static_cast<std::uint32_t>(model_bytes)));
  }
}

// Where the parts of a verified parameter buffer are; widths are read in place (no allocation).
struct ParameterLayout {
  std::uint32_t scalar_bytes = 0;
  Activation activation = Activation::tanh;
  std::size_t actor_at = 0;  // offset of the first actor width
  std::uint32_t actor_count = 0;
  std::size_t critic_at = 0;
  std::uint32_t critic_count = 0;
  std::uint64_t num_parameters = 0;
  std::size_t theta_at = 0;
};

std::uint32_t read_widths(Reader& reader, const char* name, std::size_t* at, std::uint64_t max_width) {
  const auto count = reader.get<std::uint32_t>(name);
  if (count < 2 || count > reader.remaining() / 4) {
    throw SerialisationError(SerialisationProblem::malformed,
                             std::string(name) + ": " + std::to_string(count) + " widths (at least 2, and they must fit)");
  }
  *at = reader.pos();
  for (std::uint32_t k = 0; k < count; ++k) {
    const auto w = reader.get<std::uint32_t>(name);
    if (w == 0 || w > max_width) {
      throw SerialisationError(SerialisationProblem::malformed,
                               std::string(name) + ": width " + std::to_string(w) + " is impossible in this buffer");
    }
  }
  return count;
}

// sum over layers of fan_out * (fan_in + 1); false on overflow.
bool mlp_parameter_count(const Reader& reader, std::size_t at, std::uint32_t count, std::uint64_t* total) {
  for (std::uint32_t k = 0; k + 1 < count; ++k) {
    const std::uint64_t fan_in = reader.u32_at(at + 4 * k);
    const std::uint64_t fan_out = reader.u32_at(at + 4 * (k + 1));
    std::uint64_t layer = 0;
    if (__builtin_mul_overflow(fan_out, fan_in + 1, &layer) || __builtin_add_overflow(*total, layer, total)) {
      return false;
    }
  }
  return true;
}

ParameterLayout parse_parameters(ByteView bytes) {
  ParameterLayout layout;
  layout.scalar_bytes = verify_prefix(bytes, kKindParameters);
  Reader reader(bytes, kPrefixSize);
  const auto activation = reader.get<std::uint32_t>("activation");
  if (activation != static_cast<std::uint32_t>(Activation::tanh) &&
      activation != static_cast<std::uint32_t>(Activation::relu)) {
    throw SerialisationError(SerialisationProblem::malformed, "activation code " + std::to_string(activation));
  }
  layout.activation = static_cast<Activation>(activation);
  // A width cannot exceed the number of parameters, hence the number of bytes: this bounds every product.
  const std::uint64_t max_width = bytes.size();
  layout.actor_count = read_widths(reader, "actor widths", &layout.actor_at, max_width);
  layout.critic_count = read_widths(reader, "critic widths", &layout.critic_at, max_width);
  const std::uint32_t obs_dim = reader.u32_at(layout.actor_at);
  const std::uint32_t act_dim = reader.u32_at(layout.actor_at + 4 * (layout.actor_count - 1));
  if (reader.u32_at(layout.critic_at) != obs_dim || reader.u32_at(layout.critic_at + 4 * (layout.critic_count - 1)) != 1) {
    throw SerialisationError(SerialisationProblem::malformed,
                             "the critic must read the actor's observation and output one value");
  }
  std::uint64_t expected = act_dim;  // log_std
  if (!mlp_parameter_count(reader, layout.actor_at, layout.actor_count, &expected) ||
      !mlp_parameter_count(reader, layout.critic_at, layout.critic_count, &expected)) {
    throw SerialisationError(SerialisationProblem::malformed, "the widths imply more parameters than can exist");
  }
  layout.num_parameters = reader.get<std::uint64_t>("parameter count");
  if (layout.num_parameters != expected) {
    throw SerialisationError(SerialisationProblem::malformed,
                             std::to_string(layout.num_parameters) + " parameters stated, the widths imply " +
                                 std::to_string(expected));
  }
  if (reader.remaining() / layout.scalar_bytes != expected || reader.remaining() % layout.scalar_bytes != 0) {
    throw SerialisationError(SerialisationProblem::malformed,
                             std::to_string(reader.remaining()) + " payload bytes for " + std::to_string(expected) +
                                 " parameters of " + std::to_string(layout.scalar_bytes) + " bytes");
  }
  layout.theta_at = reader.pos();
  return layout;
}

std::string widths_text(ByteView bytes, std::size_t at, std::uint32_t count) {
  std::string text;
  for (std::uint32_t k = 0; k < count; ++k) {
    if (k) text += '-';
    text += std::to_string(u32_at(bytes, at + 4 * k));
  }
  return text;
}

std::string widths_text(const std::vector<Index>& widths) {
  std::string text;
  for (std::size_t k = 0; k < widths.size(); ++k) {
    if (k) text += '-';
    text += std::to_string(widths[k]);
  }
  return text;
}

bool same_widths(ByteView bytes, std::size_t at, std::uint32_t count, const std::vector<Index>& widths) {
  if (count != widths.size()) return false;
  for (std::uint32_t k = 0; k < count; ++k) {
    if (static_cast<Index>(u32_at(bytes, at + 4 * k)) != widths[k]) return false;
  }
  return true;
}

}  // namespace

std::uint32_t crc32c(ByteView bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::uint8_t b : bytes) crc = kCrc32cTable[(crc ^ b) & 0xFFu] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

template <class S>
Bytes save_parameters(const ActorCritic<S>& model) {
  Writer writer(kKindParameters, sizeof(S));
  writer.put(static_cast<std::uint32_t>(model.spec().activation));
  for (const MlpLayout* net : {&model.actor(), &model.critic()}) {
    writer.put(static_cast<std::uint32_t>(net->widths().size()));
    for (Index w : net->widths()) writer.put(static_cast<std::uint32_t>(w));
  }
  writer.put(static_cast<std::uint64_t>(model.num_parameters()));
  writer.put_array(model.parameters().data(), model.num_parameters());
  return writer.finish();
}

template <class S>
void load_parameters(ActorCritic<S>& model, ByteView bytes) {
  const ParameterLayout layout = parse_parameters(bytes);
  check_scalar(layout.scalar_bytes, sizeof(S), "model");
  if (layout.activation != model.spec().activation) {
    throw SerialisationError(SerialisationProblem::architecture_mismatch,
                             std::string("activation ") + to_string(layout.activation) + " in the buffer, " +
                                 to_string(model.spec().activation) + " in the model");
  }
  const auto check_net = [&](const char* name, std::size_t at, std::uint32_t count, const MlpLayout& net) {
    if (!same_widths(bytes, at, count, net.widths())) {
      throw SerialisationError(SerialisationProblem::architecture_mismatch,
                               std::string(name) + " widths " + widths_text(bytes, at, count) + " in the buffer, " +
                                   widths_text(net.widths()) + " in the model");
    }
  };
  check_net("actor", layout.actor_at, layout.actor_count, model.actor());
  check_net("critic", layout.critic_at, layout.critic_count, model.critic());
  std::memcpy(model.parameters().data(), bytes.data() + layout.theta_at, layout.num_parameters * sizeof(S));
}

ActorCriticSpec read_actor_critic_spec(ByteView bytes, std::uint32_t* scalar_bytes) {
  const ParameterLayout layout = parse_parameters(bytes);
  ActorCriticSpec spec;
  spec.activation = layout.activation;
  spec.obs_dim = u32_at(bytes, layout.actor_at);
  spec.act_dim = u32_at(bytes, layout.actor_at + 4 * (layout.actor_count - 1));
  spec.actor_hidden.clear();
  for (std::uint32_t k = 1; k + 1 < layout.actor_count; ++k) spec.actor_hidden.push_back(u32_at(bytes, layout.actor_at + 4 * k));
  spec.critic_hidden.clear();
  for (std::uint32_t k = 1; k + 1 < layout.critic_count; ++k) {
    spec.critic_hidden.push_back(u32_at(bytes, layout.critic_at + 4 * k));
  }
  if (scalar_bytes) *scalar_bytes = layout.scalar_bytes;
  return spec;
}

template <class S>
ActorCritic<S> load_actor_critic(ByteView bytes) {
  std::uint32_t scalar_bytes = 0;
  ActorCritic<S> model(read_actor_critic_spec(bytes, &scalar_bytes));
  check_scalar(scalar_bytes, sizeof(S), "model");
  load_parameters(model, bytes);
  return model;
}

template <class S>
Bytes save_adam_state(const Adam<S>& adam) {
  Writer writer(kKindAdam, sizeof(S));
  writer.put(static_cast<std::uint64_t>(adam.size()));
  writer.put(static_cast<std::int64_t>(adam.step_count()));
  writer.put_array(adam.first_moment().data(), adam.size());
  writer.put_array(adam.second_moment().data(), adam.size());
  return writer.finish();
}

template <class S>
void load_adam_state(Adam<S>& adam, ByteView bytes) {
  const std::uint32_t scalar_bytes = verify_prefix(bytes, kKindAdam);
  check_scalar(scalar_bytes, sizeof(S), "optimiser");
  Reader reader(bytes, kPrefixSize);
  const auto size = reader.get<std::uint64_t>("parameter count");
  const auto t = reader.get<std::int64_t>("step count");
  if (t < 0) throw SerialisationError(SerialisationProblem::malformed, "negative step count " + std::to_string(t));
  if (reader.remaining() % (2 * sizeof(S)) != 0 || reader.remaining() / (2 * sizeof(S)) != size) {
    throw SerialisationError(SerialisationProblem::malformed,
                             std::to_string(reader.remaining()) + " payload bytes for two moments of " +
                                 std::to_string(size) + " entries");
  }
  if (size != static_cast<std::uint64_t>(adam.size())) {
    throw SerialisationError(SerialisationProblem::architecture_mismatch,
                             "Adam state of " + std::to_string(size) + " parameters, the optimiser has " +
                                 std::to_string(adam.size()));
  }
  // memcpy, not a cast: the payload need not be aligned for S.
  Vector<S> first(adam.size()), second(adam.size());
  std::memcpy(first.data(), bytes.data() + reader.pos(), size * sizeof(S));
  std::memcpy(second.data(), bytes.data() + reader.pos() + size * sizeof(S), size * sizeof(S));
  adam.set_state(t, first, second);
}

Bytes seal(BufferKind kind, std::uint32_t scalar_bytes, ByteView body) {
  Writer writer(static_cast<std::uint32_t>(kind), scalar_bytes);
  writer.put_array(body.data(), static_cast<Index>(body.size()));
  return writer.finish();
}

ByteView unseal(ByteView bytes, BufferKind expected, std::uint32_t* scalar_bytes) {
  const std::uint32_t s = verify_prefix(bytes, static_cast<std::uint32_t>(expected));
  if (scalar_bytes) *scalar_bytes = s;
  return bytes.subspan(kPrefixSize, bytes.size() - kPrefixSize - kChecksumSize);
}

template Bytes save_parameters(const ActorCritic<float>&);
template Bytes save_parameters(const ActorCritic<double>&);
template void load_parameters(ActorCritic<float>&, ByteView);
template void load_parameters(ActorCritic<double>&, ByteView);
template ActorCritic<float> load_actor_critic(ByteView);
template ActorCritic<double> load_actor_critic(ByteView);
template Bytes save_adam_state(const Adam<float>&);
template Bytes save_adam_state(const Adam<double>&);
template void load_adam_state(Adam<float>&, ByteView);
template void load_adam_state(Adam<double>&, ByteView);

}  // namespace hjarl::nn
