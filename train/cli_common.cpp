#include "train/cli_common.h"

#include <stdexcept>

#include "train/presets.h"

namespace seac::cli {

std::vector<CLI::Option*> add_run_options(CLI::App& app, RunOptions& o) {
  std::string preset_list;
  for (const auto& p : train::presets()) preset_list += (preset_list.empty() ? "" : ", ") + p.name;
  std::vector<CLI::Option*> v;
  auto* preset = app.add_option("--preset", o.preset, "a named task (the paper's, then continuous control): " + preset_list);
  auto* env = app.add_option("--env", o.env, "environment id (see `seac envs`), e.g. Foraging-8x8-2p-1f-v3");
  preset->excludes(env);
  v.push_back(preset);
  v.push_back(env);
  v.push_back(app.add_option("--env-arg", o.env_args, "environment parameter override key=value (repeatable)")
                  ->allow_extra_args(false));
  v.push_back(app.add_option("--time-limit", o.time_limit,
                             "SEAC TimeLimit wrapper in steps, 0 for none (default: the preset's; with --env "
                             "25 for Foraging and mpe- ids as upstream, else 0)"));
  v.push_back(app.add_option("--algo", o.algo, "seac | iac | snac | iql | seql")->capture_default_str());
  v.push_back(app.add_option("--steps", o.steps, "budget in timesteps over all env copies (e.g. 5e7)"));
  v.push_back(app.add_option("--seed", o.seed, "seed: env copy i gets seed+i")->capture_default_str());
  v.push_back(app.add_option("--set", o.sets,
                             "key=value: any hyperparameter (lr, num_processes, ...) or trainer key "
                             "(log_interval, eval_interval, eval_episodes, save_interval) (repeatable)")
                  ->allow_extra_args(false));
  return v;
}

train::TrainConfig make_config(const RunOptions& o, const std::string& default_steps) {
  train::TrainConfig c;
  std::string steps = o.steps;
  if (!o.preset.empty()) {
    const train::Preset& p = train::find_preset(o.preset);
    c.preset = p.name;
    c.env_id = p.env_id;
    c.time_limit = p.time_limit;
    const bool q = agents::is_q_learner(agents::parse_algo(o.algo));
    if (steps.empty())
      steps = default_steps.empty() ? std::to_string(q && p.q_steps > 0 ? p.q_steps : p.steps) : default_steps;
  } else if (!o.env.empty()) {
    c.env_id = o.env;
    // SEAC's 25-step TimeLimit: foraging (as upstream's LBF configs) and MPE
    // (the paper's 25-step predator-prey; MPE itself never ends).
    c.time_limit = o.env.rfind("Foraging", 0) == 0 || o.env.rfind("mpe-", 0) == 0 ? 25 : 0;
    if (steps.empty()) steps = default_steps;
    if (steps.empty()) throw std::runtime_error("--steps: required with --env (no preset budget)");
  } else {
    throw std::runtime_error("no task: give --preset NAME or --env ID");
  }
  if (o.time_limit != -1) {
    if (o.time_limit < 0) throw std::runtime_error("--time-limit: must be >= 0, got " + std::to_string(o.time_limit));
    c.time_limit = o.time_limit;
  }
  std::vector<std::string> sets = o.sets;
  c.env_args = o.env_args;
  if (!o.preset.empty()) {
    const train::Preset& p = train::find_preset(o.preset);
    c.env_args.insert(c.env_args.begin(), p.env_args.begin(), p.env_args.end());
    sets.insert(sets.begin(), p.sets.begin(), p.sets.end());
    if (agents::is_q_learner(agents::parse_algo(o.algo)))
      sets.insert(sets.begin() + static_cast<std::ptrdiff_t>(p.sets.size()), p.q_sets.begin(), p.q_sets.end());
  }
  // IQL / SEQL start from upstream seql's defaults (lr, hidden, ...), which
  // the preset's and the user's --set then override.
  c.hp = agents::Hyperparams::for_algo(agents::parse_algo(o.algo));
  c.seed = o.seed;
  c.steps = train::parse_int_field("--steps", steps);
  for (const auto& kv : sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::runtime_error("--set: expected key=value, got '" + kv + "'");
    if (kv.substr(0, eq) == "algo")
      throw std::runtime_error("--set algo=...: choose the algorithm with --algo (got '" + kv + "')");
    c.set(kv.substr(0, eq), kv.substr(eq + 1));
  }
  c.resolve_defaults();
  c.validate();
  return c;
}

}  // namespace seac::cli
