// learner.bin -> agents::Learner::load, for SEAC, IAC and SNAC learners
// (fast backend), a SEAC learner on the LibTorch backend, and IQL and SEQL
// learners with a replay buffer of 16 transitions, all of one small shape
// (2 agents, 5 observations, 3 actions, 2 envs, 3 steps, hidden 4).
//
// learner.bin ends with a checksum of everything before it (FNV-1a by
// bytes for the actor-critics, by 8-byte words for IQL/SEQL); the harness
// loads each input as it is and with either checksum fixed, so that
// mutations reach the fields behind it. A file that loads must save and
// load again.
//
// With SEAC_FUZZ_WRITE_SEEDS=DIR set, the harness writes seed learner.bin
// files (fresh and mid-rollout, every algorithm) to DIR and exits.
#include <sys/stat.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "agents/learner.h"
#include "agents/learner_file.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

using seac::agents::Algo;
using seac::agents::Backend;
using seac::agents::Hyperparams;
using seac::agents::Learner;
using seac::agents::LearnerShape;

constexpr int kAgents = 2, kObs = 5, kActions = 3, kEnvs = 2;

std::unique_ptr<Learner> make(Algo algo, Backend backend) {
  Hyperparams hp = Hyperparams::for_algo(algo);
  hp.backend = backend;
  hp.batch_size = 4;
  hp.buffer_capacity = 16;
  hp.warmup = 0;
  hp.epsilon_steps = 10;
  hp.num_processes = kEnvs;
  hp.num_steps = 3;
  hp.hidden = 4;
  return Learner::create(hp, LearnerShape{kAgents, kObs, kActions, kEnvs}, 7);
}

std::vector<std::unique_ptr<Learner>>& learners() {
  static std::vector<std::unique_ptr<Learner>> all = [] {
    std::vector<std::unique_ptr<Learner>> v;
    v.push_back(make(Algo::kSeac, Backend::kFast));
    v.push_back(make(Algo::kIac, Backend::kFast));
    v.push_back(make(Algo::kSnac, Backend::kFast));
    v.push_back(make(Algo::kSeac, Backend::kTorch));
    v.push_back(make(Algo::kIql, Backend::kFast));
    v.push_back(make(Algo::kSeql, Backend::kFast));
    return v;
  }();
  return all;
}

std::uint64_t fnv1a(const char* data, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

void write_seeds(const std::string& dir) {
  ::mkdir(dir.c_str(), 0755);
  const char* names[] = {"seac", "iac", "snac", "seac-torch", "iql", "seql"};
  std::vector<float> obs(kEnvs * kAgents * kObs, 0.5f), rew(kEnvs * kAgents, 1.f);
  std::vector<int> act(kEnvs * kAgents);
  std::vector<std::uint8_t> ended = {0, 1}, trunc = {0, 1};
  for (std::size_t i = 0; i < learners().size(); ++i) {
    Learner& l = *learners()[i];
    l.save(dir + "/" + names[i] + "-fresh.bin");
    l.start(obs.data());
    l.act(act.data());
    l.observe(obs.data(), rew.data(), ended.data(), trunc.data(), obs.data());
    l.save(dir + "/" + names[i] + "-step1.bin");
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* dir = std::getenv("SEAC_FUZZ_WRITE_SEEDS")) {
    write_seeds(dir);
    std::exit(0);
  }
  learners();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = seac::fuzz::scratch_dir() + "/learner.bin";
  const std::string saved = seac::fuzz::scratch_dir() + "/saved.bin";
  std::string bytes = seac::fuzz::as_string(data, size);
  for (int variant = 0; variant < 3; ++variant) {
    if (variant > 0) {
      if (bytes.size() < 16) break;
      const std::uint64_t h = variant == 1 ? fnv1a(bytes.data(), bytes.size() - 8)
                                           : seac::agents::fnv1a_words(bytes.data(), bytes.size() - 8);
      std::memcpy(bytes.data() + bytes.size() - 8, &h, 8);
    }
    seac::fuzz::write_file(path, bytes);
    for (auto& l : learners()) {
      if (!seac::fuzz::run_documented([&] { l->load(path); })) continue;
      l->save(saved);
      if (!seac::fuzz::run_documented([&] { l->load(saved); }))
        seac::fuzz::finding("a loaded learner's own save does not load", "");
    }
  }
  return 0;
}
