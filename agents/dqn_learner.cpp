// IQL and SEQL (SEAC paper, appendix; upstream uoe-agents/seac, seql/):
// one Q-network and one target network per agent (agents/q_net.h), a replay
// buffer per agent, epsilon-greedy acting, and one DQN update of every agent
// each `num_steps` (upstream's steps_per_update) environment steps.
//
// Driven through the Learner interface like the actor-critics, with
// num_processes environments (upstream: 1):
//   act()      epsilon-greedy on every agent's online network; while fewer
//              than `warmup` transitions are stored, uniformly random actions
//              (upstream's fill_buffer(5000) before training; here those
//              steps count as timesteps of the run). After the warm-up, every
//              act() call anneals epsilon once, as upstream's Agent.step does
//              per call:
//                plain: eps <- eps * goal_epsilon^(1 / epsilon_steps)
//                slow:  c <- c * f, f = epsilon_decay^(1 / epsilon_steps), c starting at f,
//                       eps = max(0.1 + (epsilon_decay - c) / epsilon_decay, goal_epsilon)
//              (plain never clamps, as upstream). Exploration draws a uniform
//              random action and a uniform u per agent and env, and takes the
//              greedy action when u > eps (upstream's onehot_from_logits).
//   observe()  appends one transition per env to every agent's buffer: its
//              observation, action, reward, next observation (the episode's
//              last one where the episode ended: `final_obs`), and done = a
//              true end (ended and not truncated).
//   update()   once `batch_size` transitions are stored and the warm-up is
//              over: IQL samples batch_size transitions from each agent's own
//              buffer and updates that agent; SEQL samples batch_size / N
//              from every agent's buffer once (indices drawn for each buffer
//              separately, as upstream's sample_shared), and updates every
//              agent on the whole batch, its own block plus lambda
//              (seac_coef) times the rest. Agents are updated one after
//              another (agent 0 first), then every target network moves by
//              tau. Indices are uniform over the stored transitions.
// Evaluation acts greedily, or (not greedy: the trainer's stochastic
// evaluation) with upstream's evaluation epsilon of 0.01.
//
// Action masks (LearnerShape::action_masks): every choice is among the
// available actions of its state only. Exploration's random action is
// uniform over the available ones (the k-th available action for k uniform
// in [0, count): the same two draws as without masks), the greedy action is
// the first best available one, and each replay transition stores its next
// state's mask (the ended episode's last one where it ended: final_mask), so
// that every target kind of agents/q_net.h takes its max / argmax over the
// next state's available actions (QBatch::next_masks). Upstream's seql has
// no masks in its training loop or its replay buffer: its Agent.step takes
// an unused `available_actions` argument that would set unavailable
// Q-values to -1e9 for the greedy choice only (its random exploration and
// its targets stay over all actions, and that code path asserts an
// attribute the class never sets). We follow what masked worlds need
// (pymarl / epymarl's choice for SMAC): an unavailable action is never
// taken, explored or bootstrapped from.
//
// Not reproduced: upstream also anneals epsilon during its evaluation
// episodes (5 of every 50 episodes), and stores actions one-hot, so that a
// tie of Q-values makes a multi-hot action. Here evaluation leaves epsilon
// alone and a tie takes the first action.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agents/action_mask.h"
#include "agents/learner.h"
#include "agents/learner_file.h"
#include "agents/learner_internal.h"
#include "agents/q_net.h"
#include "agents/rng.h"

namespace seac::agents {
namespace {

constexpr std::uint32_t kFileVersion = 2;  // the learner files' shared version (agents/learner.cpp)
constexpr std::uint32_t kDqnFormat = 1;    // this learner's layout after the shared prefix
// Format 2 (written only by a learner with action masks, so that every other
// file stays format 1 byte for byte) adds the current masks after the
// current actions and, after the replay observations, every transition's
// next-state mask.
constexpr std::uint32_t kDqnFormatMasked = 2;
constexpr double kEvalEpsilon = 0.01;      // upstream train.py eval: onehot_from_logits(q, 0.01)

class DqnLearner final : public Learner {
 public:
  DqnLearner(const Hyperparams& hp, const LearnerShape& shape, std::uint64_t seed)
      : hp_(hp), shape_(shape), rng_(seed), eval_rng_(seed ^ kEvalStream) {
    N_ = shape.num_agents;
    E_ = shape.num_envs;
    D_ = shape.obs_size;
    A_ = shape.num_actions;
    T_ = hp.num_steps;
    cap_ = hp.buffer_capacity;
    seql_ = hp.algo == Algo::kSeql;
    masked_ = shape.action_masks;
    targets_ = parse_targets(hp.targets);
    AdamConfig adam;
    adam.lr = hp.lr;
    adam.eps = hp.adam_eps;
    const QShape qs{D_, hp.hidden, A_};
    const int rows = std::max(hp.batch_size, E_);
    backend_ = hp.backend == Backend::kTorch ? make_torch_q_backend(N_, qs, adam)
                                             : make_fast_q_backend(N_, qs, adam, rows);
    const QLayout& L = backend_->layout();
    // upstream: the target starts as a copy of the online network (hard_update)
    std::vector<float> params(static_cast<std::size_t>(N_) * L.count);
    for (int n = 0; n < N_; ++n) init_q_params(L, rng_, params.data() + static_cast<long>(n) * L.count);
    backend_->set_params(params.data(), params.data());

    eps_ = hp.epsilon;
    const double steps = static_cast<double>(hp.epsilon_steps);
    decay_factor_ = hp.epsilon_anneal_slow ? std::pow(hp.epsilon_decay, 1.0 / steps)
                                           : std::pow(hp.goal_epsilon, 1.0 / steps);
    decay_current_ = decay_factor_;

    // The buffers are allocated once and left uninitialised: pages are
    // touched as transitions arrive, and nothing allocates per step.
    const std::size_t per = static_cast<std::size_t>(N_) * cap_;
    obs_buf_.reset(new float[per * D_]);
    next_buf_.reset(new float[per * D_]);
    act_buf_.reset(new std::int32_t[per]);
    rew_buf_.reset(new float[per]);
    done_buf_.reset(new float[per]);
    if (masked_) next_mask_buf_.reset(new std::uint8_t[per * A_]);

    cur_obs_.assign(static_cast<std::size_t>(E_) * N_ * D_, 0.f);
    last_actions_.assign(static_cast<std::size_t>(E_) * N_, 0);
    if (masked_) cur_mask_.assign(static_cast<std::size_t>(E_) * N_ * A_, 1);
    gather_.assign(static_cast<std::size_t>(E_) * D_, 0.f);
    q_.assign(static_cast<std::size_t>(E_) * A_, 0.f);
    const auto bs = static_cast<std::size_t>(hp.batch_size);
    b_obs_.assign(bs * D_, 0.f);
    b_next_.assign(bs * D_, 0.f);
    b_act_.assign(bs, 0);
    b_rew_.assign(bs, 0.f);
    b_done_.assign(bs, 0.f);
    if (masked_) b_next_mask_.assign(bs * A_, 1);
  }

  const LearnerShape& shape() const override { return shape_; }
  const Hyperparams& hyperparams() const override { return hp_; }
  QBackend& backend() { return *backend_; }
  double epsilon() const { return eps_; }

  using Learner::act_eval;
  using Learner::observe;
  using Learner::start;

  void start(const float* obs, const std::uint8_t* mask) override {
    check_mask_given("start", mask, "mask");
    if (mask) {
      check_mask_rows(mask, static_cast<long>(E_) * N_, A_, N_, "learner start()");
      std::memcpy(cur_mask_.data(), mask, cur_mask_.size());
    }
    std::memcpy(cur_obs_.data(), obs, sizeof(float) * cur_obs_.size());
    step_ = 0;
    acted_ = false;
    started_ = true;
  }

  void act(int* actions) override {
    if (!started_) throw std::runtime_error("learner act(): start() was not called");
    if (acted_) throw std::runtime_error("learner act(): observe() was not called after the last act()");
    const bool warm = added_ < hp_.warmup;
    for (int a = 0; a < N_; ++a) {
      if (!warm) {
        for (int e = 0; e < E_; ++e)
          std::memcpy(gather_.data() + static_cast<long>(e) * D_, obs_of(cur_obs_.data(), e, a), sizeof(float) * D_);
        backend_->q_values(a, gather_.data(), E_, q_.data());
      }
      for (int e = 0; e < E_; ++e) {
        const std::uint8_t* m = masked_ ? cur_mask_.data() + (static_cast<long>(e) * N_ + a) * A_ : nullptr;
        const int random = m ? kth_available(m, A_, uniform_int(rng_, count_available(m, A_))) : uniform_int(rng_, A_);
        int action = random;
        if (!warm) {
          const double u = rng_.uniform();
          if (u > eps_) {
            const float* q = q_.data() + static_cast<long>(e) * A_;
            action = m ? masked_argmax(q, m, A_) : argmax(q);
          }
        }
        last_actions_[static_cast<long>(e) * N_ + a] = action;
        actions[static_cast<long>(e) * N_ + a] = action;
      }
    }
    if (!warm) anneal();
    acted_ = true;
  }

  void act(float*) override { throw_discrete("act"); }

  void observe(const float* next_obs, const float* rewards, const std::uint8_t* ended,
               const std::uint8_t* truncated, const float* final_obs, const std::uint8_t* next_mask,
               const std::uint8_t* final_mask) override {
    if (!acted_) throw std::runtime_error("learner observe(): act() was not called for this step");
    check_mask_given("observe", next_mask, "next_mask");
    const auto scale = static_cast<float>(hp_.reward_scale);
    for (int e = 0; e < E_; ++e)
      if (ended[e] && !final_obs)
        throw std::runtime_error("learner observe(): " + algo_name(hp_.algo) +
                                 " needs the final observations of ended episodes (final_obs)");
    if (masked_) {
      check_mask_rows(next_mask, static_cast<long>(E_) * N_, A_, N_, "learner observe()");
      for (int e = 0; e < E_; ++e)
        if (ended[e]) {
          if (!final_mask)
            throw std::runtime_error("learner observe(): " + algo_name(hp_.algo) +
                                     " with action masks needs the final masks of ended episodes (final_mask)");
          check_mask_rows(final_mask + static_cast<long>(e) * N_ * A_, N_, A_, N_, "learner observe() final_mask",
                          static_cast<long>(e) * N_);
        }
    }
    for (int e = 0; e < E_; ++e) {
      const float* next = ended[e] ? final_obs : next_obs;
      const std::uint8_t* nmask = ended[e] ? final_mask : next_mask;
      const float done = ended[e] && !truncated[e] ? 1.f : 0.f;
      for (int a = 0; a < N_; ++a) {
        const std::size_t slot = static_cast<std::size_t>(a) * cap_ + pos_;
        std::memcpy(obs_buf_.get() + slot * D_, obs_of(cur_obs_.data(), e, a), sizeof(float) * D_);
        std::memcpy(next_buf_.get() + slot * D_, obs_of(next, e, a), sizeof(float) * D_);
        if (masked_)
          std::memcpy(next_mask_buf_.get() + slot * A_, nmask + (static_cast<long>(e) * N_ + a) * A_,
                      static_cast<std::size_t>(A_));
        act_buf_[slot] = last_actions_[static_cast<long>(e) * N_ + a];
        rew_buf_[slot] = rewards[static_cast<long>(e) * N_ + a] * scale;
        done_buf_[slot] = done;
      }
      pos_ = pos_ + 1 == cap_ ? 0 : pos_ + 1;
      size_ = std::min(size_ + 1, cap_);
      ++added_;
    }
    std::memcpy(cur_obs_.data(), next_obs, sizeof(float) * cur_obs_.size());
    if (masked_) std::memcpy(cur_mask_.data(), next_mask, cur_mask_.size());
    ++step_;
    acted_ = false;
  }

  UpdateStats update() override {
    if (step_ != T_)
      throw std::runtime_error("learner update(): " + std::to_string(step_) + " of " + std::to_string(T_) +
                               " steps (num_steps) observed");
    step_ = 0;
    UpdateStats st;
    if (added_ < hp_.warmup || size_ < hp_.batch_size) {
      st.optimised = false;
      return st;
    }
    st.value_loss.assign(static_cast<std::size_t>(N_), 0.f);
    st.seac_value_loss.assign(static_cast<std::size_t>(N_), 0.f);
    st.grad_norm.assign(static_cast<std::size_t>(N_), 0.f);
    QBatch b;
    b.rows = hp_.batch_size;
    b.obs = b_obs_.data();
    b.actions = b_act_.data();
    b.rewards = b_rew_.data();
    b.next_obs = b_next_.data();
    b.dones = b_done_.data();
    b.next_masks = masked_ ? b_next_mask_.data() : nullptr;
    b.lambda = static_cast<float>(hp_.seac_coef);
    b.gamma = static_cast<float>(hp_.gamma);
    b.done_mask = hp_.done_mask;
    b.targets = targets_;
    b.max_grad_norm = static_cast<float>(hp_.max_grad_norm);
    const int per = seql_ ? hp_.batch_size / N_ : hp_.batch_size;
    if (seql_)
      for (int k = 0; k < N_; ++k) sample(k, k * per, per);
    for (int i = 0; i < N_; ++i) {
      if (seql_) {
        b.own_begin = i * per;
        b.own_end = (i + 1) * per;
      } else {
        sample(i, 0, per);
        b.own_begin = 0;
        b.own_end = per;
      }
      const QStats q = backend_->update(i, b);
      st.value_loss[static_cast<std::size_t>(i)] = q.own_loss;
      st.seac_value_loss[static_cast<std::size_t>(i)] = q.other_loss;
      st.grad_norm[static_cast<std::size_t>(i)] = q.grad_norm;
    }
    backend_->soft_update(static_cast<float>(hp_.tau));
    return st;
  }

  void seed_eval(std::uint64_t seed) override { eval_rng_ = LearnerRng(seed ^ kEvalStream); }

  void forward_eval(const float* obs, int n, float* head, float* values) override {
    if (n < 0) throw std::runtime_error("learner forward_eval(): n must be >= 0, got " + std::to_string(n));
    for (int a = 0; a < N_; ++a) {
      eval_q(a, obs, n);
      for (int r = 0; r < n; ++r) {
        const float* q = eval_q_.data() + static_cast<long>(r) * A_;
        std::memcpy(head + (static_cast<long>(r) * N_ + a) * A_, q, sizeof(float) * A_);
        values[static_cast<long>(r) * N_ + a] = q[argmax(q)];
      }
    }
  }

  void act_eval(const float* obs, int n, int* actions, bool greedy, const std::uint8_t* mask) override {
    if (n < 0) throw std::runtime_error("learner act_eval(): n must be >= 0, got " + std::to_string(n));
    if (mask) check_mask_rows(mask, static_cast<long>(n) * N_, A_, N_, "learner act_eval()");
    for (int a = 0; a < N_; ++a) {
      eval_q(a, obs, n);
      for (int r = 0; r < n; ++r) {
        const std::uint8_t* m = mask ? mask + (static_cast<long>(r) * N_ + a) * A_ : nullptr;
        const float* q = eval_q_.data() + static_cast<long>(r) * A_;
        int action = m ? masked_argmax(q, m, A_) : argmax(q);
        if (!greedy) {
          const int random =
              m ? kth_available(m, A_, uniform_int(eval_rng_, count_available(m, A_))) : uniform_int(eval_rng_, A_);
          if (eval_rng_.uniform() <= kEvalEpsilon) action = random;
        }
        actions[static_cast<long>(r) * N_ + a] = action;
      }
    }
  }

  void act_eval(const float*, int, float*, bool) override { throw_discrete("act_eval"); }
  void log_std(float*) const override { throw_discrete("log_std"); }

  std::string to_bytes() const override {
    const QLayout& L = backend_->layout();
    const std::size_t P = static_cast<std::size_t>(N_) * L.count;
    std::vector<float> online(P), target(P), m(P), v(P);
    std::vector<std::int64_t> steps(static_cast<std::size_t>(N_));
    backend_->get_params(online.data(), target.data());
    backend_->get_optim(m.data(), v.data(), steps.data());
    Writer w;
    w.bytes().reserve(file_size_estimate());
    w.bytes().append(kMagic, sizeof(kMagic));
    w.pod(kFileVersion);
    w.str(algo_name(hp_.algo));
    w.pod(masked_ ? kDqnFormatMasked : kDqnFormat);
    for (int x : sizes()) w.pod<std::int32_t>(x);
    w.str(hp_.to_json().dump());
    w.vec(online);
    w.vec(target);
    w.vec(m);
    w.vec(v);
    w.vec(steps);
    w.pod(rng_.words());
    w.pod(eval_rng_.words());
    w.pod(eps_);
    w.pod(decay_current_);
    w.pod<std::uint8_t>(started_);
    w.pod<std::uint8_t>(acted_);
    w.pod<std::int32_t>(step_);
    w.vec(cur_obs_);
    w.vec(last_actions_);
    if (masked_) w.vec(cur_mask_);
    w.pod<std::int64_t>(added_);
    w.pod<std::int32_t>(size_);
    w.pod<std::int32_t>(pos_);
    // Only the stored transitions, agent by agent; the observations last.
    const auto n = static_cast<std::size_t>(size_);
    for (int a = 0; a < N_; ++a) {
      const std::size_t base = static_cast<std::size_t>(a) * cap_;
      w.span(act_buf_.get() + base, n);
      w.span(rew_buf_.get() + base, n);
      w.span(done_buf_.get() + base, n);
    }
    for (int a = 0; a < N_; ++a) {
      const std::size_t base = static_cast<std::size_t>(a) * cap_ * D_;
      w.span(obs_buf_.get() + base, n * D_);
      w.span(next_buf_.get() + base, n * D_);
    }
    if (masked_)
      for (int a = 0; a < N_; ++a)
        w.span(next_mask_buf_.get() + static_cast<std::size_t>(a) * cap_ * A_, n * A_);
    w.pod(fnv1a_words(w.bytes().data(), w.bytes().size()));
    return std::move(w.bytes());
  }

  void save(const std::string& path) const override { write_learner_file(path, to_bytes()); }
  void load(const std::string& path) override { from_bytes(read_learner_file(path), path); }

  void from_bytes(const std::string& buf, const std::string& path) override {
    check_learner_file(buf, path, algo_name(hp_.algo), fnv1a_words);
    Reader r(buf, path);
    const auto version = r.pod<std::uint32_t>();
    if (version != kFileVersion)
      r.fail("version " + std::to_string(version) + ", expected " + std::to_string(kFileVersion));
    const std::string algo = r.str();
    if (algo != algo_name(hp_.algo))
      r.fail("algorithm '" + algo + "' does not match the learner's " + algo_name(hp_.algo));
    const auto format = r.pod<std::uint32_t>();
    if (format != kDqnFormat && format != kDqnFormatMasked)
      r.fail(algo + " format " + std::to_string(format) + ", expected " + std::to_string(kDqnFormat) + " or " +
             std::to_string(kDqnFormatMasked));
    if ((format == kDqnFormatMasked) != masked_)
      r.fail(masked_ ? "a learner without action masks does not fit this learner with (the environment has them)"
                     : "a learner with action masks does not fit this learner without (the environment has none)");
    const char* names[] = {"agent count", "observation size", "action count",   "env count",
                           "num_steps",   "hidden size",      "parameters per network", "buffer_capacity"};
    const auto mine = sizes();
    for (int i = 0; i < 8; ++i) {
      const auto theirs = r.pod<std::int32_t>();
      if (theirs != mine[static_cast<std::size_t>(i)])
        r.fail(std::string(names[i]) + " " + std::to_string(theirs) + " does not match the learner's " +
               std::to_string(mine[static_cast<std::size_t>(i)]));
    }
    (void)r.str();  // hyperparameters at save time (informational)
    const QLayout& L = backend_->layout();
    const std::size_t P = static_cast<std::size_t>(N_) * L.count;
    auto online = r.vec<float>(P, "parameters");
    auto target = r.vec<float>(P, "target parameters");
    auto m = r.vec<float>(P, "Adam exp_avg");
    auto v = r.vec<float>(P, "Adam exp_avg_sq");
    auto steps = r.vec<std::int64_t>(static_cast<std::size_t>(N_), "Adam steps");
    const auto rng_words = r.pod<std::array<std::uint64_t, 4>>();
    const auto eval_words = r.pod<std::array<std::uint64_t, 4>>();
    const auto eps = r.pod<double>();
    const auto decay_current = r.pod<double>();
    const bool started = r.pod<std::uint8_t>() != 0;
    const bool acted = r.pod<std::uint8_t>() != 0;
    const int step = r.pod<std::int32_t>();
    auto cur_obs = r.vec<float>(cur_obs_.size(), "observations");
    auto last_actions = r.vec<int>(last_actions_.size(), "actions");
    std::vector<std::uint8_t> cur_mask;
    if (masked_) {
      cur_mask = r.vec<std::uint8_t>(cur_mask_.size(), "action masks");
      for (std::uint8_t x : cur_mask)
        if (x > 1) r.fail("stored action mask byte " + std::to_string(x) + " is not 0 or 1");
      if (!valid_mask_rows(cur_mask.data(), static_cast<long>(E_) * N_, A_))
        r.fail("a stored action mask has no available action");
    }
    const auto added = r.pod<std::int64_t>();
    const int size = r.pod<std::int32_t>();
    const int pos = r.pod<std::int32_t>();
    if (!std::isfinite(eps) || eps < 0 || !std::isfinite(decay_current)) r.fail("epsilon state is not finite");
    if (step < 0 || step > T_) r.fail("step " + std::to_string(step) + " out of range");
    if (size < 0 || size > cap_ || pos < 0 || pos >= cap_ || added < size || (size < cap_ && pos != size))
      r.fail("replay buffer position " + std::to_string(pos) + " / size " + std::to_string(size) +
             " inconsistent with capacity " + std::to_string(cap_) + " and " + std::to_string(added) + " added");
    for (std::int64_t s : steps)
      if (s < 0) r.fail("negative Adam step count");
    for (int x : last_actions)
      if (x < 0 || x >= A_) r.fail("stored action " + std::to_string(x) + " out of range");
    const auto n = static_cast<std::size_t>(size);
    std::vector<std::vector<std::int32_t>> acts(static_cast<std::size_t>(N_));
    std::vector<std::vector<float>> rews(static_cast<std::size_t>(N_)), dones(static_cast<std::size_t>(N_));
    for (int a = 0; a < N_; ++a) {
      acts[static_cast<std::size_t>(a)] = r.vec<std::int32_t>(n, "replay actions");
      rews[static_cast<std::size_t>(a)] = r.vec<float>(n, "replay rewards");
      dones[static_cast<std::size_t>(a)] = r.vec<float>(n, "replay dones");
      for (std::int32_t x : acts[static_cast<std::size_t>(a)])
        if (x < 0 || x >= A_) r.fail("replay action " + std::to_string(x) + " out of range");
    }
    const std::size_t obs_bytes = static_cast<std::size_t>(N_) * 2 * (8 + n * D_ * sizeof(float)) +
                                  (masked_ ? static_cast<std::size_t>(N_) * (8 + n * A_) : 0);
    if (r.remaining() != obs_bytes + 8)
      r.fail("replay observations" + std::string(masked_ ? " and masks" : "") + " have " +
             std::to_string(r.remaining() - 8) + " bytes, expected " + std::to_string(obs_bytes));

    if (masked_) {
      // The replay masks, the last spans before the checksum, checked in
      // place before anything is applied: a byte other than 0 / 1 is
      // refused, and so is an all-zero row (a next state without an
      // available action, whose max would be undefined).
      const auto* p = reinterpret_cast<const std::uint8_t*>(buf.data()) + buf.size() - 8 -
                      static_cast<std::size_t>(N_) * (8 + n * A_);
      for (int a = 0; a < N_; ++a) {
        p += 8;
        for (std::size_t t = 0; t < n; ++t, p += A_) {
          int available = 0;
          for (int j = 0; j < A_; ++j) {
            if (p[j] > 1) r.fail("replay next-state mask byte " + std::to_string(p[j]) + " is not 0 or 1");
            available += p[j];
          }
          if (available == 0)
            r.fail("replay transition " + std::to_string(t) + " of agent " + std::to_string(a) +
                   " has a next state without an available action");
        }
      }
    }

    // Everything read and checked: apply.
    backend_->set_params(online.data(), target.data());
    backend_->set_optim(m.data(), v.data(), steps.data());
    rng_.set_words(rng_words);
    eval_rng_.set_words(eval_words);
    eps_ = eps;
    decay_current_ = decay_current;
    started_ = started;
    acted_ = acted;
    step_ = step;
    cur_obs_ = std::move(cur_obs);
    last_actions_ = std::move(last_actions);
    if (masked_) cur_mask_ = std::move(cur_mask);
    added_ = added;
    size_ = size;
    pos_ = pos;
    for (int a = 0; a < N_; ++a) {
      const std::size_t base = static_cast<std::size_t>(a) * cap_;
      const auto ua = static_cast<std::size_t>(a);
      std::copy(acts[ua].begin(), acts[ua].end(), act_buf_.get() + base);
      std::copy(rews[ua].begin(), rews[ua].end(), rew_buf_.get() + base);
      std::copy(dones[ua].begin(), dones[ua].end(), done_buf_.get() + base);
    }
    for (int a = 0; a < N_; ++a) {
      const std::size_t base = static_cast<std::size_t>(a) * cap_ * D_;
      r.span(obs_buf_.get() + base, n * D_, "replay observations");
      r.span(next_buf_.get() + base, n * D_, "replay next observations");
    }
    if (masked_)
      for (int a = 0; a < N_; ++a) {
        std::uint8_t* dst = next_mask_buf_.get() + static_cast<std::size_t>(a) * cap_ * A_;
        r.span(dst, n * A_, "replay next-state masks");
      }
  }

 private:
  const float* obs_of(const float* obs, int e, int a) const { return obs + (static_cast<long>(e) * N_ + a) * D_; }

  std::array<int, 8> sizes() const {
    return {N_, D_, A_, E_, T_, hp_.hidden, backend_->layout().count, cap_};
  }

  std::size_t file_size_estimate() const {
    const std::size_t n = static_cast<std::size_t>(size_) * N_;
    return 4096 + static_cast<std::size_t>(N_) * backend_->layout().count * 16 +
           n * (12 + 2 * D_ * sizeof(float) + (masked_ ? A_ : 0));
  }

  static int uniform_int(LearnerRng& rng, int n) {
    const int k = static_cast<int>(rng.uniform() * n);
    return k < n ? k : n - 1;
  }

  int argmax(const float* q) const {
    int k = 0;
    for (int j = 1; j < A_; ++j)
      if (q[j] > q[k]) k = j;
    return k;
  }

  void anneal() {
    if (hp_.epsilon_anneal_slow) {
      decay_current_ *= decay_factor_;
      eps_ = std::max(0.1 + (hp_.epsilon_decay - decay_current_) / hp_.epsilon_decay, hp_.goal_epsilon);
    } else {
      eps_ *= decay_factor_;
    }
  }

  // `count` transitions of agent `agent`'s buffer into batch rows [row, row + count).
  void sample(int agent, int row, int count) {
    const std::size_t base = static_cast<std::size_t>(agent) * cap_;
    for (int k = 0; k < count; ++k) {
      const std::size_t slot = base + static_cast<std::size_t>(uniform_int(rng_, size_));
      const int r = row + k;
      std::memcpy(b_obs_.data() + static_cast<long>(r) * D_, obs_buf_.get() + slot * D_, sizeof(float) * D_);
      std::memcpy(b_next_.data() + static_cast<long>(r) * D_, next_buf_.get() + slot * D_, sizeof(float) * D_);
      b_act_[static_cast<std::size_t>(r)] = act_buf_[slot];
      b_rew_[static_cast<std::size_t>(r)] = rew_buf_[slot];
      b_done_[static_cast<std::size_t>(r)] = done_buf_[slot];
      if (masked_)
        std::memcpy(b_next_mask_.data() + static_cast<long>(r) * A_, next_mask_buf_.get() + slot * A_,
                    static_cast<std::size_t>(A_));
    }
  }

  // Agent a's Q-values for `n` joint observations `[n][agent][feature]` into eval_q_.
  void eval_q(int a, const float* obs, int n) {
    eval_obs_.resize(static_cast<std::size_t>(n) * D_);
    eval_q_.resize(static_cast<std::size_t>(n) * A_);
    for (int r = 0; r < n; ++r) std::memcpy(eval_obs_.data() + static_cast<long>(r) * D_, obs_of(obs, r, a), sizeof(float) * D_);
    if (n > 0) backend_->q_values(a, eval_obs_.data(), n, eval_q_.data());
  }

  // A learner with action masks needs them, one without refuses them.
  void check_mask_given(const char* what, const std::uint8_t* mask, const char* arg) const {
    if (masked_ && !mask)
      throw std::runtime_error(std::string("learner ") + what + "(): this learner has action masks; " + arg +
                               " must be given");
    if (!masked_ && mask)
      throw std::runtime_error(std::string("learner ") + what + "(): this learner was made without action masks "
                               "(LearnerShape::action_masks), got " + arg);
  }

  [[noreturn]] void throw_discrete(const char* what) const {
    throw std::runtime_error(std::string("learner ") + what + "(): " + algo_name(hp_.algo) +
                             " acts on Discrete actions only (integer actions)");
  }

  Hyperparams hp_;
  LearnerShape shape_;
  LearnerRng rng_, eval_rng_;
  int N_ = 0, E_ = 0, D_ = 0, A_ = 0, T_ = 0, cap_ = 0;
  bool seql_ = false;
  bool masked_ = false;  // action masks
  Targets targets_ = Targets::kSimple;
  std::unique_ptr<QBackend> backend_;
  double eps_ = 1.0, decay_factor_ = 1.0, decay_current_ = 1.0;
  bool started_ = false, acted_ = false;
  int step_ = 0;
  // Replay: [agent][capacity] rows, one shared ring position.
  std::unique_ptr<float[]> obs_buf_, next_buf_, rew_buf_, done_buf_;
  std::unique_ptr<std::int32_t[]> act_buf_;
  std::unique_ptr<std::uint8_t[]> next_mask_buf_;  // [agent][capacity][A] with action masks
  int size_ = 0, pos_ = 0;
  std::int64_t added_ = 0;
  std::vector<float> cur_obs_;     // [env][agent][feature], the observations to act on
  std::vector<int> last_actions_;  // [env][agent], the actions of this step
  std::vector<std::uint8_t> cur_mask_;  // [env][agent][A], cur_obs_'s masks (action masks only)
  std::vector<float> gather_, q_;  // one agent's [env] observations and Q-values
  std::vector<float> b_obs_, b_next_, b_rew_, b_done_;
  std::vector<int> b_act_;
  std::vector<std::uint8_t> b_next_mask_;  // [batch][A] (action masks only)
  std::vector<float> eval_obs_, eval_q_;
};

}  // namespace

QBackend& q_learner_backend(Learner& learner) {
  auto* impl = dynamic_cast<DqnLearner*>(&learner);
  if (!impl) throw std::logic_error("q_learner_backend: not an IQL/SEQL learner");
  return impl->backend();
}

double q_learner_epsilon(const Learner& learner) {
  const auto* impl = dynamic_cast<const DqnLearner*>(&learner);
  if (!impl) throw std::logic_error("q_learner_epsilon: not an IQL/SEQL learner");
  return impl->epsilon();
}

std::unique_ptr<Learner> make_dqn_learner(const Hyperparams& hp, const LearnerShape& shape, std::uint64_t seed) {
  const std::string name = algo_name(hp.algo);
  if (shape.continuous())
    throw std::runtime_error(name + " needs Discrete actions; the environment's actions are a " +
                             std::to_string(shape.action_dim) + "-dimensional Box");
  if (hp.epsilon_steps < 1)
    throw std::runtime_error("hyperparameter epsilon_steps: " + name +
                             " needs the number of act() calls to anneal over (the trainer sets it from the budget), got " +
                             std::to_string(hp.epsilon_steps));
  if (hp.algo == Algo::kSeql && hp.batch_size % shape.num_agents != 0)
    throw std::runtime_error("hyperparameter batch_size: seql samples batch_size / N from each of the " +
                             std::to_string(shape.num_agents) + " agents, so it must be divisible by " +
                             std::to_string(shape.num_agents) + ", got " + std::to_string(hp.batch_size));
  if (parse_targets(hp.targets) == Targets::kOurDouble && shape.num_agents < 2)
    throw std::runtime_error("hyperparameter targets: our-double bootstraps from another agent's network and needs "
                             "at least 2 agents, the environment has " + std::to_string(shape.num_agents));
  // Each replay array must fit in 2^30 floats (4 GiB).
  constexpr double kMaxFloats = 1073741824.0;
  const double floats = static_cast<double>(shape.num_agents) * hp.buffer_capacity * shape.obs_size;
  if (floats > kMaxFloats)
    throw std::runtime_error("hyperparameter buffer_capacity: " + std::to_string(hp.buffer_capacity) +
                             " transitions x " + std::to_string(shape.num_agents) + " agents x " +
                             std::to_string(shape.obs_size) + " features is too large (at most 2^30 floats per array)");
  if (static_cast<double>(hp.hidden) * hp.hidden > 67108864.0 ||
      static_cast<double>(hp.hidden) * (shape.obs_size + shape.num_actions) > 67108864.0)
    throw std::runtime_error("learner shape: Q-networks of hidden size " + std::to_string(hp.hidden) + " on " +
                             std::to_string(shape.obs_size) + " features are too large");
  return std::make_unique<DqnLearner>(hp, shape, seed);
}

}  // namespace seac::agents
