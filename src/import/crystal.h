// Crystals: small-molecule CIF files (coreCIF, as the Crystallography Open Database
// writes them: a cell, symmetry operations, atom sites in fractional coordinates),
// drawn as Avogadro, VESTA and Jmol draw them: the unit cell's atoms, a site's
// symmetry images merged where they meet on a special position, bonds by the
// molecules' rule also across the cell's faces, and the cell's edges. A .cif is one
// by its content, not its name. docs/molecules.md#crystals states every rule.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "import/molecule.h"

namespace gemmi::cif {
struct Document;
}

namespace cylcast {

// The cell's edges: lines a quarter of --bond-radius, dark grey, so that they frame
// the atoms without hiding them.
inline constexpr float kCellEdgeScale = 0.25f;
// As many symmetry operations as the largest space group has (F m -3 m: 192).
inline constexpr std::size_t kMaxSymmetryOperations = 192;
// A cell's length, at most (Angstrom): 100 cells of it stay within the coordinates' 1e9.
inline constexpr double kMaxCellLength = 1e5;
// The atoms of the cells drawn and their images near the cells' faces, at most: about
// as many as a scene's cylinders draw as balls and bonds (some 150 bytes each while read).
inline constexpr std::size_t kMaxCrystalAtoms = std::size_t(1) << 21;

// Whether the document is a crystal: atom sites in fractional coordinates
// (_atom_site_fract_x) and no mmCIF atoms (_atom_site.).
bool is_crystal(gemmi::cif::Document &doc);

// The crystal of the first block with _atom_site_fract_x, as the options say (an
// unset style is ball-and-stick). `text` is the document's, for the lines messages name.
Scene parse_crystal(gemmi::cif::Document &doc, std::string_view text, const std::string &source,
                    const MoleculeOptions &options, MoleculeStats &stats);

}  // namespace cylcast
