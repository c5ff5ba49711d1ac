#include "train/evaluate.h"

#include <cmath>
#include <memory>
#include <stdexcept>

#include "sim/vector_env.h"

namespace seac::train {

agents::LearnerShape learner_shape_for(const sim::Env& env, int num_envs, const std::string& what) {
  const auto& as = env.action_space();
  if (as.discrete() && as.dims() != 1)
    throw std::runtime_error(what + ": the learners need one Discrete action or a Box per agent; this environment "
                             "has " + std::to_string(as.dims()) + " discrete action components");
  agents::LearnerShape shape;
  shape.num_agents = env.num_agents();
  shape.obs_size = env.obs_size();
  shape.num_actions = as.discrete() ? as.n() : 0;
  shape.action_dim = as.discrete() ? 0 : as.dims();
  shape.num_envs = num_envs;
  shape.action_masks = env.action_mask() != nullptr;
  return shape;
}

std::string shape_text(const agents::LearnerShape& s) {
  return std::to_string(s.num_agents) + " agents, " + std::to_string(s.obs_size) + " observation features, " +
         (s.continuous() ? "Box(" + std::to_string(s.action_dim) + ")"
                         : "Discrete(" + std::to_string(s.num_actions) + ")");
}

void check_env_fits(const sim::Env& env, const agents::LearnerShape& shape, const std::string& what) {
  const auto& as = env.action_space();
  std::string env_text;
  if (as.discrete() && as.dims() != 1) {
    env_text = std::to_string(env.num_agents()) + " agents, " + std::to_string(env.obs_size()) +
               " observation features, " + std::to_string(as.dims()) + " discrete action components";
  } else {
    const agents::LearnerShape mine = learner_shape_for(env, shape.num_envs, what);
    if (mine.num_agents == shape.num_agents && mine.obs_size == shape.obs_size &&
        mine.num_actions == shape.num_actions && mine.action_dim == shape.action_dim)
      return;
    env_text = shape_text(mine);
  }
  throw std::runtime_error(what + ": the policy (" + shape_text(shape) + ") does not fit the environment (" +
                           env_text + ")");
}

void act_eval(agents::Learner& learner, const float* obs, int n, sim::ActionBuffer& actions, bool greedy,
              const std::uint8_t* mask) {
  if (actions.is_float())
    learner.act_eval(obs, n, actions.floats(), greedy);
  else
    learner.act_eval(obs, n, actions.ints(), greedy, mask);
}

EvalResult evaluate_policy(agents::Learner& learner, const sim::EnvSpec& spec, int time_limit, int episodes,
                           bool greedy, std::uint64_t seed) {
  if (episodes <= 0) throw std::runtime_error("episodes: must be > 0, got " + std::to_string(episodes));
  std::vector<std::unique_ptr<sim::Env>> envs;
  envs.reserve(static_cast<std::size_t>(episodes));
  for (int i = 0; i < episodes; ++i) envs.push_back(sim::make_env(spec));
  check_env_fits(*envs[0], learner.shape(), "evaluation on " + spec.id);
  sim::VectorEnv venv(std::move(envs), time_limit);
  venv.reset(seed);
  learner.seed_eval(seed);  // sampled actions depend on this evaluation's seed only

  const int agents = venv.num_agents();
  EvalResult r;
  r.episodes = episodes;
  r.totals.assign(static_cast<std::size_t>(episodes), 0.0);
  r.agent_means.assign(static_cast<std::size_t>(agents), 0.0);
  std::vector<std::uint8_t> done(static_cast<std::size_t>(episodes), 0);
  sim::ActionBuffer actions(venv.action_space(), static_cast<std::size_t>(episodes) * agents);
  int remaining = episodes;
  double length_sum = 0;
  // Guard against an environment that never ends an episode (no time limit).
  constexpr long kMaxSteps = 10'000'000;
  long steps = 0;
  while (remaining > 0) {
    if (++steps > kMaxSteps)
      throw std::runtime_error("evaluation on " + spec.id + ": no episode end after " + std::to_string(kMaxSteps) +
                               " steps; set a time limit");
    act_eval(learner, venv.obs(), episodes, actions, greedy, venv.action_mask());
    venv.step(actions);
    for (const auto& ep : venv.finished()) {
      const auto e = static_cast<std::size_t>(ep.env);
      if (done[e]) continue;  // a copy that already finished its episode keeps running, ignored
      done[e] = 1;
      --remaining;
      double total = 0;
      for (int a = 0; a < agents; ++a) {
        total += ep.returns[static_cast<std::size_t>(a)];
        r.agent_means[static_cast<std::size_t>(a)] += ep.returns[static_cast<std::size_t>(a)];
      }
      r.totals[e] = total;
      length_sum += ep.length;
    }
  }
  double sum = 0;
  for (double t : r.totals) sum += t;
  r.mean = sum / episodes;
  double sq = 0;
  for (double t : r.totals) sq += (t - r.mean) * (t - r.mean);
  r.std = std::sqrt(sq / episodes);
  for (auto& m : r.agent_means) m /= episodes;
  r.mean_length = length_sum / episodes;
  return r;
}

}  // namespace seac::train
