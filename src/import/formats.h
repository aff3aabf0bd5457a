// Which reader a file goes to, by its extension: the one table that input_format()
// (import.h) and load_molecule() (molecule.h) both read, so the command line and the
// molecule importer cannot disagree on a name.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace cylcast {

enum class InputFormat { scene, pdb, mmcif, swc, csv, hdf5, tck, trk };

struct Extension {
    std::string_view spelling;  // lower case, with its dot; empty: a name without one
    InputFormat format;
    bool gzip;  // also read when followed by .gz
};

inline constexpr std::array<Extension, 12> kExtensions{{{".json", InputFormat::scene, false},
                                                       {"", InputFormat::scene, false},
                                                       {".pdb", InputFormat::pdb, true},
                                                       {".ent", InputFormat::pdb, true},
                                                       {".cif", InputFormat::mmcif, true},
                                                       {".mmcif", InputFormat::mmcif, true},
                                                       {".swc", InputFormat::swc, false},
                                                       {".csv", InputFormat::csv, false},
                                                       {".h5", InputFormat::hdf5, false},
                                                       {".hdf5", InputFormat::hdf5, false},
                                                       {".tck", InputFormat::tck, false},
                                                       {".trk", InputFormat::trk, false}}};

struct NamedFormat {
    InputFormat format;
    bool gzipped;
};

// The format the file's name gives, in any case, or nothing when the table has no
// entry for its extension (or that extension with .gz). A name's extension is what
// std::filesystem::path::extension() says: ".pdb" alone is a name without one.
std::optional<NamedFormat> format_of(const std::filesystem::path &path);

// The lower-case extension of the name, its last one: ".gz" for "a.pdb.gz".
std::string lower_extension(const std::filesystem::path &path);

// The extensions of the molecules, as a message lists them: ".pdb, .ent, .cif or .mmcif".
std::string molecule_extensions();

// Every extension, as input_format()'s message lists them.
std::string known_extensions();

}  // namespace cylcast
