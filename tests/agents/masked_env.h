// A small fake task with available-action masks that change with the state,
// for the learners' mask tests (the layout of sim::VectorEnv: observations
// [env][agent][feature], masks [env][agent][A]).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

namespace seac::agents::test {

// E copies of an N-agent task: observations are uniform in [-1, 1]; each
// state makes every action available with probability 1/2 (at least one;
// action A - 1 never when `never_last`, so one action is unavailable
// everywhere); agent a earns 1 for the best available action (the argmax of
// its first A features over the available ones). Copy e's episode ends
// every 3 + e steps, the even ends by the time limit; an ended episode's
// last observation and mask are draws of their own (final_obs, final_mask),
// the next episode's first are others. step() counts the actions that were
// unavailable in `violations` (it never refuses them).
struct MaskedFakeEnv {
  int E, N, D, A;
  bool never_last;
  std::mt19937 gen;
  std::vector<float> obs, final_obs, rewards;
  std::vector<std::uint8_t> mask, final_mask, ended, truncated;
  std::vector<int> steps;
  long violations = 0, actions_seen = 0;

  MaskedFakeEnv(int e, int n, int d, int a, unsigned seed, bool never_last_action = false)
      : E(e), N(n), D(d), A(a), never_last(never_last_action), gen(seed), obs(static_cast<std::size_t>(e) * n * d),
        final_obs(obs.size()), rewards(static_cast<std::size_t>(e) * n),
        mask(static_cast<std::size_t>(e) * n * a), final_mask(mask.size()), ended(static_cast<std::size_t>(e)),
        truncated(static_cast<std::size_t>(e)), steps(static_cast<std::size_t>(e)) {
    fill(obs, mask);
  }
  void fill(std::vector<float>& o, std::vector<std::uint8_t>& m) {
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (auto& x : o) x = u(gen);
    const int usable = never_last ? A - 1 : A;
    for (std::size_t r = 0; r < m.size() / static_cast<std::size_t>(A); ++r) {
      std::uint8_t* row = m.data() + r * static_cast<std::size_t>(A);
      int count = 0;
      for (int j = 0; j < A; ++j) {
        row[j] = j < usable && (gen() & 1u) ? 1 : 0;
        count += row[j];
      }
      if (count == 0) row[gen() % static_cast<unsigned>(usable)] = 1;
    }
  }
  const std::uint8_t* mask_of(int e, int a) const { return mask.data() + (static_cast<std::size_t>(e) * N + a) * A; }
  int best(int e, int a) const {
    const float* o = obs.data() + (static_cast<std::size_t>(e) * N + a) * D;
    const std::uint8_t* m = mask_of(e, a);
    int b = -1;
    for (int j = 0; j < A && j < D; ++j)
      if (m[j] && (b < 0 || o[j] > o[b])) b = j;
    return b;
  }
  void step(const int* actions) {
    for (int e = 0; e < E; ++e) {
      for (int a = 0; a < N; ++a) {
        const int act = actions[e * N + a];
        ++actions_seen;
        if (act < 0 || act >= A || !mask_of(e, a)[act]) ++violations;
        rewards[static_cast<std::size_t>(e * N + a)] = act == best(e, a) ? 1.f : 0.f;
      }
      ++steps[static_cast<std::size_t>(e)];
      ended[static_cast<std::size_t>(e)] = steps[static_cast<std::size_t>(e)] % (3 + e) == 0;
      truncated[static_cast<std::size_t>(e)] =
          ended[static_cast<std::size_t>(e)] && (steps[static_cast<std::size_t>(e)] / (3 + e)) % 2 == 0;
    }
    fill(final_obs, final_mask);
    fill(obs, mask);
  }
};

}  // namespace seac::agents::test
