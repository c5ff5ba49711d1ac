// seac envs: lists the environment families, their id grammar and examples.
#include <iostream>

#include <nlohmann/json.hpp>

#include "sim/registry.h"
#include "train/commands.h"

namespace seac::cli {

void add_envs_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("envs", "List environment families, id patterns and examples");
  auto show = std::make_shared<std::string>();
  cmd->add_option("--show", *show, "Print the resolved parameters of one id (JSON)");
  auto args = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--env-arg", *args, "key=value override applied with --show");
  cmd->callback([show, args] {
    if (!show->empty()) {
      const sim::EnvSpec spec = sim::parse_env_id(*show, *args);
      auto env = sim::make_env(spec);
      nlohmann::json j;
      j["id"] = spec.id;
      j["family"] = spec.family;
      j["params"] = spec.params;
      j["agents"] = env->num_agents();
      j["obs_size"] = env->obs_size();
      const sim::ActionSpace& as = env->action_space();
      if (as.discrete()) {
        j["action_space"] = as.nvec;  // nvec: Discrete(n) is [n]
      } else {
        j["action_space"] = {{"type", "Box"}, {"low", as.low}, {"high", as.high}};
      }
      std::cout << j.dump(2) << "\n";
      return;
    }
    for (const auto& f : sim::env_families()) {
      std::cout << f.family << ": " << f.description << "\n  ids: " << f.pattern << "\n  examples:";
      for (const auto& e : f.examples) std::cout << " " << e;
      std::cout << "\n";
    }
    std::cout << "Override any parameter with --env-arg key=value (names as in `seac envs --show ID`).\n";
  });
}

}  // namespace seac::cli
