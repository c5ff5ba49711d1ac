#include "train/presets.h"

#include <stdexcept>

namespace seac::train {

// Upstream trains LBF tasks with `time_limit: 25` on top of the environment's
// own 50-step end (so the end at 25 is a truncation, bootstrapped), and RWARE
// tasks with `time_limit: 500`, equal to the environment's own `max_steps`,
// so the wrapper never truncates there: 0 (the environment's end, a true end)
// is the same behaviour. Upstream's LBF configs use the fully observed ids
// (no "-2s"). Step budgets: `num_env_steps` of seac/configs/foraging*.yaml and
// rware*.yaml.
//
// IQL / SEQL (upstream seac/seql/train.py, lbf_train.py, rware_train.py)
// count episodes: 120,000 by default, of at most 25 steps on LBF (the same
// 25-step limit as above) and 500 on RWARE, and anneal epsilon over
// num_episodes * 20 steps for 25-step episodes (num_episodes * 500 else).
// As timesteps: 2.4M on LBF (that annealing horizon; LBF episodes often end
// before 25 steps) and 60M on RWARE. RWARE uses lr 5e-5 (train.py's note
// "use 5e-5 for RWARE"), LBF the default 1e-4.
constexpr std::int64_t kLbfQSteps = 2'400'000;
constexpr std::int64_t kRwareQSteps = 60'000'000;
constexpr const char* kRwareQLr = "lr=5e-5";

const std::vector<Preset>& presets() {
  static const std::vector<Preset> list = {
      {"lbf-10x10-3p-3f", "Foraging-10x10-3p-3f-v3", 25, 50'000'000, "seac/configs/foraging1.yaml", {}, {},
       kLbfQSteps, {}},
      {"lbf-15x15-3p-4f", "Foraging-15x15-3p-4f-v3", 25, 50'000'000, "seac/configs/foraging2.yaml", {}, {},
       kLbfQSteps, {}},
      {"lbf-12x12-2p-1f", "Foraging-12x12-2p-1f-v3", 25, 50'000'000, "seac/configs/foraging3.yaml", {}, {},
       kLbfQSteps, {}},
      {"lbf-12x12-2p-1f-coop", "Foraging-12x12-2p-1f-coop-v3", 25, 50'000'000, "seac/configs/foraging4.yaml", {},
       {}, kLbfQSteps, {}},
      {"lbf-8x8-2p-2f-coop", "Foraging-8x8-2p-2f-coop-v3", 25, 50'000'000, "seac/configs/foraging5.yaml", {}, {},
       kLbfQSteps, {}},
      {"rware-tiny-4ag", "rware-tiny-4ag-v2", 0, 40'000'000, "seac/configs/rware1.yaml", {}, {}, kRwareQSteps,
       {kRwareQLr}},
      {"rware-tiny-2ag", "rware-tiny-2ag-v2", 0, 80'000'000, "seac/configs/rware2.yaml", {}, {}, kRwareQSteps,
       {kRwareQLr}},
      {"rware-tiny-2ag-hard", "rware-tiny-2ag-hard-v2", 0, 120'000'000, "seac/configs/rware3.yaml", {}, {},
       kRwareQSteps, {kRwareQLr}},
      {"rware-small-4ag", "rware-small-4ag-v2", 0, 150'000'000, "seac/configs/rware4.yaml", {}, {}, kRwareQSteps,
       {kRwareQLr}},
      // The paper's Predator Prey (sparse simple_tag, 3 predators, the
      // trained prey), on the exact MPE port and on the MuJoCo world
      // calibrated against it. No upstream config: the paper's
      // hyperparameters except use_proper_time_limits=false. Every episode
      // ends at the worlds' own 25-step max_cycles, a truncation, and
      // upstream's time-limit bootstrapping then anchors no value: measured,
      // the critic diverged and no predator learned even to reach a still
      // prey (train/README.md, "Episodes that only end by a time limit").
      // Budget 10M timesteps (ours; the paper states none for this task).
      {"pp-sparse", "mpe-simple-tag-v0", 0, 10'000'000, "SEAC paper: Predator Prey (sparse), MPE port", {},
       {"use_proper_time_limits=false"}},
      {"mj-pp-sparse", "mj-predator-prey-v1", 0, 10'000'000, "SEAC paper: Predator Prey (sparse), MuJoCo world", {},
       {"use_proper_time_limits=false"}},
      // The paper's SMAC task: 3m with the sparse reward (+1 win, -1 loss,
      // 0 otherwise, at the last step), here on the exact SMAClite port with
      // SMAC's 60-step limit as a truncation (the world's own end: no
      // wrapper). No upstream config: the paper's hyperparameters. Budget
      // 10M timesteps (ours; the reference code has no SMAC config).
      {"smac-3m-sparse", "smaclite-3m-v0", 0, 10'000'000, "SEAC paper: SMAC 3m (sparse), SMAClite port", {}, {}},
      // Continuous control (this project's tasks, no upstream config): the
      // paper's hyperparameters (agents/hyperparams.h) with diagonal-Gaussian
      // policies, except entropy_coef 0 (and, for predator-prey,
      // use_proper_time_limits=false as pp-sparse above). Actions are clipped to the Box, so a
      // standard deviation beyond the Box costs the policy nothing, and Adam
      // turns any entropy bonus into a steady climb of log std: measured on
      // mj-pp-continuous (SEAC, seed 0, on mj-predator-prey-v0, which v1
      // replaced), entropy_coef 0.01 took the per-agent entropy from 2.8
      // to 23 (log std ~10) in 10M timesteps and
      // 0.001 from 2.8 to 8.5 in 3M, with random saturated actions that
      // leave the arena; 0 lets it fall slowly (2.8 to 2.0 in 3M; the rows
      // are in docs/data/pp-continuous-entropy-coef.csv). The
      // common continuous-control choice is the same (SB3's A2C/PPO and
      // CleanRL's MuJoCo PPO use 0). The worlds end their own episodes
      // (predator-prey's 25-step max_cycles is a truncation, rware's 500
      // steps a true end), so no wrapper. Budgets: 10M for predator-prey
      // (measured curves in the README), 20M for the warehouse (issue 8's
      // bound).
      {"mj-pp-continuous", "mj-predator-prey-v1", 0, 10'000'000, "this project: continuous predator-prey",
       {"control=continuous"}, {"entropy_coef=0", "use_proper_time_limits=false"}},
      {"mj-rware-tiny-2ag-continuous", "mj-rware-tiny-2ag-v1", 0, 20'000'000,
       "this project: continuous physics warehouse", {"control=continuous"}, {"entropy_coef=0"}},
  };
  return list;
}

const Preset& find_preset(const std::string& name) {
  for (const auto& p : presets())
    if (p.name == name) return p;
  std::string valid;
  for (const auto& p : presets()) valid += (valid.empty() ? "" : ", ") + p.name;
  throw std::runtime_error("unknown preset '" + name + "' (valid: " + valid + ")");
}

}  // namespace seac::train
