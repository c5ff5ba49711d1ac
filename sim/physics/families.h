// Registry entries of the MuJoCo worlds (appended to sim/registry.cpp's
// table):
//   mj-rware-{tiny|small|medium|large}-Nag[-easy|-hard]-v0   physics warehouse
//   mj-predator-prey-v1                                      physics predator-prey
// The warehouse ids take the grid warehouse's parameters for the same size
// (rware-{size}-Nag[-easy|-hard]-v2) plus the physics ones; custom layouts
// through the `layout` override.
#pragma once

#include <vector>

#include "sim/registry.h"

namespace seac::sim {

std::vector<EnvFamily> physics_env_families();

}  // namespace seac::sim
