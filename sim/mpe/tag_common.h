// What the two predator-prey worlds share: MPE's simple_tag rules as the
// exact port implements them (sim/mpe/simple_tag.h, mpe-simple-tag-v0),
// which the MuJoCo world follows on purpose (sim/physics/predator_prey.h,
// mj-predator-prey-v1). One implementation of
// - the `reward` and `prey` parameters;
// - MPE's discrete action set (environment.py _set_action) and its checks;
// - reset_world's position draws;
// - simple_tag's observations and rewards (`observation`, `reward`, `bound`,
//   `is_collision`), with their float64 buffers (TagRules);
// - the state JSON schema: "step", "agents" [{"p_pos", "p_vel"}] (predators
//   first, then prey), "landmarks" [{"p_pos"}].
// Each world keeps its own dynamics and hands this code flat float64 arrays
// in upstream's entity order: agents 0..n-1 (num_adversaries predators, then
// num_good prey), then num_obstacles landmarks. Positions (x, y) and radii
// are per entity, velocities (x, y) per agent.
//
// The arithmetic is the port's, in upstream's (numpy's) order of operations;
// like all of sim/mpe this file is compiled with -ffp-contract=off
// (sim/CMakeLists.txt), so both worlds get the same bits.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/env.h"
#include "sim/mpe/prey.h"
#include "sim/rng.h"

namespace seac::sim {

// The predators' reward (the `reward` parameter): the SEAC paper's sparse
// one or simple_tag's dense one (simple_tag.h explains both).
enum class MpeReward { kSparse, kDense };

// MPE's discrete action set: 0 none, 1 +x, 2 -x, 3 +y, 4 -y.
inline constexpr int kMpeActions = 5;

// "sparse" | "dense".
const char* mpe_reward_name(MpeReward r);
// The value of a `reward` parameter; else throws Error
// "<field> must be \"sparse\" or \"dense\", got <v>" (`field` carries the
// world's context and its way of naming the key).
MpeReward parse_mpe_reward(const nlohmann::json& v, const std::string& field);
// The value of a `prey` parameter (sim/mpe/prey.h's names); else throws
// Error "<field> must be <the names>, got <v>".
PreyKind parse_prey_param(const nlohmann::json& v, const std::string& field);

// `s` in double quotes, the way error messages name keys and fields.
std::string quoted(const std::string& s);
// Throws Error "<ctx>unknown key \"<prefix><key>\" (known: <keys>)" for the
// first key of the object `o` that is not one of `keys`.
void reject_unknown_keys(const nlohmann::json& o, const std::string& ctx, const std::string& prefix,
                         std::initializer_list<const char*> keys);

// Throws Error "<family>: action of agent i is out of range: a (valid 0..4)"
// for the first of actions[0..n) outside MPE's discrete set.
void check_mpe_actions(const char* family, const int* actions, int n);
// environment.py _set_action with a one-hot action: u = (a[1] - a[2],
// a[3] - a[4]), before the agent's accel; two doubles per action into u.
void mpe_action_u(const int* actions, int n, double* u);
// Prey k's action from `policy` (0, no move, where it is null); throws Error
// "<family>: the prey policy chose action a for prey k (valid 0..4)".
int prey_action(const char* family, PreyPolicy* policy, int k, const double* obs, int obs_size, Rng& rng);

// simple_tag's observations and rewards of one world's sizes, in float64,
// into buffers allocated once.
class TagRules {
 public:
  TagRules() = default;
  TagRules(int num_adversaries, int num_good, int num_obstacles);

  int num_adversaries() const { return layout_.num_adversaries; }
  int num_good() const { return layout_.num_good; }
  int num_obstacles() const { return layout_.num_obstacles; }
  int num_agents() const { return n_agents_; }
  int num_entities() const { return n_entities_; }
  // The prey's observation layout (for PreyPolicy implementations).
  const PreyObsLayout& prey_layout() const { return layout_; }

  // Observation sizes: a predator's, and a prey's (two fewer: it does not
  // see its own velocity among the prey's), 16 and 14 by default.
  int pred_obs_size() const { return pred_obs_; }
  int prey_obs_size() const { return prey_obs_; }
  int obs_size(int i) const { return i < layout_.num_adversaries ? pred_obs_ : prey_obs_; }
  // Agent i's observation (obs_size(i) values) and every agent's reward,
  // as the last observe / reward left them.
  const double* obs(int i) const { return obs_.data() + obs_offset_[static_cast<std::size_t>(i)]; }
  const double* rewards() const { return rewards_.data(); }
  // A learner's observation space: a predator's size, upstream's Box(-inf, +inf).
  BoxSpace obs_space() const;

  // simple_tag reset_world: agent positions uniform in [-1, 1)^2, then
  // landmark positions uniform in [-0.9, 0.9)^2, x before y, from `rng`,
  // into pos (2 per entity).
  void reset_positions(Rng& rng, double* pos) const;
  // simple_tag's observation of every agent: own velocity, own position,
  // every landmark relative to it, every other agent relative to it (agent
  // order), every other prey's velocity. pos: 2 per entity; vel: 2 per agent.
  void observe(const double* pos, const double* vel);
  // Agent i's observation as floats into out[0..pred_obs_size()): its own
  // values, then zeros (a prey's is the shorter one).
  void copy_obs(int i, float* out) const;
  // simple_tag's rewards of every agent after a step (the predators' by
  // `mode`, the prey's always the dense one). pos and radius: per entity.
  void reward(MpeReward mode, const double* pos, const double* radius);
  // rewards()[0..n) as floats into out.
  void copy_rewards(int n, float* out) const;
  void clear_rewards();

  // simple_tag agent_reward's `bound` (the soft wall penalty of one |coordinate|).
  static double bound(double x);
  // simple_tag is_collision: centre distance below the sum of the radii.
  static bool is_collision(const double* pa, double ra, const double* pb, double rb);

 private:
  PreyObsLayout layout_;
  int n_agents_ = 0, n_entities_ = 0;
  int pred_obs_ = 0, prey_obs_ = 0;
  std::vector<double> obs_;                // every agent's observation, concatenated
  std::vector<std::size_t> obs_offset_;    // per agent: offset into obs_
  std::vector<double> rewards_;            // per agent
};

// A state of the shared schema as numbers.
struct TagState {
  int step = 0;
  std::vector<double> pos;  // 2 per entity
  std::vector<double> vel;  // 2 per agent
};

// The state JSON {"env": family, "params", "step", "agents", "landmarks"}
// of a world of `rules`' sizes; pos: 2 per entity, vel: 2 per agent; numbers
// as float64 with full precision.
nlohmann::json tag_state_json(const std::string& family, const nlohmann::json& params, int step,
                              const TagRules& rules, const double* pos, const double* vel);
// Reads a state JSON of the schema for the world `family` of `rules`' sizes
// whose params are `params`, normalised as `normalise` normalises a state's
// "params" (throwing for bad ones). Throws Error "<family> state: ..."
// naming the field for anything else: unknown or missing keys, another env,
// other params, a bad step, wrong counts, a coordinate that is not a finite
// number of magnitude at most 1e9.
TagState read_tag_state(const nlohmann::json& s, const std::string& family, const nlohmann::json& params,
                        nlohmann::json (*normalise)(const nlohmann::json&), const TagRules& rules);

}  // namespace seac::sim
