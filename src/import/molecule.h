// Molecules as stick models: PDB and mmCIF files (gzipped or not), read with gemmi,
// become a Scene whose cylinders are the bonds, each drawn as two half-cylinders in
// the colours of its two atoms. docs/molecules.md states every rule.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scene/scene.h"

namespace cylcast {

struct MoleculeOptions {
    float bond_radius = 0.15f;  // --bond-radius, in the file's units (Angstrom)
    int model = 1;              // --model: 1-based, in file order
    bool hydrogens = true;      // false: --no-hydrogens (H and D atoms left out)
    bool waters = true;         // false: --no-waters (HOH, DOD, WAT, H2O residues left out)
};

// The most a molecule file may hold, compressed or not, and the most a .gz may
// decompress to: 2 GiB, some 26 million ATOM records.
inline constexpr std::size_t kMaxMoleculeBytes = std::size_t(2) << 30;

// Bond inference, for many atoms fast: atoms bond when 0.4 <= d <= r_a + r_b + 0.45
// (Angstrom, in double), never when both have an alternate location and they differ.
inline constexpr double kMinBondLength = 0.4;
inline constexpr double kBondTolerance = 0.45;

struct BondAtom {
    double x, y, z;
    float covalent_radius;  // > 0
    char altloc;            // '\0' when none
};

// The bonded pairs (i < j, indices into `atoms`), sorted, each once. Throws InputError
// naming `source` when there would be more than `max_bonds`, or when atoms are so
// crowded that finding them would take more than 1024 distance checks per atom (plus
// 2^26): neither happens for a real structure.
std::vector<std::pair<std::uint32_t, std::uint32_t>> infer_bonds(const std::vector<BondAtom> &atoms,
                                                                 const std::string &source,
                                                                 std::size_t max_bonds);

// What an import found, for tests, benchmarks and a caller's summary line.
struct MoleculeStats {
    std::size_t models = 0;          // in the file
    std::size_t atoms = 0;           // of the chosen model, after the altloc, hydrogen and water rules
    std::size_t explicit_bonds = 0;  // CONECT or struct_conn bonds between those atoms, each pair once
    std::size_t bonds = 0;           // drawn (two cylinders each): explicit and inferred, each pair once
};

// Reads the file by its extension: .pdb, .ent (PDB) or .cif, .mmcif (mmCIF), any of them
// optionally followed by .gz; case does not matter. Only scene.cylinders is filled: the
// caller sets the camera, lights and image. No atoms, or no bonds, give no cylinders.
Scene load_molecule(const std::filesystem::path &path, const MoleculeOptions &options,
                    MoleculeStats *stats = nullptr);

// The same from text already in memory (decompressed), `source` naming it in messages.
Scene parse_molecule(std::string_view text, const std::string &source, bool mmcif, const MoleculeOptions &options,
                     MoleculeStats *stats = nullptr);

// The gzip data (one or more members) decompressed; InputError naming `source` when it
// is not gzip, is corrupt or truncated, or would decompress to more than `limit` bytes.
std::string gunzip(std::string_view data, const std::string &source, std::size_t limit = kMaxMoleculeBytes);

}  // namespace cylcast
