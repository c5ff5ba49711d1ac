// Writes the seed corpora of the harnesses (run by scripts/fuzz):
//   make_seeds OUT DATA
// OUT/<harness>/<n> for every harness; DATA is tests/data. States and conform
// cases come from the conformance data (DATA/conform-*/ *.jsonl) and from
// stepping every example id of every family; ids, key=value strings and
// configs from the registry and the defaults; metrics.csv, TensorBoard
// events, pointer files and checkpoints from one short training run.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agents/hyperparams.h"
#include "sim/mpe/simple_tag.h"
#include "sim/registry.h"
#include "sim/rng.h"
#include "tests/fuzz/tiny_run.h"
#include "train/config.h"
#include "train/trainer.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string g_out;
std::map<std::string, int> g_count;

void seed(const std::string& harness, const std::string& bytes) {
  const fs::path dir = fs::path(g_out) / harness;
  fs::create_directories(dir);
  std::ofstream((dir / std::to_string(g_count[harness]++)).string(), std::ios::binary) << bytes;
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

std::vector<int> random_actions(const seac::sim::Env& env, seac::sim::Rng& rng) {
  const auto& space = env.action_space();
  std::vector<int> a;
  for (int i = 0; i < env.num_agents(); ++i) {
    if (const std::uint8_t* mask = env.action_mask(i)) {  // uniform among the available actions
      std::vector<int> avail;
      for (int k = 0; k < space.n(); ++k)
        if (mask[k]) avail.push_back(k);
      a.push_back(avail[static_cast<std::size_t>(rng.next() % avail.size())]);
      continue;
    }
    for (int n : space.nvec) a.push_back(static_cast<int>(rng.next() % static_cast<std::uint64_t>(n)));
  }
  return a;
}

json actions_json(const seac::sim::Env& env, const std::vector<int>& flat) {
  const int dims = env.action_space().dims();
  json out = json::array();
  for (int i = 0; i < env.num_agents(); ++i) {
    if (dims == 1) {
      out.push_back(flat[static_cast<std::size_t>(i)]);
    } else {
      json a = json::array();
      for (int k = 0; k < dims; ++k) a.push_back(flat[static_cast<std::size_t>(i * dims + k)]);
      out.push_back(a);
    }
  }
  return out;
}

std::string state_harness(const std::string& family) {
  if (family == "mj-rware") return "env_state_mj_rware";
  if (family == "mj-predator-prey") return "env_state_mj_pp";
  if (family == "mpe-simple-tag") return "env_state_mpe";
  return "env_state_" + family;
}

// Every `stride`-th case of the conformance data: its state, and the case
// line without the reference answers.
void from_conformance(const std::string& data) {
  std::vector<fs::path> files;
  for (const char* sub : {"conform-sample", "conform-upstream", "conform-mpe"})
    for (const auto& e : fs::directory_iterator(fs::path(data) / sub))
      if (e.path().extension() == ".jsonl") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    std::ifstream in(f);
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      if (n++ % 8 != 0) continue;
      const json c = json::parse(line, nullptr, false);
      if (c.is_discarded() || !c.contains("state") || !c.contains("actions")) continue;
      seed(state_harness(c["state"].value("env", "")), dump(c["state"]));
      seed("conform", dump(json{{"state", c["state"]}, {"actions", c["actions"]}}) + "\n");
    }
  }
}

// States and cases along a few random steps of every example id.
void from_examples() {
  seac::sim::Rng rng(1);
  for (const auto& f : seac::sim::env_families()) {
    for (const auto& id : f.examples) {
      seed("env_id", id);
      const bool physics = f.family.rfind("mj-", 0) == 0;
      // The physics predator-prey's default prey needs models/prey/trained.json.
      auto env = f.family == "mj-predator-prey" ? seac::sim::make_env(id, {"prey=random"}) : seac::sim::make_env(id);
      env->reset(3);
      for (int t = 0; t < (physics ? 3 : 12); ++t) {
        const auto a = random_actions(*env, rng);
        if (t % (physics ? 1 : 4) == 0) {
          seed(state_harness(f.family), dump(env->state()));
          json actions = actions_json(*env, a);
          // seac conform takes the actions of every MPE agent, the prey's too.
          if (const auto* mpe = dynamic_cast<const seac::sim::MpeSimpleTagEnv*>(env.get()))
            for (int k = env->num_agents(); k < mpe->num_world_agents(); ++k) actions.push_back(static_cast<int>(rng.below(5)));
          seed("conform", dump(json{{"state", env->state()}, {"actions", actions}}) + "\n");
        }
        env->step(a.data());
        if (env->done()) env->reset();
      }
    }
    // Every parameter with its default value, as an override.
    const json d = f.defaults();
    std::string all = f.examples.front();
    for (auto it = d.begin(); it != d.end(); ++it) {
      const std::string kv = it.key() + "=" + dump(it.value());
      seed("env_id", f.examples.front() + "\n" + kv);
      all += "\n" + kv;
    }
    seed("env_id", all);
  }
  seed("env_id", "Foraging-8x8-2p-1f-v3\nsight=x");
  seed("env_id", "rware-tiny-2ag-v2\nmsg_bits=2\nreward_type=\"global\"");
}

void key_values() {
  seac::agents::Hyperparams hp;
  const json j = hp.to_json();
  std::string all;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string v = it.value().is_string() ? it.value().get<std::string>() : it.value().dump();
    seed("hyperparams", it.key() + "=" + v);
    all += it.key() + "=" + v + "\n";
  }
  for (const auto& k : seac::train::trainer_keys()) {
    seed("hyperparams", k + "=1000");
    all += k + "=1e4\n";
  }
  seed("hyperparams", all);
  seed("hyperparams", j.dump());
  seed("hyperparams", "lr=1e-3\nalgo=iac\nbackend=torch\nuse_gae=1\nnum_steps=20\nhidden=128");
}

void configs() {
  seac::train::TrainConfig c;
  c.env_id = "Foraging-8x8-2p-1f-v3";
  c.steps = 1000;
  seed("train_config", c.to_json().dump(1));
  c.env_id = "rware-tiny-2ag-v2";
  c.env_args = {"msg_bits=1", "sensor_range=2"};
  c.hp.algo = seac::agents::Algo::kIac;
  c.time_limit = 500;
  c.preset = "rware-tiny-2ag";
  seed("train_config", c.to_json().dump(1));
  c.env_id = "mj-predator-prey-v1";
  c.env_args = {};
  seed("train_config", c.to_json().dump());
}

// One short training run: its metrics.csv, event file, pointer files,
// config.json and checkpoint directories.
void training_run() {
  const fs::path run = fs::path(g_out) / "_run";
  fs::remove_all(run);
  const seac::train::TrainConfig c = seac::fuzz::tiny_run_config();
  seac::train::TrainOptions o;
  o.out_dir = run.string();
  seac::train::train(c, o);
  const auto read = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  const std::string csv = read(run / "metrics.csv");
  seed("metrics_csv", csv);
  seed("metrics_csv", csv.substr(0, csv.find('\n') + 1));
  seed("train_config", read(run / "config.json"));
  for (const auto& e : fs::directory_iterator(run / "tb")) seed("tensorboard", read(e.path()));
  for (const char* p : {"latest.json", "best.json"})
    if (fs::exists(run / "checkpoints" / p)) seed("run_dir", read(run / "checkpoints" / p));
  seed("run_dir", R"({"dir": "step-1"})");
  for (const auto& e : fs::directory_iterator(run / "checkpoints")) {
    if (!e.is_directory()) continue;
    if (fs::exists(e.path() / "trainer.json")) seed("checkpoint", read(e.path() / "trainer.json"));
    if (fs::exists(e.path() / "manifest.json")) seed("checkpoint", read(e.path() / "manifest.json"));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: make_seeds OUT DATA\n";
    return 2;
  }
  g_out = argv[1];
  try {
    from_conformance(argv[2]);
    from_examples();
    key_values();
    configs();
    training_run();
  } catch (const std::exception& e) {
    std::cerr << "make_seeds: " << e.what() << "\n";
    return 1;
  }
  for (const auto& [h, n] : g_count) std::cout << "make_seeds: " << h << ": " << n << " seeds\n";
  return 0;
}
