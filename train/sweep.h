// `seac reproduce`: an experiment file (TOML, e.g. experiments/paper.toml)
// expanded into runs, one `seac train` run directory per task/algorithm/seed,
// executed by a local scheduler (N processes at once) that resumes what was
// interrupted, evaluates every finished run once, and reports each failure
// without stopping the others.
//
//   DIR/sweep.json                          the experiment file's path, its contents, budget scale
//   DIR/<task>/<algo>/seed<S>/              a `seac train` run directory
//   DIR/<task>/<algo>/seed<S>/final-eval.json   `seac eval --json` after training (done marker)
//   DIR/<task>/<algo>/seed<S>.log           the run's output (appended on every attempt)
//   DIR/<task>/<algo>/seed<S>.failed        the last error line of a failed attempt
//   DIR/<task>/<algo>/seed<S>.lock          pid of the scheduler running it
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace seac::train {

struct PaperValue {
  double mean = 0, std = 0;
};

struct ExperimentTask {
  std::string name;      // e.g. "lbf-12x12-2p-1f" (a path component)
  std::string preset;    // a `seac train --preset`
  std::int64_t steps = 0;                  // budget (default: the preset's)
  bool steps_given = false;                // false: IQL/SEQL take the preset's q_steps
  std::vector<std::string> algos;          // seac, iac, snac
  std::vector<std::string> sets;           // extra --set key=value
  std::map<std::string, PaperValue> paper; // algo -> the paper's Table 2 value, if any
  std::string source;                      // where the paper values come from
};

struct Experiment {
  std::string path;  // the file
  std::string text;  // its contents
  std::string title;
  std::vector<std::int64_t> seeds;
  int eval_episodes = 100;
  bool eval_greedy = false;
  std::vector<ExperimentTask> tasks;
};

// Parses an experiment file; throws std::runtime_error "FILE: field: problem".
Experiment load_experiment(const std::string& path);
Experiment parse_experiment(const std::string& text, const std::string& path);

struct SweepRun {
  std::string task, algo;
  std::int64_t seed = 0;
  std::string preset;
  std::int64_t steps = 0;  // after --budget-scale
  std::vector<std::string> sets;
  int eval_episodes = 100;
  bool eval_greedy = false;
  std::string dir;  // DIR/<task>/<algo>/seed<S>
  std::string key() const;  // "<task>/<algo>/<seed>", what --only matches
};

// Every task/algo/seed whose key matches one of `only` (fnmatch globs; empty:
// all). Throws std::runtime_error when a glob matches nothing.
std::vector<SweepRun> expand_runs(const Experiment& e, const std::string& out_dir,
                                  const std::vector<std::string>& only, double budget_scale);

enum class RunState { kMissing, kRunning, kInterrupted, kTrained, kFailed, kDone };
const char* run_state_name(RunState s);
struct RunStatus {
  RunState state = RunState::kMissing;
  std::int64_t timesteps = 0;  // of the latest checkpoint
  std::string detail;          // failure line, or eval mean for done runs
};
RunStatus run_status(const SweepRun& r);

// Writes DIR/curve.csv (train/metrics.h's curve_csv) from DIR/metrics.csv,
// atomically; false, writing nothing, when DIR has no metrics.csv. A finished
// sweep run keeps it (the report draws from it), so that a clean clone of the
// results can be reported again. Throws naming the file when metrics.csv
// cannot be read.
bool write_run_curve(const std::string& dir);

// Writes DIR/sweep.json, or checks an existing one: the same budget scale,
// and every run both experiment files define defined the same way (tasks and
// seeds may be added, paper values and titles may change; the file is then
// updated). Throws naming the difference.
void prepare_sweep_dir(const Experiment& e, const std::string& out_dir, double budget_scale);
// The experiment and budget scale a sweep directory was started with.
struct SweepDir {
  Experiment experiment;
  double budget_scale = 1.0;
};
SweepDir read_sweep_dir(const std::string& out_dir);

struct LocalOptions {
  int jobs = 1;
  std::string binary;  // the seac executable (children are `seac train` / `seac eval`)
  bool quiet = false;
};
struct SweepResult {
  int done = 0, failed = 0, skipped = 0;
};
// Runs every run that is not done (fresh, or resumed from its checkpoint),
// `jobs` processes at a time, then evaluates it. Never deletes a finished
// result; a failed attempt leaves RUN.failed and the others go on.
SweepResult run_local(const std::vector<SweepRun>& runs, const LocalOptions& o);

// Slurm (`--backend slurm`): the same runs as one job array, one array task
// per run, each running `seac reproduce --only TASK/ALGO/SEED --jobs 1` on
// the sweep directory (which must be on a path every node shares). Writes
// DIR/slurm/{experiment.toml, runs.txt, job.sh, job.json} and submits with
// sbatch; returns the job id. `--status` and `--report` read the results the
// same way as for local runs. Throws std::runtime_error when sbatch is
// missing or refuses the job (its message).
struct SlurmOptions {
  std::string binary;     // the seac executable (same path on every node)
  std::string partition;  // --partition, if set
  std::string time;       // --time, if set (e.g. 12:00:00)
  int cpus = 1;           // --cpus-per-task
  double budget_scale = 1.0;  // the sweep's, passed on to every task
  std::vector<std::string> extra;  // more sbatch options, as given
};
std::string submit_slurm(const Experiment& e, const std::vector<SweepRun>& runs, const std::string& out_dir,
                         const SlurmOptions& o);

// The `--status` table.
std::string status_table(const std::vector<SweepRun>& runs);

}  // namespace seac::train
