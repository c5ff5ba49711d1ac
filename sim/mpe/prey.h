// The prey of the predator-prey worlds (mpe-simple-tag-v0 and the MuJoCo
// predator-prey): who chooses its actions. The prey is part of the world,
// not a learner; it acts with MPE's discrete action set (0 none, 1 +x, 2 -x,
// 3 +y, 4 -y) on simple_tag's prey observation in float64:
//   own velocity (2), own position (2), every landmark's position relative to
//   it (2 each), every other agent's position relative to it (predators in
//   order, then the other prey; 2 each), every other prey's velocity (2 each).
//
// Kinds (the worlds' `prey` parameter):
// - trained: a policy this project trained on simple_tag's dense reward
//   against learning predators (scripts/train-prey), frozen and shipped as
//   models/prey/trained.json (format below); it samples its action from the
//   policy's softmax with the environment's own generator. The SEAC paper's
//   setting ("a slowly moving agent pretrained with MADDPG").
// - scripted: flees. It takes the action whose direction best agrees with
//   the sum of (prey - other) / |prey - other|^2 over the predators and the
//   landmarks, plus a push 1 / gap from each border of [-1, 1]^2 (gap to
//   that border, at least 0.05). Deterministic.
// - random: a uniform action from the environment's generator every step.
// - still: no-op.
//
// Policy file (JSON, "format": "seac-actor-mlp-1"): "obs_size", "actions",
// "hidden" (the sizes of the hidden layers) and "layers": a list of
// {"weight": [out][in], "bias": [out]}; ReLU after every layer but the last,
// whose outputs are the logits. `seac export RUN --actor K --inputs N` writes
// one from a trained run (train/cmd_export.cpp).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/rng.h"

namespace seac::sim {

enum class PreyKind { kTrained, kScripted, kRandom, kStill };

const char* prey_kind_name(PreyKind k);
// nullopt for a name that is none of trained|scripted|random|still.
std::optional<PreyKind> parse_prey_kind(const std::string& name);
// "\"trained\", \"scripted\", \"random\" or \"still\"" for error messages.
const char* prey_kind_names();

// The shipped trained prey, relative to models_dir().
inline constexpr const char* kTrainedPreyFile = "prey/trained.json";
// The command that regenerates it (named by the missing-file error).
inline constexpr const char* kTrainedPreyCommand = "scripts/train-prey";

// The sizes a prey observation is made of (simple_tag's layout above).
struct PreyObsLayout {
  int num_adversaries = 3;
  int num_good = 1;
  int num_obstacles = 2;
  int size() const { return 4 + 2 * num_obstacles + 2 * (num_adversaries + num_good - 1) + 2 * (num_good - 1); }
};

// Chooses the prey's actions. Called once per step per prey before the world
// moves; must not allocate (Env::step does not). Set one on a world with its
// set_prey_policy to replace the `prey` parameter's choice.
class PreyPolicy {
 public:
  virtual ~PreyPolicy() = default;
  // Action (0..4) of prey `k` (0-based among the prey) seeing `obs` (its
  // float64 observation, `obs_size` values). `rng` is the environment's own.
  virtual int act(int k, const double* obs, int obs_size, Rng& rng) = 0;
};

// A feed-forward ReLU policy read from a seac-actor-mlp-1 file.
class MlpPrey final : public PreyPolicy {
 public:
  // Throws Error naming `what` (the file) and the field for a malformed file.
  MlpPrey(const nlohmann::json& file, const std::string& what);
  int act(int k, const double* obs, int obs_size, Rng& rng) override;
  int obs_size() const { return obs_size_; }
  // Logits of one observation (for tests), `actions()` values into `out`.
  void logits(const double* obs, float* out);
  int actions() const { return actions_; }

 private:
  struct Layer {
    int in = 0, out = 0;
    std::vector<float> w;  // [in][out] (the file's [out][in], transposed)
    std::vector<float> b;
  };
  std::string what_;
  int obs_size_ = 0, actions_ = 0;
  std::vector<Layer> layers_;
  std::vector<float> a_, b_;  // scratch, the widest layer
};

// The shared, read-only trained prey of models/prey/trained.json, loaded once
// per process. Its obs size must be `obs_size`; a missing file names the file
// and kTrainedPreyCommand, a file of another size says both sizes.
std::shared_ptr<const MlpPrey> trained_prey(int obs_size);

// The built-in policy of a kind for a world of `layout` (nullptr for still).
// The trained kind copies the shared network (its scratch is per copy).
std::unique_ptr<PreyPolicy> make_prey_policy(PreyKind kind, const PreyObsLayout& layout);

}  // namespace seac::sim
