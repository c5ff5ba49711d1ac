// The SMAClite family of env ids for the registry.
#pragma once

#include <vector>

#include "sim/registry.h"

namespace seac::sim {

std::vector<EnvFamily> smaclite_env_families();

}  // namespace seac::sim
