// MuJoCo plumbing shared by the physics worlds: owning pointers for mjModel /
// mjData, loading MJCF from files or generated strings with MuJoCo's error
// message turned into seac::sim::Error, and the template
// substitution used to generate scenes.
#pragma once

#include <map>
#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include "sim/env.h"
#include "sim/model_files.h"

namespace seac::sim::physics {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Replaces every "{{key}}" in `text` by `values[key]`; a placeholder without a
// value throws Error naming it and `what` (the template's name).
std::string fill_template(const std::string& text, const std::map<std::string, std::string>& values,
                          const std::string& what);

// Compiles MJCF text held in memory (through MuJoCo's virtual file system).
// Throws Error "<what>: MuJoCo: <message>" if MuJoCo rejects it.
ModelPtr load_model_from_string(const std::string& xml, const std::string& what);
// Compiles an MJCF file from disk. Throws Error with MuJoCo's message.
ModelPtr load_model_from_file(const std::string& path);

// A private copy of `m` (each environment toggles welds and contact classes
// in its own model).
ModelPtr copy_model(const mjModel* m);
DataPtr make_data(const mjModel* m);

// Id of a named object; throws Error if the model lacks it.
int require_id(const mjModel* m, mjtObj type, const std::string& name);

// Sum of MuJoCo's warning counters in `d` (0 = no warning since the last
// reset), and a readable list of the raised ones.
int warning_count(const mjData* d);
std::string warning_text(const mjData* d);

// Formats a double for MJCF attributes (round trip exact, no locale).
std::string num(double v);

}  // namespace seac::sim::physics
