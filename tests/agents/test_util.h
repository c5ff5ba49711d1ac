// Helpers the agents tests share: backends by kind, stats to fill, a
// learner's parameters, temporary file names.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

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

// After the same updates on both: the fast backend's parameters equal the
// reference's to 1e-5 and its Adam first moments to 1e-5 * max_g (the
// largest gradient), both at `steps` Adam steps. Returns the reference's
// parameters, for checks of the caller's own.
inline std::vector<float> check_same_params_and_adam(const NetBackend& fast, const NetBackend& ref, double max_g,
                                                     std::int64_t steps) {
  using Catch::Matchers::WithinAbs;
  const std::size_t n = static_cast<std::size_t>(ref.num_nets()) * ref.layout().count;
  std::vector<float> pf(n), pr(n);
  fast.get_params(pf.data());
  ref.get_params(pr.data());
  for (std::size_t i = 0; i < n; ++i) CHECK_THAT(pf[i], WithinAbs(pr[i], 1e-5));
  std::vector<float> mf(n), vf(n), mr(n), vr(n);
  std::vector<std::int64_t> tf(static_cast<std::size_t>(ref.num_nets())), tr(tf.size());
  fast.get_optim(mf.data(), vf.data(), tf.data());
  ref.get_optim(mr.data(), vr.data(), tr.data());
  CHECK(tf == tr);
  CHECK(tf[0] == steps);
  for (std::size_t i = 0; i < n; ++i) CHECK_THAT(mf[i], WithinAbs(mr[i], 1e-5 * max_g));
  return pr;
}

// A path in /tmp unique to this process.
inline std::string temp_path(const std::string& name) {
  return std::string("/tmp/seac_agents_test_") + std::to_string(::getpid()) + "_" + name;
}

}  // namespace seac::agents::test
