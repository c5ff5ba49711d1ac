// Files of a run directory and its checkpoints.
//
//   RUN/config.json                   resolved TrainConfig
//   RUN/metrics.csv                   one row per log/eval event (see metrics.h)
//   RUN/tb/events.out.tfevents.*      TensorBoard scalars, same names as metrics.csv
//   RUN/checkpoints/step-<T>/         learner.bin (models, optimisers, generator)
//                                     trainer.json (config, step counts, VectorEnv
//                                     state and generators, metric accumulators)
//                                     manifest.json (size and CRC-32C of both,
//                                     written last: a checkpoint without it, or
//                                     whose files differ from it, is refused)
//   RUN/checkpoints/latest.json       {"dir": "step-<T>", ...}: last checkpoint
//   RUN/checkpoints/best.json         {"dir": ..., "eval_return": x}: best evaluation
//
// Every file is written to a temporary name, flushed to disk (fsync) and
// renamed into place; a checkpoint directory is complete, manifest included,
// before it is renamed to its name, and that before the pointer file names it.
// So a run killed at any moment (SIGKILL, power loss after the fsync, a full
// disk) keeps its previous checkpoint.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace seac::train {

// Writes `contents` to `path` via `path.tmp`, fsync and rename (then fsyncs
// the directory). Throws std::runtime_error naming the file and the system's
// reason (e.g. "No space left on device"); `path` is then unchanged and the
// temporary file removed.
void write_file_atomic(const std::string& path, const std::string& contents);
// fsync of a directory (after renames in it). Throws std::runtime_error.
void sync_dir(const std::string& dir);

// Checkpoint integrity: `dir`/manifest.json lists each file's size and
// CRC-32C. `verify_manifest` throws std::runtime_error naming the first file
// that is missing, truncated, longer, or whose checksum differs, and when the
// manifest does not list every name in `required`.
struct ManifestEntry {
  std::string name;           // file name inside the directory
  std::string_view contents;  // its bytes (as written; not copied: a learner file can be a gigabyte)
};
std::string manifest_json(const std::vector<ManifestEntry>& files);
void verify_manifest(const std::string& dir, const std::vector<std::string>& required);
std::string read_text_file(const std::string& path);
// Parses a JSON file; throws std::runtime_error naming the file.
nlohmann::json read_json_file(const std::string& path);

// True if `dir` exists and holds anything.
bool dir_nonempty(const std::string& dir);

// The checkpoint a path names: a run directory (its latest checkpoint, or its
// best with `best`) or a checkpoint directory itself. Throws
// std::runtime_error when there is none.
std::string resolve_checkpoint(const std::string& path, bool best = false);

}  // namespace seac::train
