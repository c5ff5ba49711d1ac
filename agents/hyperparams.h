// Every hyperparameter of the learners in one struct: the actor-critics'
// defaults from the SEAC paper's Table 3 and upstream seac/a2c.py, the
// Q-learners' (IQL, SEQL) from upstream seac/seql/train.py, which
// Hyperparams::for_algo applies.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

namespace seac::agents {

// `s` with line breaks and other control characters as escapes (\n, \r,
// \xNN), so that an error message quoting outside input stays one line.
std::string one_line(const std::string& s);

enum class Algo { kSeac, kIac, kSnac, kIql, kSeql };

// IQL and SEQL (the DQN learners of agents/dqn_learner.cpp).
inline bool is_q_learner(Algo a) { return a == Algo::kIql || a == Algo::kSeql; }

// How the networks are computed. `fast`: hand-written forward/backward and
// Adam on OpenBLAS (the default, for speed); `torch`: LibTorch modules,
// autograd and torch::optim::Adam, the reference the fast path is tested
// against. Both give the same results up to float rounding.
enum class Backend { kFast, kTorch };

struct Hyperparams {
  Algo algo = Algo::kSeac;       // seac | iac | snac
  Backend backend = Backend::kFast;  // fast | torch (reference)
  double lr = 3e-4;              // Adam learning rate
  double adam_eps = 1e-3;        // Adam epsilon
  double gamma = 0.99;           // discount
  bool use_gae = false;          // generalised advantage estimation for returns
  double gae_lambda = 0.95;      // GAE lambda
  double entropy_coef = 0.01;    // entropy bonus
  double value_loss_coef = 0.5;  // value loss weight
  double max_grad_norm = 0.5;    // per-agent gradient-norm clip
  bool use_proper_time_limits = true;  // bootstrap truncated episodes from the value
  double seac_coef = 1.0;        // lambda: weight of the other agents' experience (seac only; iac is 0)
  bool seac_own_critic_targets = false;  // paper variant: y_k^i bootstraps from V_i
  // SEAC importance-weight clip: when > 0, every weight w of another agent's
  // sample is replaced by min(w, is_clip) in both the policy and the value
  // term (0 = off, the paper's and upstream's choice). Mostly for continuous
  // actions, whose density ratios are unbounded. Must be >= 0.
  double is_clip = 0.0;
  // Multiplies every reward the learner learns from (its returns and
  // advantages), not the returns the trainer logs. 1 (off) is the paper's;
  // for rewards of tens per step, as simple_tag's dense ones, a smaller
  // scale keeps the advantages near the entropy bonus's size. Must be > 0.
  double reward_scale = 1.0;
  int num_processes = 4;         // parallel environments
  int num_steps = 5;             // n-step rollout length
  int hidden = 64;               // width of both hidden layers (IQL/SEQL: 128, upstream's hidden_dim)

  // IQL / SEQL only (upstream seql/train.py's arguments; the Q-learners also
  // use lr, adam_eps, gamma, max_grad_norm, seac_coef as SEQL's lambda
  // (upstream's shared_lambda), hidden, num_processes (1, as upstream) and
  // num_steps (upstream's steps_per_update)).
  std::string targets = "simple";  // simple | double | our-double | our-clipped
  double tau = 0.05;               // soft target update per update
  int buffer_capacity = 1'000'000; // transitions per agent
  int batch_size = 128;            // transitions per update (SEQL: batch_size / N from each agent)
  double epsilon = 1.0;            // initial exploration rate
  double goal_epsilon = 0.01;      // reached after epsilon_steps act calls
  double epsilon_decay = 10;       // epsilon_anneal_slow's schedule parameter
  bool epsilon_anneal_slow = false;
  int epsilon_steps = 0;           // act calls over which epsilon anneals (0: the run's, steps / num_processes)
  int warmup = 5000;               // random-action transitions before learning (upstream's fill_buffer(5000))
  bool done_mask = false;          // (1 - done) on the bootstrap; upstream comments it out (false)

  // The defaults for `algo`: the struct's defaults, and for IQL/SEQL lr 1e-4,
  // adam_eps 1e-8 (torch.optim.Adam's), hidden 128, num_processes 1,
  // num_steps 1 (upstream seql/train.py).
  static Hyperparams for_algo(Algo algo);

  // JSON with every key (algo as "seac"/"iac"/"snac").
  nlohmann::json to_json() const;
  // Reads keys present in `j` (unknown keys and wrong types throw
  // std::runtime_error naming the key and value).
  void update_from_json(const nlohmann::json& j);
  // Sets one key from a command-line string ("lr=1e-3"): parsed as the key's
  // type; throws std::runtime_error for an unknown key or a bad value.
  void set(const std::string& key, const std::string& value);
  void validate() const;
};

std::string algo_name(Algo a);
Algo parse_algo(const std::string& s);  // throws std::runtime_error
std::string backend_name(Backend b);
Backend parse_backend(const std::string& s);  // throws std::runtime_error

}  // namespace seac::agents
