// Helpers the agents tests share: backends by kind, stats to fill, a
// learner's parameters, temporary file names.
#pragma once

#include <unistd.h>

#include <memory>
#include <string>
#include <vector>

#include "agents/learner.h"
#include "agents/learner_internal.h"
#include "agents/net.h"

namespace seac::agents::test {

inline std::unique_ptr<NetBackend> make(Backend which, int nets, const NetShape& s, int max_rows) {
  AdamConfig adam;
  return which == Backend::kTorch ? make_torch_backend(nets, s, adam) : make_fast_backend(nets, s, adam, max_rows);
}

// Per-agent stats vectors of `n` entries, filled with -1 (so a test sees
// which ones the backend wrote).
inline UpdateStats empty_stats(int n) {
  UpdateStats st;
  for (auto* v : {&st.policy_loss, &st.value_loss, &st.entropy, &st.seac_policy_loss, &st.seac_value_loss,
                  &st.grad_norm})
    v->assign(static_cast<std::size_t>(n), -1.f);
  return st;
}

// Every network's parameters in the canonical layout.
inline std::vector<float> params_of(Learner& l) {
  NetBackend& b = learner_backend(l);
  std::vector<float> p(static_cast<std::size_t>(b.num_nets()) * b.layout().count);
  b.get_params(p.data());
  return p;
}

// A path in /tmp unique to this process.
inline std::string temp_path(const std::string& name) {
  return std::string("/tmp/seac_agents_test_") + std::to_string(::getpid()) + "_" + name;
}

}  // namespace seac::agents::test
