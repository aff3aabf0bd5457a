// SWC morphologies (the INCF specification; NeuroMorpho.Org's files) as cylinders.
// Every rule, the palette and the soma forms are in docs/importers.md; the errors in
// docs/bad-input.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>
#include <string_view>

#include <glm/vec3.hpp>

#include "scene/scene.h"

namespace cylcast {

// The linear-RGB colour of a sample of SWC type `type`: 1 soma, 2 axon, 3 basal
// dendrite, 4 apical dendrite; 0 (undefined), 5 and above (custom, unspecified
// neurite, glia) share one grey.
glm::vec3 swc_type_color(std::int64_t type);

// The most samples (lines that are not blank or comments) a file may hold: each
// gives at most one cylinder, so the scene never passes kMaxCylinders.
inline constexpr unsigned kMaxSwcSamples = kMaxCylinders;

// Fills only scene.cylinders, in the file order of the samples: for each sample with
// a parent, a cone from the parent's point and radius to its own, both ends round, in
// its type's colour; a one-point or a three-point (NeuroMorpho) soma, a ball of its
// radius. Each tree is one object, numbered from 0 as first drawn. `source` names the
// input in messages: "<source>: line <L>: <field> <what is wrong>, got <value>".
// A file that draws nothing says so in `warnings`, where given: "<source>: no samples to
// draw", or "<source>: 3 samples and nothing to draw between them (...)".
// Throws InputError.
Scene parse_swc(std::string_view text, const std::string &source, std::vector<std::string> *warnings = nullptr);

// Reads the file (at most 4 GiB, util/read_file.h), then parse_swc with its path.
Scene load_swc(const std::filesystem::path &path, std::vector<std::string> *warnings = nullptr);

}  // namespace cylcast
