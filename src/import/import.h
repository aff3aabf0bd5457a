// Every input cylcast reads, chosen by the file's extension: the scene format itself
// (JSON), molecules (PDB, mmCIF), neurons (SWC) and tables of cylinders (CSV). An
// imported file gives only geometry; what else a render needs comes from
// import_defaults() or a --scene-defaults file, and its camera from framing.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "import/formats.h"
#include "import/molecule.h"
#include "import/streamlines.h"
#include "scene/scene.h"
#include "scene/scene_file.h"

namespace cylcast {

// By extension, in any case, as formats.h's table says: .json (and a name without one)
// is a scene file; .pdb, .ent, .cif and .mmcif, each also with .gz, are molecules; .swc
// neurons; .csv and .h5 or .hdf5 (HDF5) tables; .tck and .trk tractograms. InputError for any other extension, listing these.
InputFormat input_format(const std::filesystem::path &path);

// What an imported file is rendered with unless told otherwise: documented in
// docs/importers.md. No camera: it is framed.
// Ambient occlusion rays a colour sample for an imported file: with its 4 samples a
// pixel, 32 rays a pixel.
inline constexpr int kImportOcclusionSamples = 8;
Scene import_defaults();

struct InputOptions {
    MoleculeOptions molecule;
    StreamlineOptions streamlines;  // for .tck and .trk
    std::string scene_defaults;  // --scene-defaults FILE.json; only for imported files
    ParseOptions parse;          // for scene files
    Share share;                 // only these cylinders, each with its index (scene.h)
    // Where set, given the lines an imported file's reader warns of, each naming the file.
    std::vector<std::string> *warnings = nullptr;
    std::optional<InputFormat> format;  // in place of the one the name gives (standard input's)
};

// --format NAME, the format of standard input ("-"), which has no name to tell it by:
// json (the default, as a name without an extension), csv or swc. An InputError for
// another name, or for a name given with a path other than "-".
std::optional<InputFormat> standard_input_format(const std::filesystem::path &path, const std::string &name);

// Any input as a Scene: a scene file as it stands; an imported file's cylinders
// with import_defaults(), whose keys the --scene-defaults file replaces. With a share
// of several, only its cylinders, and their indices: a scene file streamed
// (load_scene_share), an HDF5 table read by hyperslab, any other file read whole and cut.
Scene load_input(const std::filesystem::path &path, const InputOptions &options);

}  // namespace cylcast
