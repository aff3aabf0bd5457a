// Tables of cylinders as CSV (RFC 4180: a header row, then a row a cylinder).
// Every rule, the columns and their defaults are in docs/importers.md; the errors in
// docs/bad-input.md.
#pragma once

#include <filesystem>
#include <string>
#include <vector>
#include <string_view>

#include "scene/scene.h"

namespace cylcast {

// Fills only scene.cylinders, one a data row in file order. Columns, in any order,
// named case-insensitively: x0 y0 z0 x1 y1 z1 (required), radius or radius0 and
// radius1 together (a cone), r g b (together or not at all; default 0.8 grey), caps
// (0/1/true/false, or flat/round/none; default 1: flat). A column with an
// empty name (pandas' index) is ignored; any other unknown name is an error. `source`
// names the input in messages: "<source>: row <R> (line <L>), column <C>: <what is
// wrong>, got <value>", or "<source>: header (line <L>): ..." for the header. A file of
// no data rows says so in `warnings`, where given: "<source>: a header and no rows to draw".
// Throws InputError.
Scene parse_csv(std::string_view text, const std::string &source, std::vector<std::string> *warnings = nullptr);

// Reads the file (at most 4 GiB, util/read_file.h), then parse_csv with its path.
Scene load_csv(const std::filesystem::path &path, std::vector<std::string> *warnings = nullptr);

}  // namespace cylcast
