// seac export RUN_DIR|CHECKPOINT --out policy.pt: every agent's actor and
// critic as TorchScript (agents/torchscript.h), for torch.jit.load.
// seac export ... --actor K [--inputs N] --out actor.json: agent K's actor as
// a seac-actor-mlp-1 file (sim/mpe/prey.h), the format of the predator-prey
// worlds' frozen trained prey.
#include <iostream>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "agents/actor_layers.h"
#include "agents/torchscript.h"
#include "train/commands.h"
#include "train/evaluate.h"
#include "train/run_dir.h"
#include "train/trainer.h"

namespace seac::cli {
namespace {

struct ExportCli {
  std::string path;
  std::string out;
  bool best = false;
  std::optional<int> actor;
  std::optional<int> inputs;
};

// Agent `agent`'s actor, its first `inputs` observation values only.
std::string actor_json(agents::Learner& learner, int agent, int inputs, const std::string& checkpoint) {
  const agents::LearnerShape& shape = learner.shape();
  if (shape.continuous())
    throw std::runtime_error("--actor: " + checkpoint + " holds a continuous (Gaussian) policy; the " +
                             "seac-actor-mlp-1 format is for discrete (Categorical) actors");
  if (inputs < 1 || inputs > shape.obs_size)
    throw std::runtime_error("--inputs must be in [1, " + std::to_string(shape.obs_size) + "] (the observation size of " +
                             checkpoint + "), got " + std::to_string(inputs));
  std::vector<agents::DenseLayer> layers = agents::actor_layers(learner, agent);
  nlohmann::json hidden = nlohmann::json::array(), jl = nlohmann::json::array();
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const agents::DenseLayer& d = layers[l];
    const int in = l == 0 ? inputs : d.in;
    nlohmann::json w = nlohmann::json::array();
    for (int r = 0; r < d.out; ++r) {
      const float* row = d.weight.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(d.in);
      w.push_back(std::vector<float>(row, row + in));
    }
    jl.push_back({{"weight", std::move(w)}, {"bias", d.bias}});
    if (l + 1 < layers.size()) hidden.push_back(d.out);
  }
  return nlohmann::json{{"format", "seac-actor-mlp-1"},
                        {"source", checkpoint},
                        {"agent", agent},
                        {"obs_size", inputs},
                        {"actions", shape.num_actions},
                        {"hidden", std::move(hidden)},
                        {"layers", std::move(jl)}}
             .dump() +
         "\n";
}

}  // namespace

void add_export_command(CLI::App& app) {
  auto o = std::make_shared<ExportCli>();
  CLI::App* sub = app.add_subcommand(
      "export", "Write a run's latest (or --best) checkpoint as TorchScript: forward(obs [n, agents, obs]) gives "
                "logits [n, agents, actions] (continuous: Gaussian means [n, agents, action_dim], log_std attribute) "
                "and values [n, agents]; load with torch.jit.load");
  sub->add_option("path", o->path, "RUN_DIR or RUN_DIR/checkpoints/step-<T>")->required();
  sub->add_option("--out", o->out, "TorchScript file to write (e.g. policy.pt)")->required();
  sub->add_flag("--best", o->best, "use the run's best checkpoint by evaluation return");
  auto* actor = sub->add_option("--actor", o->actor,
                                "write agent K's actor only, as a seac-actor-mlp-1 JSON file (the format of the "
                                "predator-prey worlds' trained prey, models/prey/trained.json)");
  sub->add_option("--inputs", o->inputs,
                  "with --actor: keep the first N observation inputs only (a prey trained with learners=all sees "
                  "its observation followed by constant zeros)")
      ->needs(actor);
  sub->callback([o] {
    train::LoadedPolicy p = train::load_policy(o->path, o->best);
    if (o->actor) {
      const int inputs = o->inputs.value_or(p.learner->shape().obs_size);
      train::write_file_atomic(o->out, actor_json(*p.learner, *o->actor, inputs, p.checkpoint));
      std::cout << "exported the actor of agent " << *o->actor << " of " << p.checkpoint << " (" << inputs
                << " inputs) to " << o->out << "\n";
      return;
    }
    agents::export_torchscript(*p.learner, o->out);
    std::cout << "exported " << p.checkpoint << " (" << train::shape_text(p.learner->shape()) << ") to " << o->out
              << "\n";
  });
}

}  // namespace seac::cli
