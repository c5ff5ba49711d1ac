// seac export RUN_DIR|CHECKPOINT --out policy.pt: every agent's actor and
// critic as TorchScript (agents/torchscript.h), for torch.jit.load.
#include <iostream>
#include <memory>

#include "agents/torchscript.h"
#include "train/commands.h"
#include "train/evaluate.h"
#include "train/trainer.h"

namespace seac::cli {
namespace {

struct ExportCli {
  std::string path;
  std::string out;
  bool best = false;
};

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
  sub->callback([o] {
    train::LoadedPolicy p = train::load_policy(o->path, o->best);
    agents::export_torchscript(*p.learner, o->out);
    std::cout << "exported " << p.checkpoint << " (" << train::shape_text(p.learner->shape()) << ") to " << o->out
              << "\n";
  });
}

}  // namespace seac::cli
