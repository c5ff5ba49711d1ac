// seac reproduce: experiment files, run expansion, the local scheduler,
// resuming, failures, --status and --report (train/sweep.cpp, train/report.cpp).
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/train/test_util.h"
#include "train/sweep.h"

namespace fs = std::filesystem;
using namespace seac::train;
using test::Result;
using test::run_seac;
using test::slurp;
using test::TempDir;

namespace {

// Two tasks of 400 timesteps, two seeds; every interval short.
const char* kTiny = R"(
title = "tiny"
seeds = [1, 2]
eval_episodes = 3

[[task]]
name = "coop"
preset = "lbf-8x8-2p-2f-coop"
steps = 400
algos = ["seac", "iac"]
set = ["log_interval=100", "eval_interval=200", "eval_episodes=2", "save_interval=100"]
paper = { seac = [0.64, 0.08], iac = [0.37, 0.10] }
source = "test values"

[[task]]
name = "small"
preset = "lbf-10x10-3p-3f"
steps = 200
algos = ["snac"]
set = ["log_interval=100", "eval_interval=0", "save_interval=100"]
)";

std::string write(const TempDir& dir, const std::string& name, const std::string& text) {
  const std::string path = dir / name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("IQL/SEQL tasks without a budget take their preset's Q-learner budget", "[train][sweep]") {
  const Experiment e = parse_experiment(R"(
seeds = [0]
[[task]]
preset = "rware-tiny-2ag"
algos = ["seac", "seql"]
[[task]]
name = "given"
preset = "rware-tiny-2ag"
algos = ["iql"]
steps = 1000
)", "q.toml");
  const auto runs = expand_runs(e, "/tmp/x", {}, 1.0);
  REQUIRE(runs.size() == 3);
  CHECK(runs[0].algo == "seac");
  CHECK(runs[0].steps == 80'000'000);
  CHECK(runs[1].algo == "seql");
  CHECK(runs[1].steps == 60'000'000);
  CHECK(runs[2].steps == 1000);
}

TEST_CASE("experiment files are parsed strictly with one-line errors", "[train][sweep]") {
  const Experiment e = parse_experiment(kTiny, "tiny.toml");
  REQUIRE(e.tasks.size() == 2);
  CHECK(e.tasks[0].name == "coop");
  CHECK(e.tasks[0].steps == 400);
  CHECK(e.tasks[0].paper.at("iac").mean == 0.37);
  CHECK(e.tasks[1].algos == std::vector<std::string>{"snac"});
  CHECK(e.eval_episodes == 3);

  const auto err = [](const std::string& text) {
    try {
      parse_experiment(text, "x.toml");
    } catch (const std::runtime_error& ex) {
      const std::string w = ex.what();
      CHECK(w.find('\n') == std::string::npos);
      return w;
    }
    FAIL("no error for: " << text);
    return std::string();
  };
  CHECK_THAT(err("seeds = [1]\nbogus = 2\n[[task]]\npreset = \"lbf-10x10-3p-3f\"\n"),
             Catch::Contains("x.toml: bogus: unknown key"));
  CHECK_THAT(err("seeds = []\n[[task]]\npreset = \"lbf-10x10-3p-3f\"\n"), Catch::Contains("x.toml: seeds:"));
  CHECK_THAT(err("seeds = [1, 1]\n[[task]]\npreset = \"lbf-10x10-3p-3f\"\n"), Catch::Contains("appears twice"));
  CHECK_THAT(err("seeds = [1]\n[[task]]\npreset = \"lbf-99\"\n"),
             Catch::Contains("task[0].preset: unknown preset 'lbf-99'"));
  CHECK_THAT(err("seeds = [1]\n[[task]]\npreset = \"lbf-10x10-3p-3f\"\nalgos = [\"qmix\"]\n"),
             Catch::Contains("task[0].algos:") && Catch::Contains("qmix"));
  CHECK_THAT(err("seeds = [1]\n[[task]]\npreset = \"lbf-10x10-3p-3f\"\npaper = { seac = [1] }\n"),
             Catch::Contains("task[0].paper.seac: must be [mean, std]"));
  CHECK_THAT(err("seeds = [1]\n[[task]]\npreset = \"lbf-10x10-3p-3f\"\n[[task]]\npreset = \"lbf-10x10-3p-3f\"\n"),
             Catch::Contains("task[1].name: 'lbf-10x10-3p-3f' appears twice"));
  CHECK_THAT(err("seeds = [1]\n[[task]]\nname = \"../x\"\npreset = \"lbf-10x10-3p-3f\"\n"),
             Catch::Contains("task[0].name"));
  CHECK_THAT(err("seeds = [1\n"), Catch::StartsWith("x.toml:1:"));
}

TEST_CASE("the paper's experiment file has every reference config", "[train][sweep]") {
  const Experiment e = load_experiment(std::string(SEAC_TEST_DATA) + "/../../experiments/paper.toml");
  // the nine reference configs, IQL/SEQL on two of them, predator-prey, SMAC 3m
  CHECK(e.tasks.size() == 9 + 2 + 1 + 1);
  CHECK(e.seeds.size() == 5);
  const auto runs = expand_runs(e, "OUT", {}, 1.0);
  CHECK(runs.size() == 9 * 3 * 5 + 2 * 2 * 5 + 3 * 5 + 3 * 5);
  CHECK(expand_runs(e, "OUT", {"pp-sparse/snac/4"}, 1.0)[0].steps == 10'000'000);
  CHECK(expand_runs(e, "OUT", {"smac-3m-sparse/seac/0"}, 1.0)[0].steps == 10'000'000);
  CHECK(expand_runs(e, "OUT", {"lbf-12x12-2p-1f-q/seql/0"}, 1.0)[0].steps == 2'400'000);
  CHECK(expand_runs(e, "OUT", {"rware-tiny-2ag-q/iql/0"}, 1.0)[0].steps == 60'000'000);
  CHECK(expand_runs(e, "OUT", {"rware-*/seac/*"}, 1.0).size() == 4 * 5);
  CHECK(expand_runs(e, "OUT", {"lbf-12x12-2p-1f/*/0", "rware-small-4ag/iac/4"}, 1.0).size() == 4);
  CHECK(expand_runs(e, "OUT", {"rware-tiny-4ag/snac/1"}, 0.01)[0].steps == 400'000);
  CHECK_THROWS_WITH(expand_runs(e, "OUT", {"nope/*"}, 1.0), Catch::Contains("--only nope/*: matches no run"));
  CHECK_THROWS_WITH(expand_runs(e, "OUT", {}, 0.0), Catch::Contains("--budget-scale"));
}

TEST_CASE("seac reproduce runs, resumes, reports failures and writes the report", "[train][sweep][cli]") {
  TempDir dir;
  const std::string file = write(dir, "tiny.toml", kTiny);
  const std::string out = dir / "sweep";
  const Experiment e = load_experiment(file);

  // One run was interrupted at 200 of its 400 timesteps before the sweep starts.
  const std::string interrupted = out + "/coop/seac/seed2";
  fs::create_directories(out + "/coop/seac");
  REQUIRE(run_seac(dir, "train --preset lbf-8x8-2p-2f-coop --algo seac --seed 2 --steps 200 --set log_interval=100"
                        " --set eval_interval=200 --set eval_episodes=2 --set save_interval=100 --quiet --out '" +
                            interrupted + "'")
              .code == 0);

  Result r = run_seac(dir, "reproduce --file '" + file + "' --out '" + out + "' --jobs 2");
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("resuming coop/seac/2 at 200 timesteps"));
  CHECK_THAT(r.out, Catch::Contains("6 runs finished, 0 failed"));
  for (const auto& run : expand_runs(e, out, {}, 1.0)) {
    INFO(run.key());
    CHECK(run_status(run).state == RunState::kDone);
    const auto j = nlohmann::json::parse(slurp(run.dir + "/final-eval.json"));
    CHECK(j["episodes"] == 3);
    CHECK(j["timesteps"] == run.steps);
  }
  // The resumed run equals one trained in one go with the same settings.
  const std::string fresh = dir / "fresh";
  REQUIRE(run_seac(dir, "train --preset lbf-8x8-2p-2f-coop --algo seac --seed 2 --steps 400 --set log_interval=100"
                        " --set eval_interval=200 --set eval_episodes=2 --set save_interval=100 --quiet --out '" +
                            fresh + "'")
              .code == 0);
  CHECK(test::metrics_without_wall_clock(interrupted + "/metrics.csv") ==
        test::metrics_without_wall_clock(fresh + "/metrics.csv"));

  // Everything is done: a second call runs nothing.
  r = run_seac(dir, "reproduce --file '" + file + "' --out '" + out + "'");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("0 runs finished, 0 failed, 6 already done"));

  r = run_seac(dir, "reproduce --status '" + out + "'");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("6 runs: 6 done"));

  // A hand-written FINDINGS.md in the sweep directory goes into the report.
  {
    std::ofstream f(out + "/FINDINGS.md");
    f << "The coop task needs both agents at once.";
  }
  r = run_seac(dir, "reproduce --report '" + out + "'");
  REQUIRE(r.code == 0);
  const std::string md = slurp(out + "/report/REPORT.md");
  CHECK_THAT(md, Catch::Contains("| coop | seac | 2/2 |") && Catch::Contains("0.64 +- 0.08"));
  CHECK_THAT(md, Catch::Contains("## Findings") && Catch::Contains("The coop task needs both agents at once.\n"));
  CHECK_THAT(md, Catch::Contains("| small | snac | 2/2 |"));
  CHECK(fs::file_size(out + "/report/curves-coop.png") > 1000);
  CHECK(fs::file_size(out + "/report/weights-coop.png") > 1000);
  const std::string curves = slurp(out + "/report/curves-coop.csv");
  CHECK_THAT(curves, Catch::StartsWith("algo,runs,timesteps,return_mean,return_std\n"));
  CHECK_THAT(curves, Catch::Contains("\nseac,2,400,") && Catch::Contains("\niac,2,100,"));
  const std::string table = slurp(out + "/report/table2.csv");
  CHECK_THAT(table, Catch::StartsWith("task,algo,seeds_done,seeds,mean,std,paper_mean,paper_std"));
  CHECK_THAT(table, Catch::Contains("coop,iac,2,2,"));
  CHECK_THAT(slurp(out + "/report/final_evals.csv"), Catch::Contains("small,snac,2,200,"));
  // Figure 7: per algorithm the best and the worst agent's return; the best
  // is never below the worst at the same timestep.
  CHECK(fs::file_size(out + "/report/agents-coop.png") > 1000);
  CHECK_THAT(md, Catch::Contains("agents-coop.png"));
  {
    std::istringstream agents(slurp(out + "/report/agents-coop.csv"));
    std::string line;
    std::getline(agents, line);
    CHECK(line == "algo,agent,runs,timesteps,return_mean,return_std");
    std::map<std::string, double> best, worst;
    while (std::getline(agents, line)) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
      REQUIRE(f.size() == 6);
      (f[1] == "best" ? best : worst)[f[0] + "@" + f[3]] = std::stod(f[4]);
    }
    REQUIRE(best.size() == worst.size());
    REQUIRE_FALSE(best.empty());
    for (const auto& [k, v] : best) CHECK(v >= worst.at(k));
  }

  // A clean clone of the results has no metrics.csv (git ignores it), only
  // each finished run's curve.csv: its report draws the same curves and costs.
  const auto without_rate = [](const std::string& csv) {  // runs.csv less its last (derived) column
    std::string s;
    std::istringstream in(csv);
    for (std::string line; std::getline(in, line);) s += line.substr(0, line.rfind(',')) + "\n";
    return s;
  };
  const std::string runs_csv = slurp(out + "/report/runs.csv"), agents_csv = slurp(out + "/report/agents-coop.csv"),
                    weights_csv = slurp(out + "/report/weights-coop.csv");
  CHECK_THAT(weights_csv, Catch::StartsWith("algo,runs,timesteps,importance_weight_mean,importance_weight_std\nseac,2,"));
  CHECK_THAT(runs_csv, Catch::Contains("\ncoop,iac,1,done,400,400,"));
  for (const auto& run : expand_runs(e, out, {}, 1.0)) {
    INFO(run.key());
    REQUIRE(fs::is_regular_file(run.dir + "/curve.csv"));
    fs::remove(run.dir + "/metrics.csv");
  }
  r = run_seac(dir, "reproduce --report '" + out + "'");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(slurp(out + "/report/curves-coop.csv") == curves);
  CHECK(slurp(out + "/report/agents-coop.csv") == agents_csv);
  CHECK(slurp(out + "/report/weights-coop.csv") == weights_csv);
  CHECK(slurp(out + "/report/runs.csv") == runs_csv);
  CHECK_THAT(slurp(out + "/report/REPORT.md"), !Catch::Contains("carried"));
  // Runs that finished before runs kept a curve.csv: their algorithm's curves
  // and their costs are carried from the previous report, which says so.
  for (const auto& run : expand_runs(e, out, {"coop/iac/*"}, 1.0)) fs::remove(run.dir + "/curve.csv");
  r = run_seac(dir, "reproduce --report '" + out + "'");
  REQUIRE(r.code == 0);
  CHECK(slurp(out + "/report/curves-coop.csv") == curves);
  CHECK(slurp(out + "/report/agents-coop.csv") == agents_csv);
  CHECK(without_rate(slurp(out + "/report/runs.csv")) == without_rate(runs_csv));
  const std::string carried_md = slurp(out + "/report/REPORT.md");
  CHECK_THAT(carried_md, Catch::Contains("*iac: carried from this report's earlier `curves-coop.csv`"));
  CHECK_THAT(carried_md, Catch::Contains("*iac: carried from this report's earlier `agents-coop.csv`"));
  CHECK_THAT(carried_md, Catch::Contains("(2 of them carried from the previous report's runs.csv"));

  // An experiment file that only adds a seed and changes paper values continues it ...
  std::string more = kTiny;
  more.replace(more.find("seeds = [1, 2]"), 14, "seeds = [1, 2, 3]");
  more.replace(more.find("[0.64, 0.08]"), 12, "[0.5, 0.1]");
  const std::string grown = write(dir, "grown.toml", more);
  r = run_seac(dir, "reproduce --file '" + grown + "' --out '" + out + "' --only 'small/*/3'");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("1 runs finished"));
  CHECK_THAT(slurp(out + "/sweep.json"), Catch::Contains("0.5, 0.1"));
  // ... one that changes a run's budget cannot, nor another budget scale.
  std::string other = more;
  other.replace(other.find("steps = 200"), 11, "steps = 300");
  r = run_seac(dir, "reproduce --file '" + write(dir, "other.toml", other) + "' --out '" + out + "'");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("was started with another definition of small/snac/1"));
  r = run_seac(dir, "reproduce --file '" + grown + "' --out '" + out + "' --budget-scale 0.5");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("--budget-scale"));

  // A run that never started has no result yet: its definition may change.
  const std::string out2 = dir / "sweep2";
  r = run_seac(dir, "reproduce --file '" + file + "' --out '" + out2 + "' --only 'small/*/1'");
  REQUIRE(r.code == 0);
  std::string later = kTiny;
  later.replace(later.find("steps = 400"), 11, "steps = 300");  // coop: no run of it exists in out2
  r = run_seac(dir, "reproduce --file '" + write(dir, "later.toml", later) + "' --out '" + out2 + "' --only 'small/*/2'");
  INFO(r.err);
  CHECK(r.code == 0);
  CHECK_THAT(slurp(out2 + "/sweep.json"), Catch::Contains("steps = 300"));
}

TEST_CASE("a failing run is reported and the others finish", "[train][sweep][cli]") {
  TempDir dir;
  const std::string file = write(dir, "bad.toml", R"(
seeds = [1]
eval_episodes = 2
[[task]]
name = "ok"
preset = "lbf-10x10-3p-3f"
steps = 100
algos = ["iac"]
set = ["log_interval=100", "eval_interval=0"]
[[task]]
name = "broken"
preset = "lbf-10x10-3p-3f"
steps = 100
algos = ["iac"]
set = ["lr=-1"]
)");
  const std::string out = dir / "sweep";
  Result r = run_seac(dir, "reproduce --file '" + file + "' --out '" + out + "' --jobs 1");
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("FAILED broken/iac/1"));
  CHECK_THAT(r.err, Catch::Contains("seac: error: reproduce: 1 runs failed"));
  r = run_seac(dir, "reproduce --status '" + out + "'");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("1 done") && Catch::Contains("1 failed") && Catch::Contains("lr"));
  CHECK(fs::exists(out + "/ok/iac/seed1/final-eval.json"));
  // Not a sweep directory / unreadable sweep.json: one line.
  r = run_seac(dir, "reproduce --status '" + (dir / "nothing") + "'");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("not a sweep directory"));
  std::ofstream(out + "/sweep.json", std::ios::trunc) << "{broken";
  r = run_seac(dir, "reproduce --report '" + out + "'");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("sweep.json: not valid JSON"));
}
