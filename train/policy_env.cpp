#include "train/policy_env.h"

#include <stdexcept>

#include "agents/learner.h"
#include "sim/registry.h"
#include "train/evaluate.h"

namespace seac::cli {

PolicyEnv make_policy_env(const std::string& command, const std::string& checkpoint, bool best, bool greedy,
                          const std::string& env_id, const std::vector<std::string>& env_args,
                          int max_steps_override) {
  PolicyEnv p;
  p.env_id = env_id;
  std::vector<std::string> args = env_args;
  if (!checkpoint.empty()) {
    p.loaded = std::make_unique<train::LoadedPolicy>(train::load_policy(checkpoint, best));
    if (p.env_id.empty()) {
      p.env_id = p.loaded->config.env_id;
      args = p.loaded->config.env_args;
      args.insert(args.end(), env_args.begin(), env_args.end());
    }
    p.max_steps = p.loaded->config.time_limit;
  } else if (p.env_id.empty()) {
    throw std::runtime_error(command + ": give --env ID (or --checkpoint RUN_DIR)");
  }
  if (max_steps_override >= 0) p.max_steps = max_steps_override;

  p.env = sim::make_env(p.env_id, args);
  if (p.loaded) {
    train::check_env_fits(*p.env, p.loaded->learner->shape(),
                          command + ": checkpoint " + p.loaded->checkpoint + " on " + p.env_id);
    agents::Learner* learner = p.loaded->learner.get();
    p.policy = [learner, greedy](const sim::Env& e, sim::ActionBuffer& actions) {
      train::act_eval(*learner, e.obs_all(), 1, actions, greedy, e.action_mask());
    };
  }
  return p;
}

}  // namespace seac::cli
