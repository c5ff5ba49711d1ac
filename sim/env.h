// The multi-agent environment interface every world in seac implements.
//
// An environment owns its random generator, its observation / reward buffers
// and its complete state. The calling pattern is
//
//   env.reset(seed);              // or env.reset() to continue the generator
//   while (!env.done()) {
//     env.step(actions);          // num_agents() * action_space().dims() ints or floats
//     env.obs(i); env.rewards();  // read, never copied out by the env
//   }
//
// Buffers are allocated once in the constructor; `step` never allocates.
// All agents of one environment share one observation size and one action
// space (true for every world here), which lets vector environments and the
// learners lay agents out as `[agent][feature]` without padding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/rng.h"

namespace seac::sim {

// Every error raised by `sim` for bad input: one line naming the field and value.
// Control characters that came with the value (a JSON key "a\nb", an id with
// a carriage return) are written as escapes, so the message stays one line.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(one_line(what)) {}
  explicit Error(const char* what) : Error(std::string(what)) {}

  // `s` with \n, \r and other control characters as escapes (\n, \r, \xNN).
  static std::string one_line(const std::string& s);
};

// Throws Error (prefixed by `ctx`) unless a state's params, normalised to
// `theirs`, equal this environment's `mine`; the message names the first
// differing key with both values.
void check_state_params(const std::string& ctx, const nlohmann::json& mine, const nlohmann::json& theirs);

// A box of floats: per-feature lower and upper bounds (may be +-infinity).
struct BoxSpace {
  std::vector<float> low;
  std::vector<float> high;
  int size() const { return static_cast<int>(low.size()); }
};

// One agent's action space. Discrete worlds use `nvec` (a Discrete space is
// `nvec = {n}`, a MultiDiscrete one lists every component). Continuous worlds
// leave `nvec` empty and set `low` / `high`.
struct ActionSpace {
  std::vector<int> nvec;
  std::vector<float> low;
  std::vector<float> high;

  bool discrete() const { return !nvec.empty(); }
  // Number of numbers one agent's action takes in `step`.
  int dims() const {
    return discrete() ? static_cast<int>(nvec.size())
                      : static_cast<int>(low.size());
  }
  // Choices of the first component (the movement action for discrete worlds).
  int n() const { return discrete() ? nvec[0] : 0; }
};

// A joint action as `Env::step` takes it: agent-major,
// `action_space().dims()` numbers per agent, integers for a discrete space
// and floats for a Box. It converts implicitly from either pointer, so that
// `env.step(ints)` and `env.step(floats)` are the same call.
class Actions {
 public:
  Actions(const int* ints) : ints_(ints) {}        // NOLINT: implicit by design
  Actions(const float* floats) : floats_(floats) {}  // NOLINT: implicit by design
  bool is_float() const { return floats_ != nullptr; }
  const int* ints() const { return ints_; }
  const float* floats() const { return floats_; }
  // The same kind of pointer, `offset` numbers further.
  Actions advanced(std::size_t offset) const {
    return floats_ ? Actions(floats_ + offset) : Actions(ints_ + offset);
  }

 private:
  const int* ints_ = nullptr;
  const float* floats_ = nullptr;
};

// Storage for joint actions of `rows` agents (one env's agents, or every
// copy's): integers for a discrete space, floats for a Box. Allocated once;
// `view()` is what `Env::step` and `VectorEnv::step` take.
class ActionBuffer {
 public:
  ActionBuffer() = default;
  ActionBuffer(const ActionSpace& space, std::size_t rows) { resize(space, rows); }
  void resize(const ActionSpace& space, std::size_t rows) {
    float_ = !space.discrete();
    const std::size_t n = rows * static_cast<std::size_t>(space.dims());
    ints_.assign(float_ ? 0 : n, 0);
    floats_.assign(float_ ? n : 0, 0.0f);
  }
  bool is_float() const { return float_; }
  std::size_t size() const { return float_ ? floats_.size() : ints_.size(); }
  int* ints() { return ints_.data(); }
  float* floats() { return floats_.data(); }
  const int* ints() const { return ints_.data(); }
  const float* floats() const { return floats_.data(); }
  Actions view() const { return float_ ? Actions(floats_.data()) : Actions(ints_.data()); }
  operator Actions() const { return view(); }  // NOLINT: implicit by design

 private:
  bool float_ = false;
  std::vector<int> ints_;
  std::vector<float> floats_;
};

class Env {
 public:
  virtual ~Env() = default;
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  // Family name used in state files ("lbf", "rware", "mj-rware", ...).
  virtual std::string family() const = 0;

  int num_agents() const { return num_agents_; }
  int obs_size() const { return obs_size_; }
  const BoxSpace& observation_space() const { return obs_space_; }
  const ActionSpace& action_space() const { return action_space_; }

  // Reseeds the environment's own generator.
  virtual void seed(std::uint64_t seed) = 0;
  // Starts a new episode with the current generator; writes observations.
  virtual void reset() = 0;
  // Seeds, then resets. (Implementations add `using Env::reset;` so that
  // this overload stays visible on the concrete type.)
  void reset(std::uint64_t s) {
    seed(s);
    reset();
  }

  // Applies one joint action: agent-major, `action_space().dims()` numbers
  // per agent, integers when the action space is discrete, floats when it
  // is a Box (a MuJoCo world with `control=continuous`). Actions of the
  // other kind throw `Error` naming the world's kind. Integers out of range
  // throw; floats outside the Box are clipped to it, NaN or infinity throws
  // naming agent and component. Writes observations, rewards and end flags.
  void step(Actions actions);

  // Observation of agent `i`: `obs_size()` floats, valid until the next
  // reset/step/set_state.
  const float* obs(int i) const { return obs_.data() + static_cast<std::size_t>(i) * obs_size_; }
  // All observations, `[agent][feature]`.
  const float* obs_all() const { return obs_.data(); }
  // Rewards of the last step, one per agent.
  const float* rewards() const { return rewards_.data(); }
  // Whether the episode ended in the last step (the environment's own end:
  // upstream's `done`, which for LBF includes its `max_episode_steps`).
  bool done() const { return done_; }
  // Whether the last step ended the episode by a time limit that should be
  // bootstrapped (never set by the grid worlds themselves; see VectorEnv).
  bool truncated() const { return truncated_; }

  // Available actions in the current state, `[agent][action_space().n()]`
  // bytes (1 = available), for a world whose rules forbid some actions
  // (SMAClite: attacking a unit out of range, moving into a cliff); nullptr
  // for the worlds where every action is always available. Valid until the
  // next reset/step/set_state. `step` refuses an unavailable action.
  const std::uint8_t* action_mask() const { return mask_.empty() ? nullptr : mask_.data(); }
  const std::uint8_t* action_mask(int i) const {
    return mask_.empty() ? nullptr : mask_.data() + static_cast<std::size_t>(i) * action_space_.n();
  }

  // The complete state as JSON in the format of `shared/spec/env-state.md`
  // (params included), and its inverse. `set_state` validates everything and
  // throws `Error` naming the field; on error the environment is unchanged.
  virtual nlohmann::json state() const = 0;
  // Simulated seconds since the episode began, for worlds with a physical
  // clock (MuJoCo); -1 for the others.
  virtual double physics_time() const { return -1.0; }
  // What the last step did beyond the state, as a JSON object (empty for
  // the grid worlds; the physics warehouse reports each robot's macro).
  virtual nlohmann::json step_info() const;
  virtual void set_state(const nlohmann::json& state) = 0;

  // Writes observations for the current state (after set_state this is
  // already done; exposed for callers that change nothing else).
  virtual void write_observations() = 0;

  // The environment's own generator (not part of the state JSON; training
  // checkpoints save it beside the state).
  const Rng& rng() const { return rng_; }
  void set_rng(const Rng& r) { rng_ = r; }

 protected:
  Env() = default;
  // Called by constructors once sizes are known; allocates every buffer.
  void init_buffers(int num_agents, BoxSpace obs_space, ActionSpace action_space);
  // The two halves of `step`, called only with the kind `action_space()`
  // takes. A world with a Box action space overrides `step_box`.
  virtual void step_discrete(const int* actions) = 0;
  virtual void step_box(const float* actions);
  // For `step_box`: `actions` clipped to the Box into `out`; NaN or
  // infinity throws Error naming the agent and component.
  void clip_to_box(const float* actions, float* out) const;
  float* obs_mut(int i) { return obs_.data() + static_cast<std::size_t>(i) * obs_size_; }
  float* rewards_mut() { return rewards_.data(); }
  // For a world with masks: allocates the mask (a Discrete space with one
  // component only), every action available until the world writes it.
  void enable_action_mask();
  std::uint8_t* action_mask_mut(int i) { return mask_.data() + static_cast<std::size_t>(i) * action_space_.n(); }
  void set_done(bool d) { done_ = d; }
  void set_truncated(bool t) { truncated_ = t; }

  Rng rng_;

 private:
  int num_agents_ = 0;
  int obs_size_ = 0;
  BoxSpace obs_space_;
  ActionSpace action_space_;
  std::vector<float> obs_;
  std::vector<float> rewards_;
  std::vector<std::uint8_t> mask_;
  bool done_ = false;
  bool truncated_ = false;
};

}  // namespace seac::sim
