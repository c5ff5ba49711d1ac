// TorchScript export of a learner's networks, for PyTorch users
// (`seac export RUN --out policy.pt`, then `torch.jit.load` in Python).
//
// The file holds one module with every agent's actor and critic stacked along
// a leading agent axis (SNAC's shared network is repeated for every agent):
//   forward(obs [n, agents, obs], mask=None) -> (head [n, agents, H], values [n, agents])
//   actor(obs, mask=None) -> head, critic(obs) -> values          (same shapes)
//   agent_forward(agent: int, obs [n, obs], mask=None) -> (head [n, H], values [n])
// the integer attributes num_agents, obs_size, num_actions and action_dim,
// and the bool attribute action_masks (the policy was trained on a world
// with available-action masks). Action masks are an input, because a
// module cannot know the state's available actions: `mask` (the head's
// shape, nonzero = available, any integer or bool dtype; sim's
// Env::action_mask) sets the logits of unavailable actions to -inf, so that
// softmax / Categorical(logits=...) / argmax of the head give the masked
// policy the learner acts with. Without a mask the head is the raw logits,
// which for an action_masks policy put probability on unavailable actions:
// pass the mask whenever the policy picks actions in a masked world. A
// continuous policy raises on a mask; a mask of another shape raises. The networks are upstream's (seac/model.py): two ReLU layers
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
