// State JSON -> Env::set_state of one world family (SEAC_FUZZ_FAMILY, one
// executable per family: lbf, rware, mj-rware, mj-predator-prey,
// mpe-simple-tag, smaclite).
//
// The input is a state file (shared/spec/env-state.md). Its "env" is forced to
// the harness's family so that mutations stay inside it; "params" build the
// environment (the registry's validation) and the rest goes to set_state. A
// state that loads must round-trip: state() loads again and gives itself back.
// Grid worlds then take one all-zero step (worlds with action masks: each
// agent's first available action).
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/registry.h"
#include "tests/fuzz/fuzz_util.h"

#ifndef SEAC_FUZZ_FAMILY
#error "define SEAC_FUZZ_FAMILY"
#endif

namespace {

using nlohmann::json;
using seac::fuzz::finding;
using seac::fuzz::run_documented;

const seac::sim::EnvFamily& family() {
  for (const auto& f : seac::sim::env_families())
    if (f.family == SEAC_FUZZ_FAMILY) return f;
  finding("no such family", SEAC_FUZZ_FAMILY);
}

// Environments by params (building a MuJoCo world compiles a model; the
// cache keeps the harness fast). set_state replaces the whole state, so an
// environment may be reused for any state with its params.
// Evicting one at a time keeps every input's cost to at most one world
// (clearing 32 MuJoCo worlds at once took over a second under ASan).
seac::sim::Env& env_for(const json& params) {
  static std::map<std::string, std::unique_ptr<seac::sim::Env>> cache;
  static std::deque<std::string> order;
  const std::string key = params.dump(-1, ' ', false, json::error_handler_t::replace);
  auto it = cache.find(key);
  if (it != cache.end()) return *it->second;
  auto env = family().make(params);  // throws the documented error for bad params
  if (cache.size() >= 16) {
    cache.erase(order.front());
    order.pop_front();
  }
  order.push_back(key);
  return *cache.emplace(key, std::move(env)).first->second;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  json in = json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (in.is_discarded() || !in.is_object()) {
    // Non-objects still go to set_state of a default environment.
    if (in.is_discarded()) return 0;
    run_documented([&] { env_for(family().defaults()).set_state(in); });
    return 0;
  }
  in["env"] = SEAC_FUZZ_FAMILY;
  // Worlds whose step is cheap also take one step from the loaded state.
  const std::string fam = SEAC_FUZZ_FAMILY;
  const bool grid = fam == "lbf" || fam == "rware" || fam == "mpe-simple-tag" || fam == "smaclite";
  seac::sim::Env* env = nullptr;
  const bool ok = run_documented([&] {
    if (!in.contains("params")) {
      env = &env_for(family().defaults());
    } else {
      env = &env_for(in["params"]);
    }
    env->set_state(in);
  });
  if (!ok) return 0;
  // Round trip.
  json s;
  if (!run_documented([&] { s = env->state(); })) finding("state() failed after set_state", "");
  if (!run_documented([&] { env->set_state(s); }))
    finding("state() of a loaded state does not load", s.dump(-1, ' ', false, json::error_handler_t::replace));
  if (env->state() != s) finding("state round trip changed the state", "");
  if (grid) {
    std::vector<int> zeros(static_cast<std::size_t>(env->num_agents() * env->action_space().dims()), 0);
    if (env->action_mask() != nullptr)
      for (int i = 0; i < env->num_agents(); ++i) {
        const std::uint8_t* m = env->action_mask(i);
        for (int k = 0; k < env->action_space().n(); ++k)
          if (m[k]) {
            zeros[static_cast<std::size_t>(i)] = k;
            break;
          }
      }
    run_documented([&] { env->step(zeros.data()); });
  }
  return 0;
}
