#pragma once
// What an environment exchanges with a policy and with an adversary: sizes, bounds and names.
#include <string>
#include <vector>

namespace hjarl::sim {

// A box of `dim` real numbers, low[i] <= x[i] <= high[i] (infinite bounds allowed for observations).
struct BoxSpec {
  std::vector<std::string> names;  // one per entry, e.g. "xA"
  std::vector<double> low;
  std::vector<double> high;
  int dim() const { return static_cast<int>(names.size()); }
};

// The adversary's side of an environment: the state it sees (in the coordinates of the task's HJ model,
// so a value function of that model can be queried with it directly) and the disturbance it chooses.
struct DisturbanceSpec {
  std::string task;               // the environment's name, for error messages
  BoxSpec state;                  // e.g. (phi, theta, psi, p, q, r) for the quadrotor
  BoxSpec disturbance;            // half-widths in `high` (low = -high), e.g. torques in N m
  bool disturbance_in_ball = false;  // true: |d| <= high[0] (Euclidean), as the SIG attacker's speed
  int observation_dim = 0;        // the policy's observation, which a learned adversary may read instead
};

struct EnvSpec {
  std::string name;         // "reach_avoid_sig", ...
  BoxSpec observation;
  BoxSpec action;           // the policy's action; environments clip it to this box
  int max_steps = 0;        // truncation horizon in control steps
  double control_dt = 0.0;  // seconds per control step
  DisturbanceSpec adversary;
};

}  // namespace hjarl::sim
