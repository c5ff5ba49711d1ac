#include "agents/torchscript.h"

#include <cstdio>
#include <string>
#include <stdexcept>
#include <unistd.h>
#include <vector>

#include <torch/script.h>

#include "agents/learner_internal.h"
#include "agents/net.h"

namespace seac::agents {
namespace {

// TorchScript source of the module's methods; parameters are stacked
// [agent][out][in] (weights) and [agent][out] (biases). HEAD is the policy
// head's attribute prefix: dist_linear (logits) or dist_fc_mean (means).
constexpr const char* kMethods = R"JIT(
def _layer(self, x, w, b):
    # x [n, agents, in], w [agents, out, in], b [agents, out]
    return torch.einsum('nai,aoi->nao', [x, w]) + b

def _masked(self, head, mask: Optional[torch.Tensor]):
    # mask [..., num_actions], nonzero = available: unavailable logits at -inf
    if mask is None:
        return head
    assert self.action_dim == 0, "a continuous policy takes no action mask"
    assert mask.shape == head.shape, "the action mask's shape differs from the logits'"
    return head.masked_fill(mask == 0, float("-inf"))

def actor(self, obs, mask: Optional[torch.Tensor] = None):
    h = torch.relu(self._layer(obs, self.actor_0_weight, self.actor_0_bias))
    h = torch.relu(self._layer(h, self.actor_2_weight, self.actor_2_bias))
    return self._masked(self._layer(h, self.HEAD_weight, self.HEAD_bias), mask)

def critic(self, obs):
    h = torch.relu(self._layer(obs, self.critic_0_weight, self.critic_0_bias))
    h = torch.relu(self._layer(h, self.critic_2_weight, self.critic_2_bias))
    return self._layer(h, self.critic_linear_weight, self.critic_linear_bias).squeeze(-1)

def forward(self, obs, mask: Optional[torch.Tensor] = None):
    return self.actor(obs, mask), self.critic(obs)

def _agent_layer(self, x, w, b, agent: int):
    # x [n, in], w [agents, out, in], b [agents, out]
    return torch.matmul(x, w[agent].t()) + b[agent]

def agent_forward(self, agent: int, obs, mask: Optional[torch.Tensor] = None):
    h = torch.relu(self._agent_layer(obs, self.actor_0_weight, self.actor_0_bias, agent))
    h = torch.relu(self._agent_layer(h, self.actor_2_weight, self.actor_2_bias, agent))
    logits = self._masked(self._agent_layer(h, self.HEAD_weight, self.HEAD_bias, agent), mask)
    c = torch.relu(self._agent_layer(obs, self.critic_0_weight, self.critic_0_bias, agent))
    c = torch.relu(self._agent_layer(c, self.critic_2_weight, self.critic_2_bias, agent))
    value = self._agent_layer(c, self.critic_linear_weight, self.critic_linear_bias, agent)
    return logits, value.squeeze(-1)
)JIT";

}  // namespace

void export_torchscript(Learner& learner, const std::string& path) {
  NetBackend& backend = learner_backend(learner);
  const ParamLayout& L = backend.layout();
  const int nets = backend.num_nets();
  const int agents = learner.shape().num_agents;
  std::vector<float> params(static_cast<std::size_t>(nets) * L.count);
  backend.get_params(params.data());

  const bool gaussian = L.shape.gaussian;
  const int A = L.shape.actions;

  torch::jit::Module m("SeacPolicy");
  // Canonical tensor name -> attribute name (dots are not attribute characters).
  for (const ParamTensor& t : L.tensors()) {
    if (t.offset == L.ls) continue;  // dist.logstd: the log_std attribute below
    std::string name = t.name;
    if (name.rfind("base.", 0) == 0) name = name.substr(5);
    for (char& c : name)
      if (c == '.') c = '_';
    std::vector<std::int64_t> shape{agents, t.rows};
    if (t.cols > 0) shape.push_back(t.cols);
    torch::Tensor stacked = torch::empty(shape, torch::kFloat32);
    float* dst = stacked.data_ptr<float>();
    for (int a = 0; a < agents; ++a) {
      const int net = nets == 1 ? 0 : a;
      const float* src = params.data() + static_cast<long>(net) * L.count + t.offset;
      std::copy(src, src + t.size(), dst + static_cast<long>(a) * t.size());
    }
    m.register_parameter(name, stacked, /*is_buffer=*/false);
  }
  m.register_attribute("num_agents", c10::IntType::get(), agents);
  m.register_attribute("obs_size", c10::IntType::get(), learner.shape().obs_size);
  m.register_attribute("num_actions", c10::IntType::get(), learner.shape().num_actions);
  m.register_attribute("action_dim", c10::IntType::get(), learner.shape().action_dim);
  m.register_attribute("action_masks", c10::BoolType::get(), learner.shape().action_masks);
  if (gaussian) {
    torch::Tensor log_std = torch::empty({agents, A}, torch::kFloat32);
    learner.log_std(log_std.data_ptr<float>());
    m.register_attribute("log_std", c10::TensorType::get(), log_std);
  }
  std::string methods = kMethods;
  const std::string head = gaussian ? "dist_fc_mean" : "dist_linear";
  for (std::size_t at; (at = methods.find("HEAD")) != std::string::npos;) methods.replace(at, 4, head);
  try {
    m.define(methods);
  } catch (const c10::Error& e) {
    const std::string what = e.what_without_backtrace();
    throw std::runtime_error("export: TorchScript compile failed: " + what.substr(0, what.find('\n')));
  }

  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    m.save(tmp);
  } catch (const c10::Error& e) {
    std::remove(tmp.c_str());
    const std::string what = e.what_without_backtrace();
    throw std::runtime_error("export: cannot write " + path + ": " + what.substr(0, what.find('\n')));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("export: cannot rename " + tmp + " to " + path);
  }
}

}  // namespace seac::agents
