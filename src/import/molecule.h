// Molecules as licorice, stick or ball-and-stick models: PDB and mmCIF files (gzipped
// or not), read with gemmi, become a Scene whose cylinders are the bonds, each drawn as
// two halves in the colours of its two atoms, a C-alpha trace for chains of C-alpha
// atoms alone, and balls at the atoms. docs/molecules.md states every rule.
#pragma once

#include <cstddef>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scene/scene.h"

namespace cylcast {

// --style: licorice, half-bonds with round ends, so that each atom is a smooth joint;
// sticks, today's flat-capped half-bonds; ball-and-stick, a ball at every atom and thinner sticks.
enum class MoleculeStyle { licorice, sticks, ball_and_stick };

// Ball-and-stick: balls of a quarter of the van der Waals radius (gemmi's table, carbon
// 1.7 A: 0.425 A), PyMOL's usual sphere_scale for it, and sticks of 2/3 the bond radius.
inline constexpr float kBallScale = 0.25f;
inline constexpr float kThinStickScale = 2.0f / 3.0f;
// C-alpha atoms of a chain, consecutive in it and both without bonds, are joined up to
// this far apart (Angstrom): 3.8 A along a chain, none across a chain break.
inline constexpr double kTraceReach = 4.2;

struct MoleculeOptions {
    float bond_radius = 0.15f;  // --bond-radius, in the file's units (Angstrom)
    int model = 1;              // --model: 1-based, in file order
    bool hydrogens = true;      // false: --no-hydrogens (H and D atoms left out)
    bool waters = true;         // false: --no-waters (HOH, DOD, WAT, H2O residues left out)
    // --style; unset: licorice for a molecule, ball-and-stick for a crystal (crystal.h)
    std::optional<MoleculeStyle> style;
    std::array<int, 3> cells{1, 1, 1};  // --cells A,B,C: a crystal's cell repeated, each 1..kMaxCells
};

// --cells: at most this many repeats along each axis of a crystal's cell.
inline constexpr int kMaxCells = 100;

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

// The sets of atoms joined by bonds, each known by its lowest atom: licorice draws a
// set as one object, so that an outline sees one surface.
class BondedSets {
public:
    explicit BondedSets(std::size_t atoms);
    std::uint32_t root(std::uint32_t a);
    void join(std::uint32_t a, std::uint32_t b);
    // The object of a half-bond at atom `a`: with `licorice`, its set's, numbered from
    // `objects` when first asked for; else one of its own (`objects` counts on).
    std::uint32_t object(std::uint32_t a, bool licorice, std::uint32_t &objects);

private:
    std::vector<std::uint32_t> parent_;
    std::vector<std::uint32_t> object_;  // of each set's root; kOwnObject until asked for
};

// The radius of a bond's stick in the options' style (set).
float stick_radius(const MoleculeOptions &options);

// What an import found, for tests, benchmarks and a caller's summary line.
struct MoleculeStats {
    std::size_t models = 0;          // in the file
    std::size_t atoms = 0;           // of the chosen model, after the altloc, hydrogen and water rules
    std::size_t explicit_bonds = 0;  // CONECT or struct_conn bonds between those atoms, each pair once
    std::size_t bonds = 0;           // drawn (two cylinders each): explicit and inferred, each pair once
    std::size_t trace = 0;           // C-alpha trace links drawn (a cylinder each)
    std::size_t spheres = 0;         // atoms drawn as balls
    std::vector<std::string> warnings;  // each naming the file: "x.cif: 84 atoms and no bonds: drawn as spheres"
    // A crystal's (crystal.h); `atoms` are then those of the cells drawn, and `bonds`
    // count those that cross the cells' faces, drawn as the half inside, too.
    std::size_t sites = 0;       // atom sites the file lists (after the hydrogen rule)
    std::size_t symmetry_operations = 0;  // the identity included
    std::size_t merged = 0;      // a site's images on a special position, merged with another of them
    std::size_t cell_atoms = 0;  // in one unit cell: sites x operations - merged
    std::size_t cell_edges = 0;  // drawn, each a cylinder
};

// Reads the file by its extension: .pdb, .ent (PDB) or .cif, .mmcif (mmCIF, or a crystal
// as coreCIF when its content says so: crystal.h), any of them optionally followed by
// .gz; case does not matter. Only scene.cylinders is filled: the
// caller sets the camera, lights and image. Atoms and no bonds give balls and a
// warning; no atoms, no cylinders and a warning.
Scene load_molecule(const std::filesystem::path &path, const MoleculeOptions &options,
                    MoleculeStats *stats = nullptr);

// The same from text already in memory (decompressed), `source` naming it in messages.
Scene parse_molecule(std::string_view text, const std::string &source, bool mmcif, const MoleculeOptions &options,
                     MoleculeStats *stats = nullptr);

// The gzip data (one or more members) decompressed; InputError naming `source` when it
// is not gzip, is corrupt or truncated, or would decompress to more than `limit` bytes.
std::string gunzip(std::string_view data, const std::string &source, std::size_t limit = kMaxMoleculeBytes);

}  // namespace cylcast
