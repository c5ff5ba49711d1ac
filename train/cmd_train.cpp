// seac train: a fresh run (--preset/--env ...) or --resume RUN_DIR.
#include <cstdlib>
#include <iostream>
#include <memory>

#include "train/cli_common.h"
#include "train/commands.h"
#include "train/trainer.h"

namespace seac::cli {
namespace {

struct TrainCli {
  RunOptions run;
  std::string out;
  std::string resume;
  std::string video_every;
  bool quiet = false;
};

std::string default_out(const train::TrainConfig& c) {
  return "runs/" + (c.preset.empty() ? c.env_id : c.preset) + "-" + agents::algo_name(c.hp.algo) + "-seed" +
         std::to_string(c.seed);
}

void print_summary(const train::TrainSummary& s, const std::string& dir) {
  if (s.session_timesteps == 0 && !s.interrupted) {
    std::cout << "seac: " << dir << " is already at its budget of " << s.timesteps
              << " timesteps; pass --steps N to continue it further\n";
    return;
  }
  if (s.interrupted) {
    std::cout << "seac: interrupted at " << s.timesteps << " timesteps; checkpoint " << s.last_checkpoint
              << "; continue with: seac train --resume " << dir << "\n";
    return;
  }
  std::cout << "seac: " << (s.interrupted ? "stopped" : "finished") << " at " << s.timesteps << " timesteps ("
            << s.session_timesteps << " this session, " << static_cast<long long>(s.timesteps_per_second + 0.5)
            << " timesteps/s)";
  if (!s.last_checkpoint.empty()) std::cout << "; checkpoint " << s.last_checkpoint;
  std::cout << "; run directory " << dir << "\n";
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto o = std::make_shared<TrainCli>();
  CLI::App* sub = app.add_subcommand(
      "train", "Train SEAC/IAC/SNAC/IQL/SEQL on a task, writing a run directory (config.json, metrics.csv, "
               "TensorBoard events, checkpoints); --resume continues one");
  auto run_opts = add_run_options(*sub, o->run);
  auto* out = sub->add_option("--out", o->out,
                              "run directory (default runs/<task>-<algo>-seed<S>); an existing non-empty "
                              "directory is never overwritten");
  auto* resume = sub->add_option("--resume", o->resume,
                                 "continue RUN_DIR from its latest checkpoint (only --steps may change)");
  sub->add_flag("--quiet", o->quiet, "no progress lines");
  sub->add_option("--video-every", o->video_every,
                  "record one greedy evaluation episode to RUN_DIR/videos/step-<T>.mp4 every N timesteps "
                  "(also with --resume; 0 = never)");
  for (auto* opt : run_opts)
    if (opt->get_name() != "--steps") resume->excludes(opt);
  resume->excludes(out);
  sub->callback([o] {
    train::TrainOptions topt;
    topt.log = o->quiet ? nullptr : &std::cout;
    topt.handle_signals = true;
    if (!o->video_every.empty()) {
      topt.video_every = train::parse_int_field("--video-every", o->video_every);
      if (topt.video_every < 0)
        throw std::runtime_error("--video-every must be >= 0, got " + o->video_every);
      if (topt.video_every > 0) topt.video_hook = record_training_video;
    }
    train::TrainSummary s;
    std::string dir;
    if (!o->resume.empty()) {
      std::optional<std::int64_t> steps;
      if (!o->run.steps.empty()) steps = train::parse_int_field("--steps", o->run.steps);
      dir = o->resume;
      s = train::resume(o->resume, steps, topt);
    } else {
      const train::TrainConfig cfg = make_config(o->run);
      dir = o->out.empty() ? default_out(cfg) : o->out;
      topt.out_dir = dir;
      s = train::train(cfg, topt);
    }
    print_summary(s, dir);
    if (s.interrupted) std::exit(130);
  });
}

}  // namespace seac::cli
