// TorchScript export of a learner's networks, for PyTorch users
// (`seac export RUN --out policy.pt`, then `torch.jit.load` in Python).
//
// The file holds one module with every agent's actor and critic stacked along
// a leading agent axis (SNAC's shared network is repeated for every agent):
//   forward(obs [n, agents, obs]) -> (head [n, agents, H], values [n, agents])
//   actor(obs) -> head, critic(obs) -> values          (same shapes)
//   agent_forward(agent: int, obs [n, obs]) -> (head [n, H], values [n])
// and the integer attributes num_agents, obs_size, num_actions and
// action_dim. The networks are upstream's (seac/model.py): two ReLU layers
// for the actor and for the critic, a linear critic head and a linear policy
// head. For a discrete learner the head is the logits of a Categorical
// distribution (H = num_actions, action_dim = 0). For a continuous learner
// it is the means of a diagonal Gaussian (H = action_dim, num_actions = 0),
// whose state-independent log standard deviations are the tensor attribute
// log_std [agents, action_dim]; sample mean + exp(log_std) * randn and clip
// to the Box yourself, as the learner leaves clipping to the environment.
// No LibTorch type appears here.
#pragma once

#include <string>

#include "agents/learner.h"

namespace seac::agents {

// Writes `path` (via a temporary file and rename). Throws std::runtime_error.
void export_torchscript(Learner& learner, const std::string& path);

}  // namespace seac::agents
