// The `seac._seac` extension: environments, vector environments and trained
// policies for Python (the user-facing API is python/seac/__init__.py).
//
// - EnvCore: one environment. Observations are returned as new arrays (the
//   single-environment API copies, like upstream's).
// - VectorCore: sim::VectorEnv. Its observation, reward and end-flag buffers
//   are exposed once as numpy views (no copy); `step` writes into them in
//   place with the GIL released, and allocates nothing.
// - PolicyCore: a learner loaded from a checkpoint (train::load_policy).
// Worlds with available-action masks expose them as bool arrays
// ([agent, n] from EnvCore, views [env, agent, n] from VectorCore, None for
// worlds without), and PolicyCore.act takes one to act among the available
// actions.
// Every error of the project (sim::Error, std::runtime_error: one line naming
// the field and value, as the CLI prints it) becomes ValueError; a wrong
// action dtype is TypeError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agents/torchscript.h"
#include "render/env_renderer.h"
#include "sim/json_int.h"
#include "sim/registry.h"
#include "sim/vector_env.h"
#include "train/trainer.h"

namespace py = pybind11;
using namespace seac;

namespace {

// TypeError from the bindings (ValueError is every other project error).
struct TypeErrorMsg : std::runtime_error {
  using std::runtime_error::runtime_error;
};

py::array_t<float> copy_floats(const std::vector<float>& v) {
  py::array_t<float> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// Throws unless `a` has `shape` ([.., agents, dims]); with `one_component`,
// [.., agents] is accepted too.
void check_action_shape(const py::array& a, const std::vector<py::ssize_t>& shape, bool one_component,
                        const char* what) {
  std::vector<py::ssize_t> got(a.shape(), a.shape() + a.ndim());
  std::vector<py::ssize_t> want = shape;
  if (one_component && got.size() + 1 == want.size()) want.pop_back();
  if (got == want) return;
  std::string g, w;
  for (auto x : got) g += (g.empty() ? "" : ", ") + std::to_string(x);
  for (auto x : want) w += (w.empty() ? "" : ", ") + std::to_string(x);
  throw std::runtime_error(std::string(what) + ": shape (" + g + ") does not match (" + w + ")");
}

// Checks the dtype and shape of an action array against `shape` and returns
// it as int32 values in `out` (no copy when it already is C-contiguous int32:
// then `*direct` points at its data). Ranges are checked against `nvec`.
const int* discrete_actions(const py::array& a, const std::vector<py::ssize_t>& shape,
                            const std::vector<int>& nvec, std::vector<int>& out, const char* what) {
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u')
    throw TypeErrorMsg(std::string(what) + ": this environment takes integer actions; got dtype " +
                       std::string(py::str(a.dtype())));
  check_action_shape(a, shape, nvec.size() == 1, what);
  const std::size_t n = static_cast<std::size_t>(a.size());
  const int* data = nullptr;
  if (py::isinstance<py::array_t<std::int32_t, py::array::c_style>>(a)) {
    data = static_cast<const int*>(a.data());
  } else {
    py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> wide(a);
    out.resize(n);
    const std::int64_t* w = wide.data();
    for (std::size_t i = 0; i < n; ++i) {
      if (w[i] < INT32_MIN || w[i] > INT32_MAX)
        throw std::runtime_error(std::string(what) + ": action " + std::to_string(w[i]) + " at flat index " +
                                 std::to_string(i) + " is out of range");
      out[i] = static_cast<int>(w[i]);
    }
    data = out.data();
  }
  const std::size_t dims = nvec.size();
  for (std::size_t i = 0; i < n; ++i) {
    const int limit = nvec[i % dims];
    if (data[i] < 0 || data[i] >= limit) {
      const std::size_t agents = static_cast<std::size_t>(shape[shape.size() - 2]);
      const std::size_t row = i / dims;
      std::string where = "agent " + std::to_string(row % agents);
      if (shape.size() == 3) where = "env " + std::to_string(row / agents) + ", " + where;
      if (dims > 1) where += ", component " + std::to_string(i % dims);
      throw std::runtime_error(std::string(what) + ": action " + std::to_string(data[i]) + " of " + where +
                               " is out of range [0, " + std::to_string(limit) + ")");
    }
  }
  return data;
}

// Checks the dtype and shape of a float action array against `shape` ([..,
// agents, dims]; [.., agents] is accepted for one-dimensional Boxes) and
// returns it as float32 (no copy when it already is C-contiguous float32).
// Values outside the Box are clipped by the world; NaN raises there.
const float* float_actions(const py::array& a, const std::vector<py::ssize_t>& shape, std::vector<float>& out,
                           const char* what) {
  if (a.dtype().kind() != 'f')
    throw TypeErrorMsg(std::string(what) + ": this environment takes float actions (control=continuous); got dtype " +
                       std::string(py::str(a.dtype())));
  check_action_shape(a, shape, shape.back() == 1, what);
  if (py::isinstance<py::array_t<float, py::array::c_style>>(a)) return static_cast<const float*>(a.data());
  py::array_t<float, py::array::c_style | py::array::forcecast> f(a);
  out.assign(f.data(), f.data() + f.size());
  return out.data();
}

class EnvCore {
 public:
  EnvCore(const std::string& id, const std::vector<std::string>& args)
      : spec_(sim::parse_env_id(id, args)), env_(sim::make_env(spec_)) {}

  const sim::Env& env() const { return *env_; }
  const sim::EnvSpec& spec() const { return spec_; }

  void reset(std::optional<std::uint64_t> seed) {
    if (seed)
      env_->reset(*seed);
    else
      env_->reset();
  }

  void step(const py::array& actions) {
    const auto& as = env_->action_space();
    if (!as.discrete()) {
      env_->step(float_actions(actions, {env_->num_agents(), as.dims()}, fbuf_, "actions"));
      return;
    }
    const int* data = discrete_actions(actions, {env_->num_agents(), as.dims()}, as.nvec, buf_, "actions");
    env_->step(data);
  }

  py::array_t<float> obs() const {
    py::array_t<float> a({env_->num_agents(), env_->obs_size()});
    std::copy(env_->obs_all(), env_->obs_all() + static_cast<long>(env_->num_agents()) * env_->obs_size(),
              a.mutable_data());
    return a;
  }
  std::vector<float> rewards() const {
    return std::vector<float>(env_->rewards(), env_->rewards() + env_->num_agents());
  }
  // [agents, n] bool (True = available), a new array; None without masks.
  py::object action_mask() const {
    const std::uint8_t* m = env_->action_mask();
    if (!m) return py::none();
    const int n = env_->action_space().n();
    py::array a(py::dtype("bool"), {env_->num_agents(), n});
    std::copy(m, m + static_cast<long>(env_->num_agents()) * n, static_cast<std::uint8_t*>(a.mutable_data()));
    return std::move(a);
  }
  std::string state() const { return env_->state().dump(); }
  std::string info() const { return env_->step_info().dump(); }
  void set_state(const std::string& text) {
    nlohmann::json j = sim::parse_json_limited(text);
    if (j.is_discarded()) {
      try {
        const nlohmann::json unused = nlohmann::json::parse(text);  // throws the parser's message
        (void)unused;
      } catch (const nlohmann::json::exception& e) {
        throw std::runtime_error(std::string("state: not valid JSON (") + e.what() + ")");
      }
    }
    env_->set_state(j);
  }

  py::array_t<std::uint8_t> render(int width, int height, const std::string& camera) {
    render::RenderOptions o;
    o.width = width;
    o.height = height;
    o.camera = camera;
    if (!renderer_ || render_width_ != width || render_height_ != height || render_camera_ != camera) {
      renderer_.reset();
      renderer_ = std::make_unique<render::EnvRenderer>(*env_, o);
      render_width_ = width;
      render_height_ = height;
      render_camera_ = camera;
    }
    renderer_->render(*env_, frame_);
    py::array_t<std::uint8_t> a({frame_.height(), frame_.width(), 3});
    std::copy(frame_.data(), frame_.data() + frame_.size_bytes(), a.mutable_data());
    return a;
  }

 private:
  sim::EnvSpec spec_;
  std::unique_ptr<sim::Env> env_;
  std::vector<int> buf_;
  std::vector<float> fbuf_;
  std::unique_ptr<render::EnvRenderer> renderer_;
  int render_width_ = 0, render_height_ = 0;
  std::string render_camera_;
  render::Image frame_;
};

class VectorCore {
 public:
  VectorCore(const std::string& id, const std::vector<std::string>& args, int num_envs, int time_limit)
      : spec_(sim::parse_env_id(id, args)) {
    if (num_envs < 1) throw std::runtime_error("num_envs: must be >= 1, got " + std::to_string(num_envs));
    if (time_limit < 0) throw std::runtime_error("time_limit: must be >= 0, got " + std::to_string(time_limit));
    std::vector<std::unique_ptr<sim::Env>> envs;
    envs.reserve(static_cast<std::size_t>(num_envs));
    for (int i = 0; i < num_envs; ++i) envs.push_back(sim::make_env(spec_));
    venv_ = std::make_unique<sim::VectorEnv>(std::move(envs), time_limit);
    terminated_.assign(static_cast<std::size_t>(num_envs), 0);
    shape_ = {num_envs, venv_->num_agents(), venv_->action_space().dims()};
  }

  sim::VectorEnv& venv() { return *venv_; }
  const sim::EnvSpec& spec() const { return spec_; }

  void reset(std::uint64_t seed) {
    venv_->reset(seed);
    std::fill(terminated_.begin(), terminated_.end(), 0);
  }

  void step(const py::array& actions) {
    const auto& as = venv_->action_space();
    const sim::Actions data = as.discrete()
                                  ? sim::Actions(discrete_actions(actions, shape_, as.nvec, buf_, "actions"))
                                  : sim::Actions(float_actions(actions, shape_, fbuf_, "actions"));
    {
      py::gil_scoped_release release;
      venv_->step(data);
      const std::uint8_t* ended = venv_->ended();
      const std::uint8_t* trunc = venv_->truncated();
      for (std::size_t e = 0; e < terminated_.size(); ++e) terminated_[e] = ended[e] && !trunc[e];
    }
  }

  // Views of the buffers; `self` keeps this object alive while a view exists.
  py::array obs_view(py::object self) {
    return py::array_t<float>({venv_->num_envs(), venv_->num_agents(), venv_->obs_size()}, venv_->obs(), self);
  }
  py::array rewards_view(py::object self) {
    return py::array_t<float>({venv_->num_envs(), venv_->num_agents()}, venv_->rewards(), self);
  }
  py::array terminated_view(py::object self) {
    return py::array(py::dtype("bool"), {venv_->num_envs()}, {1}, terminated_.data(), self);
  }
  py::array truncated_view(py::object self) {
    return py::array(py::dtype("bool"), {venv_->num_envs()}, {1}, venv_->truncated(), self);
  }
  // [env, agent, n] bool views of the masks (None without masks).
  py::object mask_view(py::object self, bool final) {
    const std::uint8_t* m = final ? venv_->final_action_mask() : venv_->action_mask();
    if (!m) return py::none();
    const py::ssize_t n = venv_->action_space().n(), agents = venv_->num_agents();
    return py::array(py::dtype("bool"), {static_cast<py::ssize_t>(venv_->num_envs()), agents, n},
                     {agents * n, n, static_cast<py::ssize_t>(1)}, m, self);
  }

  py::list finished() const {
    py::list out;
    for (const auto& ep : venv_->finished()) {
      py::dict d;
      d["env"] = ep.env;
      d["length"] = ep.length;
      d["returns"] = ep.returns;
      out.append(d);
    }
    return out;
  }

 private:
  sim::EnvSpec spec_;
  std::unique_ptr<sim::VectorEnv> venv_;
  std::vector<std::uint8_t> terminated_;
  std::vector<py::ssize_t> shape_;
  std::vector<int> buf_;
  std::vector<float> fbuf_;
};

class PolicyCore {
 public:
  PolicyCore(const std::string& path, bool best) : p_(train::load_policy(path, best)) {}

  const train::LoadedPolicy& loaded() const { return p_; }
  const agents::LearnerShape& shape() const { return p_.learner->shape(); }

  // obs: [n, agents, obs] float32 (other float dtypes are converted).
  py::array_t<float, py::array::c_style | py::array::forcecast> check_obs(const py::array& obs) const {
    if (obs.dtype().kind() != 'f')
      throw TypeErrorMsg("obs: float observations expected; got dtype " + std::string(py::str(obs.dtype())));
    py::array_t<float, py::array::c_style | py::array::forcecast> o(obs);
    if (o.ndim() != 3 || o.shape(1) != shape().num_agents || o.shape(2) != shape().obs_size)
      throw std::runtime_error("obs: shape " + shape_text(o) + " does not fit the policy ([n, " +
                               std::to_string(shape().num_agents) + ", " + std::to_string(shape().obs_size) + "])");
    return o;
  }

  // Discrete: int32 [n, agents]; continuous: float32 [n, agents, action_dim]
  // (unclipped Gaussian samples, or the means when greedy). `mask` (None, or
  // [n, agents, num_actions], nonzero = available): discrete actions among
  // the available ones only.
  py::array act(const py::array& obs, bool greedy, const py::object& mask) {
    auto o = check_obs(obs);
    const int n = static_cast<int>(o.shape(0));
    if (shape().continuous()) {
      if (!mask.is_none()) throw std::runtime_error("mask: a continuous policy takes no action mask");
      py::array_t<float> a({n, shape().num_agents, shape().action_dim});
      p_.learner->act_eval(o.data(), n, a.mutable_data(), greedy);
      return std::move(a);
    }
    py::array_t<bool, py::array::c_style | py::array::forcecast> m;
    if (!mask.is_none()) {
      m = py::array_t<bool, py::array::c_style | py::array::forcecast>(py::array::ensure(mask));
      if (!m || m.ndim() != 3 || m.shape(0) != n || m.shape(1) != shape().num_agents ||
          m.shape(2) != shape().num_actions)
        throw std::runtime_error("mask: shape " + (m ? shape_text(m) : std::string("?")) +
                                 " does not fit the observations and policy ([" + std::to_string(n) + ", " +
                                 std::to_string(shape().num_agents) + ", " + std::to_string(shape().num_actions) +
                                 "])");
    }
    const auto* mp = mask.is_none() ? nullptr : reinterpret_cast<const std::uint8_t*>(m.data());
    py::array_t<std::int32_t> a({n, shape().num_agents});
    p_.learner->act_eval(o.data(), n, a.mutable_data(), greedy, mp);
    return std::move(a);
  }

  // Continuous: the log standard deviations [agents, action_dim].
  py::array_t<float> log_std() const {
    py::array_t<float> a({shape().num_agents, shape().action_dim});
    p_.learner->log_std(a.mutable_data());
    return a;
  }

  py::tuple forward(const py::array& obs) {
    auto o = check_obs(obs);
    const int n = static_cast<int>(o.shape(0));
    py::array_t<float> logits({n, shape().num_agents, shape().head()});
    py::array_t<float> values({n, shape().num_agents});
    p_.learner->forward_eval(o.data(), n, logits.mutable_data(), values.mutable_data());
    return py::make_tuple(logits, values);
  }

  void seed(std::uint64_t s) { p_.learner->seed_eval(s); }
  void export_torchscript(const std::string& out) { agents::export_torchscript(*p_.learner, out); }

 private:
  static std::string shape_text(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + ")";
  }
  train::LoadedPolicy p_;
};

py::dict space_of(const sim::Env& env) {
  py::dict d;
  const auto& obs = env.observation_space();
  d["obs_low"] = copy_floats(obs.low);
  d["obs_high"] = copy_floats(obs.high);
  const auto& as = env.action_space();
  d["nvec"] = as.nvec;
  d["action_low"] = copy_floats(as.low);
  d["action_high"] = copy_floats(as.high);
  return d;
}

}  // namespace

PYBIND11_MODULE(_seac, m) {
  m.doc() = "seac: exact LBF / RWARE ports, MuJoCo worlds and SEAC policies (C++ core)";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const TypeErrorMsg& e) {
      PyErr_SetString(PyExc_TypeError, e.what());
    } catch (const std::runtime_error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  m.def("env_ids", [] {
    std::vector<std::string> ids;
    for (const auto& f : sim::env_families())
      for (const auto& e : f.examples) ids.push_back(e);
    return ids;
  });

  py::class_<EnvCore>(m, "EnvCore")
      .def(py::init<const std::string&, const std::vector<std::string>&>())
      .def_property_readonly("id", [](const EnvCore& c) { return c.spec().id; })
      .def_property_readonly("family", [](const EnvCore& c) { return c.spec().family; })
      .def_property_readonly("params", [](const EnvCore& c) { return c.spec().params.dump(); })
      .def_property_readonly("num_agents", [](const EnvCore& c) { return c.env().num_agents(); })
      .def_property_readonly("obs_size", [](const EnvCore& c) { return c.env().obs_size(); })
      .def_property_readonly("spaces", [](const EnvCore& c) { return space_of(c.env()); })
      .def("reset", &EnvCore::reset, py::arg("seed") = py::none())
      .def("step", &EnvCore::step)
      .def("obs", &EnvCore::obs)
      .def("action_mask", &EnvCore::action_mask)
      .def("rewards", &EnvCore::rewards)
      .def_property_readonly("done", [](const EnvCore& c) { return c.env().done(); })
      .def_property_readonly("truncated", [](const EnvCore& c) { return c.env().truncated(); })
      .def("state", &EnvCore::state)
      .def("info", &EnvCore::info)
      .def("set_state", &EnvCore::set_state)
      .def("render", &EnvCore::render, py::arg("width") = 640, py::arg("height") = 480, py::arg("camera") = "");

  py::class_<VectorCore>(m, "VectorCore")
      .def(py::init<const std::string&, const std::vector<std::string>&, int, int>())
      .def_property_readonly("id", [](const VectorCore& c) { return c.spec().id; })
      .def_property_readonly("params", [](const VectorCore& c) { return c.spec().params.dump(); })
      .def_property_readonly("num_envs", [](VectorCore& c) { return c.venv().num_envs(); })
      .def_property_readonly("num_agents", [](VectorCore& c) { return c.venv().num_agents(); })
      .def_property_readonly("obs_size", [](VectorCore& c) { return c.venv().obs_size(); })
      .def_property_readonly("time_limit", [](VectorCore& c) { return c.venv().time_limit(); })
      .def_property_readonly("spaces", [](VectorCore& c) { return space_of(c.venv().env(0)); })
      .def("reset", &VectorCore::reset)
      .def("step", &VectorCore::step)
      .def("obs_view", [](py::object self) { return self.cast<VectorCore&>().obs_view(self); })
      .def("rewards_view", [](py::object self) { return self.cast<VectorCore&>().rewards_view(self); })
      .def("terminated_view", [](py::object self) { return self.cast<VectorCore&>().terminated_view(self); })
      .def("truncated_view", [](py::object self) { return self.cast<VectorCore&>().truncated_view(self); })
      .def("action_mask_view", [](py::object self) { return self.cast<VectorCore&>().mask_view(self, false); })
      .def("final_action_mask_view", [](py::object self) { return self.cast<VectorCore&>().mask_view(self, true); })
      .def("finished", &VectorCore::finished);

  py::class_<PolicyCore>(m, "PolicyCore")
      .def(py::init<const std::string&, bool>(), py::arg("path"), py::arg("best") = false)
      .def_property_readonly("num_agents", [](const PolicyCore& p) { return p.shape().num_agents; })
      .def_property_readonly("obs_size", [](const PolicyCore& p) { return p.shape().obs_size; })
      .def_property_readonly("num_actions", [](const PolicyCore& p) { return p.shape().num_actions; })
      .def_property_readonly("action_dim", [](const PolicyCore& p) { return p.shape().action_dim; })
      .def_property_readonly("action_masks", [](const PolicyCore& p) { return p.shape().action_masks; })
      .def("log_std", &PolicyCore::log_std)
      .def_property_readonly("checkpoint", [](const PolicyCore& p) { return p.loaded().checkpoint; })
      .def_property_readonly("timesteps", [](const PolicyCore& p) { return p.loaded().timesteps; })
      .def_property_readonly("config", [](const PolicyCore& p) { return p.loaded().config.to_json().dump(); })
      .def("act", &PolicyCore::act, py::arg("obs"), py::arg("greedy") = false, py::arg("mask") = py::none())
      .def("forward", &PolicyCore::forward)
      .def("seed", &PolicyCore::seed)
      .def("export_torchscript", &PolicyCore::export_torchscript);
}
