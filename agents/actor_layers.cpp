#include "agents/actor_layers.h"

#include <stdexcept>
#include <string>

#include "agents/learner_internal.h"
#include "agents/net.h"

namespace seac::agents {

std::vector<DenseLayer> actor_layers(Learner& learner, int agent) {
  const int agents = learner.shape().num_agents;
  if (agent < 0 || agent >= agents)
    throw std::runtime_error("agent " + std::to_string(agent) + " is out of range: the learner has " +
                             std::to_string(agents) + " agents (0.." + std::to_string(agents - 1) + ")");
  NetBackend& backend = learner_backend(learner);
  const ParamLayout& L = backend.layout();
  std::vector<float> params(static_cast<std::size_t>(backend.num_nets()) * static_cast<std::size_t>(L.count));
  backend.get_params(params.data());
  const float* p = params.data() + static_cast<std::size_t>(backend.num_nets() == 1 ? 0 : agent) * L.count;
  const int D = L.shape.obs, H = L.shape.hidden, A = L.shape.actions;
  auto layer = [p](int in, int out, int w, int b) {
    DenseLayer d;
    d.in = in;
    d.out = out;
    d.weight.assign(p + w, p + w + static_cast<long>(in) * out);
    d.bias.assign(p + b, p + b + out);
    return d;
  };
  return {layer(D, H, L.w1a, L.b1a), layer(H, H, L.w2a, L.b2a), layer(H, A, L.wp, L.bp)};
}

}  // namespace seac::agents
