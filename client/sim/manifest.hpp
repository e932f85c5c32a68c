// manifest.json of a generated dataset: every parameter that shaped it, so a dataset can be
// reproduced and described without the code that made it. Deterministic (sorted keys,
// shortest round-trip numbers, no wall-clock values).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "sim/dataset_generator.hpp"
#include "sim/movers.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {

// `movers` are the ones the dataset was generated with (make_movers; empty without movers):
// realism.truth.movers lists them, and names movers.csv and mover_tracks.csv only when
// there are some, as the generator writes those files only then.
nlohmann::json make_manifest(const SimPreset& preset, const GeneratorOptions& options,
                             const Trajectory& trajectory, const GeneratorSummary& summary,
                             const std::vector<Mover>& movers);

// Writes `text` to `path`; throws core::InputError when it cannot.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace rmgs::sim
