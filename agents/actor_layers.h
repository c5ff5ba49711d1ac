// One agent's actor network as plain dense layers, for consumers outside
// agents/ that must not depend on it (the frozen trained prey of the
// predator-prey worlds, sim/mpe/prey.h, is written from these by
// `seac export --actor`).
#pragma once

#include <vector>

#include "agents/learner.h"

namespace seac::agents {

struct DenseLayer {
  int in = 0, out = 0;
  std::vector<float> weight;  // [out][in], row-major
  std::vector<float> bias;    // [out]
};

// The actor of `agent` (SNAC: the shared network): upstream's two ReLU
// layers, then the policy head (logits, or Gaussian means), in that order.
// Throws std::runtime_error for an agent out of range.
std::vector<DenseLayer> actor_layers(Learner& learner, int agent);

}  // namespace seac::agents
