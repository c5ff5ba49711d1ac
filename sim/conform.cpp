#include "sim/conform.h"

#include <exception>
#include <optional>
#include <vector>

#include "sim/json_int.h"
#include "sim/mpe/simple_tag.h"
#include "sim/smaclite/smaclite_env.h"
#include "sim/registry.h"

namespace seac::sim {
namespace {

using nlohmann::json;

json observations(const Env& env) {
  json all = json::array();
  for (int i = 0; i < env.num_agents(); ++i) {
    const float* o = env.obs(i);
    json row = json::array();
    for (int k = 0; k < env.obs_size(); ++k) row.push_back(static_cast<double>(o[k]));
    all.push_back(std::move(row));
  }
  return all;
}

// Flattens "actions" into the agent-major integers Env::step takes: a plain
// integer per agent, or a list [action, bit, ...] per agent for multi-discrete
// action spaces (warehouse messages).
std::vector<int> flatten_actions(const json& actions, const Env& env) {
  if (!actions.is_array())
    throw Error("\"actions\" must be a list, got " + actions.dump());
  const int n = env.num_agents();
  if (static_cast<int>(actions.size()) != n)
    throw Error("\"actions\" has " + std::to_string(actions.size()) + " entries for " +
                std::to_string(n) + " agents");
  const ActionSpace& space = env.action_space();
  const int dims = space.dims();
  std::vector<int> flat;
  flat.reserve(static_cast<std::size_t>(n * dims));
  for (int i = 0; i < n; ++i) {
    const json& a = actions[static_cast<std::size_t>(i)];
    std::vector<json> parts;
    if (a.is_array()) {
      parts.assign(a.begin(), a.end());
    } else {
      parts.push_back(a);
    }
    if (static_cast<int>(parts.size()) != dims)
      throw Error("action of agent " + std::to_string(i) + " must have " + std::to_string(dims) +
                  (dims == 1 ? " integer" : " integers (action and message bits)") + ", got " + a.dump());
    for (int k = 0; k < dims; ++k) {
      const json& v = parts[static_cast<std::size_t>(k)];
      const std::optional<int> checked = json_integer<int>(v);
      if (!checked) throw Error("action of agent " + std::to_string(i) + " must be an integer, got " + v.dump());
      const int value = *checked;
      const int limit = space.nvec[static_cast<std::size_t>(k)];
      if (value < 0 || value >= limit)
        throw Error("action of agent " + std::to_string(i) + " is out of range: " + v.dump() +
                    " (valid 0.." + std::to_string(limit - 1) + ")");
      flat.push_back(value);
    }
  }
  return flat;
}

// MPE (shared/spec/env-state.md): every agent of the world acts and is
// answered for, predators and prey in upstream's order, and observations and
// rewards are the float64 values (predators and prey differ in size).
json mpe_case(MpeSimpleTagEnv& env, const json& actions) {
  if (!actions.is_array()) throw Error("\"actions\" must be a list, got " + actions.dump());
  const int n = env.num_world_agents();
  if (static_cast<int>(actions.size()) != n)
    throw Error("\"actions\" has " + std::to_string(actions.size()) + " entries for " + std::to_string(n) +
                " agents (every MPE agent: predators, then prey)");
  std::vector<int> flat;
  flat.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const json& v = actions[static_cast<std::size_t>(i)];
    const std::optional<int> a = json_integer<int>(v);
    if (!a) throw Error("action of agent " + std::to_string(i) + " must be an integer, got " + v.dump());
    if (*a < 0 || *a >= MpeSimpleTagEnv::kActions)
      throw Error("action of agent " + std::to_string(i) + " is out of range: " + v.dump() + " (valid 0.." +
                  std::to_string(MpeSimpleTagEnv::kActions - 1) + ")");
    flat.push_back(*a);
  }
  const auto world_obs = [&env] {
    json all = json::array();
    for (int i = 0; i < env.num_world_agents(); ++i)
      all.push_back(std::vector<double>(env.world_obs(i), env.world_obs(i) + env.world_obs_size(i)));
    return all;
  };
  json out;
  out["obs"] = world_obs();
  env.step_all(flat.data());
  out["rewards"] = std::vector<double>(env.world_rewards(), env.world_rewards() + n);
  out["done"] = env.episode_over();
  out["next_state"] = env.state();
  out["next_obs"] = world_obs();
  return out;
}

// SMAClite: as the grid worlds, plus the available actions before and after
// the step (upstream's get_avail_actions), the float64 dense reward upstream's
// step() returns, truncated and battle_won.
json smaclite_case(SmacliteEnv& env, const json& actions_json) {
  const std::vector<int> actions = flatten_actions(actions_json, env);
  const auto masks = [&env] {
    json all = json::array();
    for (int i = 0; i < env.num_agents(); ++i) {
      std::string s;
      for (int k = 0; k < env.action_space().n(); ++k) s += env.action_mask(i)[k] ? '1' : '0';
      all.push_back(s);
    }
    return all;
  };
  json out;
  out["obs"] = observations(env);
  out["avail"] = masks();
  env.step(actions.data());
  json rewards = json::array();
  for (int i = 0; i < env.num_agents(); ++i) rewards.push_back(static_cast<double>(env.rewards()[i]));
  out["rewards"] = std::move(rewards);
  out["dense_reward"] = env.dense_reward();
  out["done"] = env.done();
  out["truncated"] = env.truncated();
  out["battle_won"] = env.battle_won();
  out["next_state"] = env.state();
  out["next_obs"] = observations(env);
  out["next_avail"] = masks();
  return out;
}

}  // namespace

json conform_case(const std::string& line) {
  try {
    json in = parse_json_limited(line);
    if (in.is_discarded()) throw Error("line is not valid JSON");
    if (!in.is_object()) throw Error("line must be a JSON object, got " + std::string(in.type_name()));
    // Other keys on the case line (a reference file's "id", "obs", ...) are
    // ignored; the state itself is checked strictly.
    if (!in.contains("state")) throw Error("missing field \"state\"");
    if (!in.contains("actions")) throw Error("missing field \"actions\"");
    std::unique_ptr<Env> env = make_env_from_state(in["state"]);
    if (auto* mpe = dynamic_cast<MpeSimpleTagEnv*>(env.get())) return mpe_case(*mpe, in["actions"]);
    if (auto* smac = dynamic_cast<SmacliteEnv*>(env.get())) return smaclite_case(*smac, in["actions"]);
    const std::vector<int> actions = flatten_actions(in["actions"], *env);
    json out;
    out["obs"] = observations(*env);
    env->step(actions.data());
    json rewards = json::array();
    for (int i = 0; i < env->num_agents(); ++i) rewards.push_back(static_cast<double>(env->rewards()[i]));
    out["rewards"] = std::move(rewards);
    out["done"] = env->done();
    out["next_state"] = env->state();
    out["next_obs"] = observations(*env);
    return out;
  } catch (const std::exception& e) {
    return json{{"error", e.what()}};
  }
}

int conform_stream(std::istream& in, std::ostream& out) {
  int errors = 0;
  std::string line;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    json answer = conform_case(line);
    if (answer.contains("error")) ++errors;
    // One answer per line, flushed, so a driver may feed lines one at a time.
    out << answer.dump(-1, ' ', false, json::error_handler_t::replace) << std::endl;
  }
  out.flush();
  return errors;
}

}  // namespace seac::sim
