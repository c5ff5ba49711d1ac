// Test and benchmark access to a learner's networks (internal to
// seac::agents; the training loop uses only agents/learner.h).
#pragma once

#include "agents/learner.h"
#include "agents/net.h"
#include "agents/q_net.h"

namespace seac::agents {

// The backend of a learner made by Learner::create; throws std::logic_error
// for any other Learner.
NetBackend& learner_backend(Learner& learner);
// The same for an IQL / SEQL learner's Q backend.
QBackend& q_learner_backend(Learner& learner);
// An IQL / SEQL learner's current exploration epsilon.
double q_learner_epsilon(const Learner& learner);

// IQL / SEQL (agents/dqn_learner.cpp); Learner::create calls it after the
// shape checks both kinds share.
std::unique_ptr<Learner> make_dqn_learner(const Hyperparams& hp, const LearnerShape& shape, std::uint64_t seed);

}  // namespace seac::agents
