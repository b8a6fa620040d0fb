// The byte format: bit-exact round trips (float and double, parameters and Adam state), the CRC-32C check
// value, and rejection of every single-byte corruption, every truncation, trailing bytes, and each
// mismatch (kind, float type, architecture), with the problem named.
#include <cstring>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "hjarl/nn/init.hpp"
#include "hjarl/nn/serialisation.hpp"

namespace hjarl::nn {
namespace {

ActorCriticSpec small_spec() {
  ActorCriticSpec spec;
  spec.obs_dim = 3;
  spec.act_dim = 2;
  spec.actor_hidden = {8, 5};
  spec.critic_hidden = {7};
  return spec;
}

template <class S>
ActorCritic<S> initialised(const ActorCriticSpec& spec, std::uint64_t seed) {
  ActorCritic<S> model(spec);
  std::mt19937_64 rng(seed);
  orthogonal_init(model, rng, -0.5);
  return model;
}

// Runs f, expects a SerialisationError with this problem, and returns its message.
template <class F>
std::string expect_problem(F&& f, SerialisationProblem problem) {
  try {
    f();
  } catch (const SerialisationError& e) {
    EXPECT_EQ(e.problem(), problem) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no SerialisationError, expected " << to_string(problem);
  return {};
}

// Rewrites the trailing checksum so a deliberately inconsistent buffer reaches the structural checks.
void reseal(Bytes& bytes) {
  const std::uint32_t crc = crc32c(ByteView(bytes).first(bytes.size() - 4));
  std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);
}

TEST(Crc32c, MatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(crc32c(ByteView(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())), 0xE3069283u);
  EXPECT_EQ(crc32c(ByteView()), 0u);
}

TEST(Serialisation, ParametersRoundTripBitExactly) {
  const auto spec = small_spec();
  const auto model = initialised<float>(spec, 9);
  const Bytes bytes = save_parameters(model);
  // 28-byte prefix, activation 4, 4 actor widths 4+16, 3 critic widths 4+12, count 8, theta, crc 4.
  EXPECT_EQ(bytes.size(), 28u + 4 + 20 + 16 + 8 + sizeof(float) * model.num_parameters() + 4);

  ActorCritic<float> into(spec);
  load_parameters(into, bytes);
  EXPECT_EQ(std::memcmp(into.parameters().data(), model.parameters().data(), sizeof(float) * model.num_parameters()), 0);

  const ActorCritic<float> built = load_actor_critic<float>(bytes);
  EXPECT_EQ(built.spec(), spec);
  EXPECT_EQ(std::memcmp(built.parameters().data(), model.parameters().data(), sizeof(float) * model.num_parameters()), 0);
  EXPECT_EQ(save_parameters(built), bytes);

  auto relu_spec = spec;
  relu_spec.activation = Activation::relu;
  const auto relu = initialised<double>(relu_spec, 10);
  const ActorCritic<double> relu_back = load_actor_critic<double>(save_parameters(relu));
  EXPECT_EQ(relu_back.spec(), relu_spec);
  EXPECT_EQ(std::memcmp(relu_back.parameters().data(), relu.parameters().data(), sizeof(double) * relu.num_parameters()), 0);
}

TEST(Serialisation, AdamStateRoundTripsBitExactly) {
  Adam<float> adam(5, {0.9, 0.999, 1e-5});
  Vector<float> theta = Vector<float>::Random(5), g(5);
  for (int k = 0; k < 3; ++k) {
    g = Vector<float>::Random(5);
    adam.step(theta, g, 1e-3);
  }
  const Bytes bytes = save_adam_state(adam);
  Adam<float> back(5, adam.config());  // betas and eps are the experiment's configuration, not in the buffer
  load_adam_state(back, bytes);
  EXPECT_EQ(back.step_count(), 3);
  EXPECT_EQ(std::memcmp(back.first_moment().data(), adam.first_moment().data(), 5 * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(back.second_moment().data(), adam.second_moment().data(), 5 * sizeof(float)), 0);
  // The restored optimiser takes the same next step.
  Vector<float> theta_a = theta, theta_b = theta;
  adam.step(theta_a, g, 1e-3);
  back.step(theta_b, g, 1e-3);
  EXPECT_EQ(std::memcmp(theta_a.data(), theta_b.data(), 5 * sizeof(float)), 0);
}

TEST(Serialisation, EverySingleByteCorruptionIsRejected) {
  const auto spec = small_spec();
  const auto model = initialised<float>(spec, 11);
  const Bytes good = save_parameters(model);
  Adam<float> adam(4);
  const Bytes good_adam = save_adam_state(adam);
  for (const Bytes* original : {&good, &good_adam}) {
    for (std::size_t k = 0; k < original->size(); ++k) {
      for (std::uint8_t flip : {std::uint8_t{0x01}, std::uint8_t{0x80}, std::uint8_t{0xFF}}) {
        Bytes bad = *original;
        bad[k] ^= flip;
        ActorCritic<float> into(spec);
        Adam<float> adam_into(4);
        if (original == &good) {
          EXPECT_THROW(load_parameters(into, bad), SerialisationError) << "byte " << k << " ^ " << int(flip);
        } else {
          EXPECT_THROW(load_adam_state(adam_into, bad), SerialisationError) << "byte " << k << " ^ " << int(flip);
        }
      }
    }
  }
  // A flipped parameter byte is caught by the checksum alone.
  Bytes bad = good;
  bad[good.size() - 10] ^= 0x10;
  ActorCritic<float> into(spec);
  const std::string message = expect_problem([&] { load_parameters(into, bad); }, SerialisationProblem::checksum_mismatch);
  EXPECT_NE(message.find("checksum"), std::string::npos) << message;
}

TEST(Serialisation, EveryTruncationAndTrailingBytesAreRejected) {
  const auto spec = small_spec();
  const Bytes good = save_parameters(initialised<double>(spec, 12));
  for (std::size_t length = 0; length < good.size(); ++length) {
    ActorCritic<double> into(spec);
    const std::string message = expect_problem([&] { load_parameters(into, ByteView(good).first(length)); },
                                               SerialisationProblem::truncated);
    if (length == good.size() - 1) {
      EXPECT_NE(message.find("truncated"), std::string::npos) << message;
    }
  }
  Bytes longer = good;
  longer.push_back(0);
  ActorCritic<double> into(spec);
  expect_problem([&] { load_parameters(into, longer); }, SerialisationProblem::trailing_bytes);
}

TEST(Serialisation, MagicVersionKindAndFloatTypeAreChecked) {
  const auto spec = small_spec();
  const Bytes good = save_parameters(initialised<float>(spec, 13));
  ActorCritic<float> into(spec);

  Bytes bad_magic = good;
  bad_magic[0] = 'X';
  expect_problem([&] { load_parameters(into, bad_magic); }, SerialisationProblem::bad_magic);

  Bytes future = good;
  future[8] = 2;  // version 2
  reseal(future);
  const std::string message = expect_problem([&] { load_parameters(into, future); }, SerialisationProblem::unsupported_version);
  EXPECT_NE(message.find("version 2"), std::string::npos) << message;

  Adam<float> adam(into.num_parameters());
  expect_problem([&] { load_adam_state(adam, good); }, SerialisationProblem::wrong_kind);
  expect_problem([&] { load_parameters(into, save_adam_state(adam)); }, SerialisationProblem::wrong_kind);

  ActorCritic<double> as_double(spec);
  const std::string float_message =
      expect_problem([&] { load_parameters(as_double, good); }, SerialisationProblem::scalar_type_mismatch);
  EXPECT_NE(float_message.find("float32"), std::string::npos) << float_message;
}

TEST(Serialisation, ArchitectureMismatchesNameTheWidths) {
  const auto spec = small_spec();
  const Bytes good = save_parameters(initialised<float>(spec, 14));

  auto other_obs = spec;
  other_obs.obs_dim = 4;
  ActorCritic<float> wrong_obs(other_obs);
  const std::string message = expect_problem([&] { load_parameters(wrong_obs, good); },
                                             SerialisationProblem::architecture_mismatch);
  EXPECT_NE(message.find("3-8-5-2"), std::string::npos) << message;
  EXPECT_NE(message.find("4-8-5-2"), std::string::npos) << message;

  auto other_critic = spec;
  other_critic.critic_hidden = {7, 7};
  ActorCritic<float> wrong_critic(other_critic);
  expect_problem([&] { load_parameters(wrong_critic, good); }, SerialisationProblem::architecture_mismatch);

  auto relu = spec;
  relu.activation = Activation::relu;
  ActorCritic<float> wrong_activation(relu);
  expect_problem([&] { load_parameters(wrong_activation, good); }, SerialisationProblem::architecture_mismatch);

  Adam<float> adam(3);
  Adam<float> bigger(4);
  expect_problem([&] { load_adam_state(bigger, save_adam_state(adam)); }, SerialisationProblem::architecture_mismatch);
}

TEST(Serialisation, InconsistentButCorrectlySealedBuffersAreMalformed) {
  const auto spec = small_spec();
  const Bytes good = save_parameters(initialised<float>(spec, 15));
  // Offsets: 28 activation, 32 actor count, 36.. 4 actor widths, 52 critic count, 56.. 3 widths, 68 P.
  Bytes bad_count = good;
  bad_count[68] ^= 0x01;
  reseal(bad_count);
  expect_problem([&] { (void)load_actor_critic<float>(bad_count); }, SerialisationProblem::malformed);

  Bytes bad_activation = good;
  bad_activation[28] = 7;
  reseal(bad_activation);
  expect_problem([&] { (void)load_actor_critic<float>(bad_activation); }, SerialisationProblem::malformed);

  Bytes huge_width = good;
  const std::uint32_t huge = 0x7FFFFFFFu;
  std::memcpy(huge_width.data() + 40, &huge, 4);  // first hidden width
  reseal(huge_width);
  expect_problem([&] { (void)load_actor_critic<float>(huge_width); }, SerialisationProblem::malformed);

  Bytes critic_two_outputs = good;
  critic_two_outputs[64] = 2;  // last critic width
  reseal(critic_two_outputs);
  expect_problem([&] { (void)load_actor_critic<float>(critic_two_outputs); }, SerialisationProblem::malformed);
}

}  // namespace
}  // namespace hjarl::nn
