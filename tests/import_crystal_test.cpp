#include "import/crystal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "import/molecule.h"
#include "util/error.h"

namespace cylcast {
namespace {

namespace fs = std::filesystem;

const fs::path kData = fs::path(CYLCAST_SOURCE_DIR) / "tests" / "data";
const fs::path kCrystals = "/usr/share/avogadro2/crystals";

std::string read(const fs::path &path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream out;
    out << in.rdbuf();
    return out.str();
}

std::string error_of(const std::function<void()> &f) {
    try {
        f();
    } catch (const InputError &error) {
        return error.what();
    }
    return "(no error)";
}

Scene crystal(const std::string &text, const MoleculeOptions &options = {}, MoleculeStats *stats = nullptr) {
    return parse_molecule(text, "test.cif", true, options, stats);
}

// A cubic P 1 cell, a = 3 A, with the given sites: "C1 C 0.05 0.5 0.5\n...".
std::string cubic(const std::string &sites, const std::string &symmetry = "") {
    return "data_cubic\n_cell_length_a 3\n_cell_length_b 3\n_cell_length_c 3\n_cell_angle_alpha 90\n"
           "_cell_angle_beta 90\n_cell_angle_gamma 90\n" +
           symmetry +
           "loop_\n_atom_site_label\n_atom_site_type_symbol\n_atom_site_fract_x\n_atom_site_fract_y\n"
           "_atom_site_fract_z\n" +
           sites;
}

std::size_t count_radius(const Scene &scene, float radius) {
    return std::count_if(scene.cylinders.begin(), scene.cylinders.end(),
                         [&](const CylinderDesc &c) { return c.radius == radius; });
}

// The test file's counts, worked out by hand in its header.
TEST(Crystal, SymmetryImagesAreMergedOnSpecialPositions) {
    MoleculeStats stats;
    const Scene scene = load_molecule(kData / "monoclinic.cif", {}, &stats);
    EXPECT_EQ(stats.sites, 4u);
    EXPECT_EQ(stats.symmetry_operations, 4u);
    EXPECT_EQ(stats.merged, 8u);
    EXPECT_EQ(stats.cell_atoms, 8u);
    // Drawn: Si1 at the 8 corners, O2 on the faces y = 0 and y = 1, O1 4 times, C1 twice.
    EXPECT_EQ(stats.atoms, 8u + 2u + 4u + 2u);
    EXPECT_EQ(stats.cell_edges, 12u);
    EXPECT_TRUE(stats.warnings.empty());
    // Ball-and-stick, a crystal's default: a ball at each atom drawn.
    EXPECT_EQ(stats.spheres, stats.atoms);
    const float edge = MoleculeOptions{}.bond_radius * kCellEdgeScale;
    EXPECT_EQ(count_radius(scene, edge), 12u);
    std::size_t balls = 0;
    for (const CylinderDesc &c : scene.cylinders) balls += c.base == c.top;
    EXPECT_EQ(balls, stats.atoms);
    EXPECT_GT(stats.bonds, 0u);
}

// The cell's edges: 4 along each axis of one cell; repeated, the lattice's lines, each once.
TEST(Crystal, CellEdgesAreTheLatticeLinesOfTheCellsDrawn) {
    MoleculeOptions options;
    options.cells = {2, 1, 3};
    MoleculeStats stats;
    const Scene scene = load_molecule(kData / "monoclinic.cif", options, &stats);
    // Along a: (1 + 1) x (3 + 1) lines; along b: (2 + 1) x (3 + 1); along c: (2 + 1) x (1 + 1).
    EXPECT_EQ(stats.cell_edges, 8u + 12u + 6u);
    EXPECT_EQ(count_radius(scene, options.bond_radius * kCellEdgeScale), stats.cell_edges);
    EXPECT_EQ(stats.cell_atoms, 8u);
    // 6 cells of 8, and the atoms on the far faces: Si1 at the 3 x 2 x 4 lattice points,
    // O2 on the 2 x 2 x 3 faces y = 0, 1.
    EXPECT_EQ(stats.atoms, 6u * (4u + 2u) + 3u * 2u * 4u + 2u * 2u * 3u);
}

using Segment = std::tuple<long, long, long, long, long, long>;

Segment key(glm::vec3 a, glm::vec3 b) {
    auto q = [](float v) { return std::lround(double(v) * 1000); };
    return {q(a.x), q(a.y), q(a.z), q(b.x), q(b.y), q(b.z)};
}

// Two carbon atoms 1.5 A apart along a, and the second 1.5 A from the first's image in
// the next cell: that bond crosses the face, drawn as the half inside each cell, so that
// two cells side by side draw the halves of one cell and of it moved by a.
TEST(Crystal, BondsAcrossTheFacesJoinUpWhenTheCellIsRepeated) {
    const std::string text = cubic("C1 C 0.05 0.5 0.5\nC2 C 0.55 0.5 0.5\n");
    MoleculeOptions one{.style = MoleculeStyle::sticks};
    MoleculeStats stats;
    const Scene single = crystal(text, one, &stats);
    EXPECT_EQ(stats.atoms, 2u);
    EXPECT_EQ(stats.bonds, 3u);  // C1-C2 whole, and C2 to C1's image, C1 to C2's, each a half
    EXPECT_EQ(single.cylinders.size(), 4u + 12u);
    MoleculeOptions two = one;
    two.cells = {2, 1, 1};
    const Scene pair = crystal(text, two, &stats);
    EXPECT_EQ(stats.atoms, 4u);
    std::multiset<Segment> expected, drawn;
    for (const CylinderDesc &c : single.cylinders) {
        if (c.radius != one.bond_radius) continue;
        expected.insert(key(c.base, c.top));
        expected.insert(key(c.base + glm::vec3(3, 0, 0), c.top + glm::vec3(3, 0, 0)));
    }
    for (const CylinderDesc &c : pair.cylinders)
        if (c.radius == one.bond_radius) drawn.insert(key(c.base, c.top));
    EXPECT_EQ(drawn, expected);
    EXPECT_EQ(drawn.size(), 8u);
}

// No symmetry at all: the sites as listed, and a warning; a Hall symbol or a space
// group's name where the file lists no operations.
TEST(Crystal, SymmetryComesFromTheListTheHallSymbolOrTheName) {
    const std::string site = "C1 C 0.1 0.2 0.3\n";
    MoleculeStats stats;
    crystal(cubic(site), {}, &stats);
    EXPECT_EQ(stats.symmetry_operations, 1u);
    ASSERT_EQ(stats.warnings.size(), 2u);
    EXPECT_EQ(stats.warnings[0], "test.cif: no symmetry operations and no space group gemmi knows: the atom sites "
                                 "are drawn as listed (P 1)");
    EXPECT_EQ(stats.warnings[1], "test.cif: 1 atom and no bonds: drawn as spheres");
    crystal(cubic(site, "_symmetry_space_group_name_Hall '-P 1'\n"), {}, &stats);
    EXPECT_EQ(stats.symmetry_operations, 2u);
    EXPECT_EQ(stats.cell_atoms, 2u);
    // F m -3 m's 192 images of the origin are the 4 points of its face-centred lattice.
    crystal(cubic("Cu1 Cu 0 0 0\n", "_symmetry_space_group_name_H-M 'F m -3 m'\n"), {}, &stats);
    EXPECT_EQ(stats.symmetry_operations, 192u);
    EXPECT_EQ(stats.cell_atoms, 4u);
    EXPECT_EQ(stats.merged, 188u);
    EXPECT_TRUE(stats.warnings.empty());
    crystal(cubic(site, "_space_group_symop_operation_xyz 'x,y,z'\n_symmetry_space_group_name_H-M 'P -1'\n"), {},
            &stats);
    EXPECT_EQ(stats.symmetry_operations, 1u);  // the list wins
}

TEST(Crystal, TheStyleGivenWinsAndHydrogensCanBeLeftOut) {
    const std::string text = cubic("C1 C 0.05 0.5 0.5\nC2 C 0.55 0.5 0.5\nH1 H 0.05 0.85 0.5\n");
    MoleculeStats stats;
    crystal(text, {.style = MoleculeStyle::licorice}, &stats);
    EXPECT_EQ(stats.spheres, 0u);
    EXPECT_EQ(stats.atoms, 3u);
    crystal(text, {.hydrogens = false}, &stats);
    EXPECT_EQ(stats.atoms, 2u);
    EXPECT_EQ(stats.spheres, 2u);
    // Nothing left but the cell: its edges, and a warning.
    const Scene empty = crystal(cubic("H1 H 0.1 0.1 0.1\n", "_symmetry_space_group_name_H-M 'P 1'\n"),
                                {.hydrogens = false}, &stats);
    EXPECT_EQ(stats.atoms, 0u);
    EXPECT_EQ(empty.cylinders.size(), 12u);
    EXPECT_EQ(stats.warnings, std::vector<std::string>{"test.cif: no atoms to draw: the cell's edges alone"});
}

TEST(Crystal, ContentNotTheNameMakesACrystal) {
    MoleculeStats stats;
    parse_molecule(read(kData / "monoclinic.cif"), "crystal.mmcif", true, {}, &stats);
    EXPECT_EQ(stats.cell_atoms, 8u);
    parse_molecule(read(kData / "ethanol.cif"), "ethanol.cif", true, {}, &stats);
    EXPECT_EQ(stats.cell_edges, 0u);
    EXPECT_EQ(stats.atoms, 9u);
}

TEST(Crystal, BadInputsNameTheLine) {
    EXPECT_EQ(error_of([] { crystal(cubic("C1 C 0.1 0.2 0.3\n", "loop_\n_symmetry_equiv_pos_as_xyz\nx,y,z\nx,y\n")); }),
              "test.cif: line 11: symmetry operation 'x,y' (_symmetry_equiv_pos_as_xyz): expected exactly two commas "
              "in triplet");
    EXPECT_EQ(error_of([] { crystal(cubic("? ? ? ? ?\n")); }),
              "test.cif: line 14: atom site '?': _atom_site_fract_x must be a number, got '?'");
    EXPECT_EQ(error_of([] { crystal(cubic("C1 C 0.1 0.2 0.3\nC2 C 0.1 x 0.3\n")); }),
              "test.cif: line 15: atom site 'C2': _atom_site_fract_y must be a number, got 'x'");
    std::string flat = cubic("C1 C 0.1 0.2 0.3\n");
    flat.replace(flat.find("_cell_length_b 3"), 16, "_cell_length_b 0");
    EXPECT_EQ(error_of([&] { crystal(flat); }),
              "test.cif: line 3: _cell_length_b must be a length in Angstrom, above 0 and at most 1e5, got 0");
    std::string skew = cubic("C1 C 0.1 0.2 0.3\n");
    for (const char *angle : {"alpha 90", "beta 90", "gamma 90"})
        skew.replace(skew.find(angle), std::strlen(angle), std::string(angle, std::strlen(angle) - 2) + "150");
    EXPECT_EQ(error_of([&] { crystal(skew); }),
              "test.cif: line 5: the cell's angles 150, 150, 150 make no cell (its volume is not above 0)");
    EXPECT_EQ(error_of([] {
                  crystal("data_x\nloop_\n_atom_site_label\n_atom_site_fract_x\n_atom_site_fract_y\n"
                          "_atom_site_fract_z\nC1 0 0 0\n");
              }),
              "test.cif: line 2: atom sites in fractional coordinates need a cell: _cell_length_a, _b, _c and "
              "_cell_angle_alpha, _beta, _gamma, numbers");
    EXPECT_EQ(error_of([] { crystal(cubic("C1 C 0.1 0.2 0.3\n", "_symmetry_space_group_name_Hall 'Q 9'\n")); }).rfind(
                  "test.cif: line 8: Hall symbol 'Q 9' (_symmetry_space_group_name_Hall): ", 0),
              0u);
}

TEST(Crystal, CellsAreChecked) {
    MoleculeOptions options;
    options.cells = {0, 1, 1};
    EXPECT_EQ(error_of([&] { load_molecule(kData / "monoclinic.cif", options); }),
              "--cells must be A,B,C, three whole numbers from 1 to 100, got 0,1,1");
    options.cells = {1, 101, 1};
    EXPECT_EQ(error_of([&] { load_molecule(kData / "monoclinic.cif", options); }),
              "--cells must be A,B,C, three whole numbers from 1 to 100, got 1,101,1");
    options.cells = {2, 1, 1};
    EXPECT_EQ(error_of([&] { load_molecule(kData / "ethanol.pdb", options); }),
              "--cells repeats a crystal's unit cell; " + (kData / "ethanol.pdb").string() +
                  " is a molecule, not a crystal (coreCIF, with _atom_site_fract_x)");
    // A cell denser than any crystal, or far too thin for its atoms' bonds, is refused,
    // not looked through.
    std::string tiny = cubic("C1 C 0.1 0.2 0.3\n");
    for (const char *axis : {"a 3", "b 3", "c 3"}) tiny.replace(tiny.find(std::string("_cell_length_") + axis), 16,
                                                                std::string("_cell_length_") + axis[0] + " 0.5");
    EXPECT_EQ(error_of([&] { crystal(tiny); }),
              "test.cif: 1 atom in a unit cell of 0.125 cubic Angstrom, more than 1 a cubic Angstrom, denser than any "
              "crystal: are the cell and the sites right?");
    std::string thin = cubic("C1 C 0.1 0.2 0.3\n");
    thin.replace(thin.find("_cell_length_a 3"), 16, "_cell_length_a 1e4");
    thin.replace(thin.find("_cell_length_b 3"), 16, "_cell_length_b 1e4");
    thin.replace(thin.find("_cell_length_c 3"), 16, "_cell_length_c 1e-7");
    EXPECT_EQ(error_of([&] { crystal(thin); }),
              "test.cif: the cell is too small for its atoms: finding the bonds across its faces would look at more "
              "than 2^26 of their images");
}

// Every crystal of Debian's libavogadro-data (COD files): a scene with bonds and the
// cell's edges, or an error that names the line.
TEST(Crystal, EveryAvogadroCrystalLoadsOrNamesTheLine) {
    if (!fs::exists(kCrystals)) GTEST_SKIP() << "libavogadro-data is not installed (scripts/setup-debian.sh)";
    std::vector<fs::path> files;
    for (const auto &entry : fs::recursive_directory_iterator(kCrystals))
        if (entry.path().extension() == ".cif") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    ASSERT_GE(files.size(), 500u);
    const std::regex names_line("line [0-9]+(, column [0-9]+)?: .+");
    std::size_t loaded = 0, refused = 0;
    for (const fs::path &path : files) {
        try {
            MoleculeStats stats;
            const Scene scene = load_molecule(path, {}, &stats);
            EXPECT_GT(stats.atoms, 0u) << path;
            EXPECT_GT(stats.bonds + stats.spheres, 0u) << path;
            EXPECT_EQ(stats.cell_edges, 12u) << path;
            EXPECT_GT(scene.cylinders.size(), 12u) << path;
            ++loaded;
        } catch (const InputError &error) {
            const std::string message = error.what(), prefix = path.string() + ": ";
            ASSERT_EQ(message.rfind(prefix, 0), 0u) << message;
            EXPECT_TRUE(std::regex_match(message.substr(prefix.size()), names_line)) << message;
            ++refused;
        }
    }
    std::printf("%zu of %zu crystals loaded, %zu refused\n", loaded, files.size(), refused);
    EXPECT_GE(loaded, files.size() - 8);
}

}  // namespace
}  // namespace cylcast
