// Discrete adapter of the predator-prey worlds: MPE's discrete action set
// mapped onto the two continuous controls (MPE's u) of a particle, in the
// order of the port (sim/mpe/simple_tag.h; multiagent environment.py
// `_set_action`, one-hot input):
//   0 no-op, 1 +x, 2 -x, 3 +y, 4 -y
// (the viewer uses it to drive control=continuous from the keyboard).
#pragma once

namespace seac::sim::adapter {

constexpr int kParticleActions = 5;

// Writes the (x, y) controls in [-1, 1] of discrete action `a` (0..4).
inline void particle_controls(int a, float* u) {
  u[0] = a == 1 ? 1.0f : a == 2 ? -1.0f : 0.0f;
  u[1] = a == 3 ? 1.0f : a == 4 ? -1.0f : 0.0f;
}

}  // namespace seac::sim::adapter
