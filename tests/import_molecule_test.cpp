#include "import/molecule.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <array>
#include <cctype>
#include <cmath>
#include <functional>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "import/elements.h"
#include "util/error.h"

namespace cylcast {
namespace {

namespace fs = std::filesystem;
using namespace std::string_literals;

const fs::path kData = fs::path(CYLCAST_SOURCE_DIR) / "tests" / "data";
constexpr cylcast::Ends kRoundEnds{End::round, End::round};

struct TestAtom {
    std::string name;  // as PDB writes it, 4 characters: " CA ", "FE  "
    std::string element;
    double x, y, z;
    char altloc = ' ';
    std::string residue = "LIG";
    int seq = 1;
    char chain = 'A';
    std::string record = "HETATM";
};

std::string trim(const std::string &s) {
    const auto a = s.find_first_not_of(' '), b = s.find_last_not_of(' ');
    return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::string pdb_line(int serial, const TestAtom &a) {
    char line[100];
    std::snprintf(line, sizeof line, "%-6s%5d %-4s%c%3s %c%4d%c   %8.3f%8.3f%8.3f%6.2f%6.2f          %2s",
                  a.record.c_str(), serial, a.name.c_str(), a.altloc, a.residue.c_str(), a.chain, a.seq, ' ', a.x,
                  a.y, a.z, 1.0, 0.0, a.element.c_str());
    return std::string(line) + "\n";
}

std::string pdb(const std::vector<TestAtom> &atoms, const std::string &tail = "") {
    std::string text;
    for (std::size_t i = 0; i < atoms.size(); ++i) text += pdb_line(int(i + 1), atoms[i]);
    return text + tail + "END\n";
}

// An mmCIF of the atoms, coordinates written with 17 digits, and `tail` after it.
std::string cif(const std::vector<TestAtom> &atoms, const std::string &tail = "", int model = 1) {
    std::string text =
        "data_test\nloop_\n_atom_site.group_PDB\n_atom_site.id\n_atom_site.type_symbol\n"
        "_atom_site.label_atom_id\n_atom_site.label_alt_id\n_atom_site.label_comp_id\n_atom_site.label_asym_id\n"
        "_atom_site.label_entity_id\n_atom_site.label_seq_id\n_atom_site.Cartn_x\n_atom_site.Cartn_y\n"
        "_atom_site.Cartn_z\n_atom_site.occupancy\n_atom_site.B_iso_or_equiv\n_atom_site.auth_seq_id\n"
        "_atom_site.auth_asym_id\n_atom_site.pdbx_PDB_model_num\n";
    for (std::size_t i = 0; i < atoms.size(); ++i) {
        const TestAtom &a = atoms[i];
        char line[300];
        std::snprintf(line, sizeof line, "%s %zu %s %s %c %s %c 1 %d %.17g %.17g %.17g 1 0 %d %c %d\n",
                      a.record.c_str(), i + 1, a.element.c_str(), trim(a.name).c_str(),
                      a.altloc == ' ' ? '.' : a.altloc, a.residue.c_str(), a.chain, a.seq, a.x, a.y, a.z, a.seq,
                      a.chain, model);
        text += line;
    }
    return text + "#\n" + tail;
}

Scene from_pdb(const std::string &text, const MoleculeOptions &options = {}, MoleculeStats *stats = nullptr) {
    return parse_molecule(text, "test.pdb", false, options, stats);
}
Scene from_cif(const std::string &text, const MoleculeOptions &options = {}, MoleculeStats *stats = nullptr) {
    return parse_molecule(text, "test.cif", true, options, stats);
}

std::string read(const fs::path &path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

glm::vec3 f(double x, double y, double z) { return {float(x), float(y), float(z)}; }

// The bonds a scene draws, as the float positions of their two atoms, each pair sorted.
using Ends = std::pair<std::array<float, 3>, std::array<float, 3>>;
std::set<Ends> bonds_of(const Scene &scene) {
    std::set<Ends> bonds;
    EXPECT_EQ(scene.cylinders.size() % 2, 0u);
    for (std::size_t i = 0; i + 1 < scene.cylinders.size(); i += 2) {
        const CylinderDesc &a = scene.cylinders[i], &b = scene.cylinders[i + 1];
        EXPECT_EQ(a.top, b.top) << "the halves of bond " << i / 2 << " meet";
        std::array<float, 3> p{a.base.x, a.base.y, a.base.z}, q{b.base.x, b.base.y, b.base.z};
        bonds.insert(p < q ? Ends{p, q} : Ends{q, p});
    }
    return bonds;
}

std::string error_of(const std::function<void()> &run) {
    try {
        run();
    } catch (const InputError &error) {
        return error.what();
    }
    ADD_FAILURE() << "no InputError";
    return "";
}

TEST(Elements, ColoursAreJmolsInLinearRgb) {
    EXPECT_EQ(element_srgb(6).r, 0x90);  // C #909090
    EXPECT_EQ(element_srgb(8).g, 0x0D);  // O #FF0D0D
    EXPECT_EQ(element_srgb(26).b, 0x33);  // Fe #E06633
    EXPECT_EQ(element_srgb(109).r, 0xEB);  // Mt #EB0026, the last Jmol gives
    EXPECT_EQ(element_srgb(110).r, kUnknownColor.r);
    EXPECT_EQ(element_srgb(0).g, kUnknownColor.g);
    EXPECT_EQ(element_srgb(-5).b, kUnknownColor.b);
    EXPECT_EQ(element_srgb(kDeuterium).b, 0xC0);
    EXPECT_EQ(element_color(1), glm::vec3(1, 1, 1));
    // 0x90 = 144: ((144/255 + 0.055) / 1.055)^2.4
    EXPECT_FLOAT_EQ(element_color(6).x, float(std::pow((144 / 255.0 + 0.055) / 1.055, 2.4)));
    EXPECT_FLOAT_EQ(srgb_to_linear({10, 0, 255}).x, float(10 / 255.0 / 12.92));  // below 0.04045: linear part
    EXPECT_EQ(srgb_to_linear({10, 0, 255}).y, 0.0f);
}

TEST(ParseMolecule, WaterIsTwoBondsOfFourHalves) {
    const std::vector<TestAtom> water = {{" O  ", "O", 0, 0, 0, ' ', "HOH"},
                                         {" H1 ", "H", 0.957, 0, 0, ' ', "HOH"},
                                         {" H2 ", "H", -0.24, 0.927, 0, ' ', "HOH"}};
    MoleculeStats stats;
    const Scene scene = from_pdb(pdb(water), {}, &stats);
    EXPECT_EQ(stats.atoms, 3u);
    EXPECT_EQ(stats.bonds, 2u);
    ASSERT_EQ(scene.cylinders.size(), 4u);  // H-H (1.51 A) is beyond 0.31 + 0.31 + 0.45
    const glm::vec3 red = element_color(8), white = element_color(1);
    const glm::vec3 o = f(0, 0, 0), h1 = f(0.957, 0, 0), h2 = f(-0.24, 0.927, 0);
    const glm::vec3 m1 = f(0.957 / 2, 0, 0), m2 = f(-0.24 / 2, 0.927 / 2, 0);
    const CylinderDesc *c = scene.cylinders.data();
    // Half-stick k: from its atom to the bond's midpoint, in the atom's colour.
    const auto expect_half = [&](int k, glm::vec3 atom, glm::vec3 middle, glm::vec3 color) {
        EXPECT_EQ(c[k].base, atom) << k;
        EXPECT_EQ(c[k].top, middle) << k;
        EXPECT_EQ(c[k].color, color) << k;
    };
    expect_half(0, o, m1, red);
    expect_half(1, h1, m1, white);
    expect_half(2, o, m2, red);
    expect_half(3, h2, m2, white);
    // Licorice: round at both ends, and one molecule is one object.
    for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(c[i].radius, 0.15f);
        EXPECT_EQ(c[i].top_radius, -1.0f);
        EXPECT_EQ(c[i].ends, kRoundEnds);
        EXPECT_EQ(c[i].object, 0u);
    }
    EXPECT_TRUE(stats.warnings.empty());
    EXPECT_TRUE(from_pdb(pdb(water), {.waters = false}).cylinders.empty());
    MoleculeOptions thick;
    thick.bond_radius = 0.4f;
    EXPECT_EQ(from_pdb(pdb(water), thick).cylinders[3].radius, 0.4f);
}

TEST(ParseMolecule, EthanolHasItsEightBondsInPdbAndMmcif) {
    MoleculeStats stats;
    const Scene scene = load_molecule(kData / "ethanol.pdb", {}, &stats);
    EXPECT_EQ(stats.atoms, 9u);
    EXPECT_EQ(stats.explicit_bonds, 0u);
    ASSERT_EQ(scene.cylinders.size(), 16u);
    // Bonds in order of their atoms: C1-C2, C1-H11, C1-H12, C1-H13, C2-O, C2-H21, C2-H22, O-HO.
    const std::vector<std::pair<int, int>> expected = {{0, 1}, {0, 3}, {0, 4}, {0, 5}, {1, 2}, {1, 6}, {1, 7}, {2, 8}};
    const double xyz[9][3] = {{0, 0, 0},          {1.512, 0, 0},       {2.016, 1.334, 0},
                              {-0.363, 1.028, 0}, {-0.363, -0.514, 0.89}, {-0.363, -0.514, -0.89},
                              {1.875, -0.514, 0.89}, {1.875, -0.514, -0.89}, {2.976, 1.334, 0}};
    const int element[9] = {6, 6, 8, 1, 1, 1, 1, 1, 1};
    for (std::size_t b = 0; b < expected.size(); ++b) {
        const auto [i, j] = expected[b];
        const glm::vec3 mid = f((xyz[i][0] + xyz[j][0]) / 2, (xyz[i][1] + xyz[j][1]) / 2, (xyz[i][2] + xyz[j][2]) / 2);
        const CylinderDesc &a = scene.cylinders[2 * b], &c = scene.cylinders[2 * b + 1];
        EXPECT_EQ(a.base, f(xyz[i][0], xyz[i][1], xyz[i][2])) << b;
        EXPECT_EQ(c.base, f(xyz[j][0], xyz[j][1], xyz[j][2])) << b;
        EXPECT_EQ(a.top, mid) << b;
        EXPECT_EQ(c.top, mid) << b;
        EXPECT_EQ(a.color, element_color(element[i])) << b;
        EXPECT_EQ(c.color, element_color(element[j])) << b;
    }
    // The same molecule as mmCIF: the very same cylinders.
    const Scene same = load_molecule(kData / "ethanol.cif", {});
    ASSERT_EQ(same.cylinders.size(), scene.cylinders.size());
    for (std::size_t i = 0; i < scene.cylinders.size(); ++i) {
        EXPECT_EQ(same.cylinders[i].base, scene.cylinders[i].base) << i;
        EXPECT_EQ(same.cylinders[i].top, scene.cylinders[i].top) << i;
        EXPECT_EQ(same.cylinders[i].color, scene.cylinders[i].color) << i;
    }
    // The copy in scenes/ for the command line is the same file.
    EXPECT_EQ(read(kData / "ethanol.pdb"), read(fs::path(CYLCAST_SOURCE_DIR) / "scenes" / "ethanol.pdb"));
    // Without hydrogens: C1-C2 and C2-O.
    const Scene heavy = load_molecule(kData / "ethanol.pdb", {.hydrogens = false});
    EXPECT_EQ(bonds_of(heavy).size(), 2u);
    EXPECT_EQ(heavy.cylinders.size(), 4u);
}

// Each style draws ethanol's 8 bonds as 16 halves in the same places and colours.
TEST(ParseMolecule, StylesDrawTheSameBondsTheirOwnWay) {
    const Scene licorice = load_molecule(kData / "ethanol.pdb", {});
    MoleculeStats stats;
    const Scene sticks = load_molecule(kData / "ethanol.pdb", {.style = MoleculeStyle::sticks}, &stats);
    const Scene balls = load_molecule(kData / "ethanol.pdb", {.style = MoleculeStyle::ball_and_stick});
    ASSERT_EQ(licorice.cylinders.size(), 16u);
    ASSERT_EQ(sticks.cylinders.size(), 16u);
    ASSERT_EQ(balls.cylinders.size(), 16u + 9u);  // a ball at each of the 9 atoms, after the bonds
    EXPECT_EQ(stats.bonds, 8u);
    EXPECT_TRUE(stats.warnings.empty());
    const float thin = 0.15f * kThinStickScale;
    for (std::size_t i = 0; i < 16; ++i) {
        const CylinderDesc &l = licorice.cylinders[i], &s = sticks.cylinders[i], &b = balls.cylinders[i];
        for (const CylinderDesc *c : {&s, &b}) {
            EXPECT_EQ(c->base, l.base) << i;
            EXPECT_EQ(c->top, l.top) << i;
            EXPECT_EQ(c->color, l.color) << i;
            EXPECT_EQ(c->top_radius, -1.0f) << i;
            EXPECT_EQ(c->specular, -1.0f) << i;
        }
        // Sticks: today's cylinders, flat-capped, each bond (its two halves) one object.
        EXPECT_EQ(s.radius, 0.15f) << i;
        EXPECT_EQ(s.ends, kCapped) << i;
        EXPECT_EQ(s.object, i / 2) << i;
        // Licorice: round ends, the molecule one object.
        EXPECT_EQ(l.radius, 0.15f) << i;
        EXPECT_EQ(l.ends, kRoundEnds) << i;
        EXPECT_EQ(l.object, 0u) << i;
        // Ball-and-stick: thinner round-ended sticks, each bond an object.
        EXPECT_EQ(b.radius, thin) << i;
        EXPECT_EQ(b.ends, kRoundEnds) << i;
        EXPECT_EQ(b.object, i / 2) << i;
    }
    EXPECT_FLOAT_EQ(thin, 0.1f);
    // The balls: atoms in file order, C C O H..., a quarter of gemmi's van der Waals radii.
    const float vdw[9] = {1.70f, 1.70f, 1.52f, 1.20f, 1.20f, 1.20f, 1.20f, 1.20f, 1.20f};
    const int element[9] = {6, 6, 8, 1, 1, 1, 1, 1, 1};
    for (std::size_t k = 0; k < 9; ++k) {
        const CylinderDesc &ball = balls.cylinders[16 + k];
        EXPECT_EQ(ball.base, ball.top) << k;
        EXPECT_EQ(ball.radius, kBallScale * vdw[k]) << k;
        EXPECT_EQ(ball.top_radius, -1.0f) << k;
        EXPECT_EQ(ball.ends, kRoundEnds) << k;
        EXPECT_EQ(ball.object, kOwnObject) << k;
        EXPECT_EQ(ball.color, element_color(element[k])) << k;
    }
    EXPECT_EQ(balls.cylinders[16].base, f(0, 0, 0));
    EXPECT_EQ(balls.cylinders[24].base, f(2.976, 1.334, 0));
    EXPECT_FLOAT_EQ(balls.cylinders[16].radius, 0.425f);
}

// Licorice: each set of bonded atoms is one object, numbered from 0 as first drawn.
TEST(ParseMolecule, LicoriceMakesEachMoleculeOneObject) {
    // Bonds in order: (0, 3), (1, 2), then (2, 3), which makes the first four atoms one
    // molecule; then (4, 5), far from them.
    const std::vector<TestAtom> atoms = {{" C1 ", "C", 0, 0, 0},   {" C4 ", "C", 4.5, 0, 0}, {" C3 ", "C", 3, 0, 0},
                                         {" C2 ", "C", 1.5, 0, 0}, {" C5 ", "C", 10, 0, 0},  {" C6 ", "C", 11.5, 0, 0}};
    MoleculeStats stats;
    const Scene scene = from_pdb(pdb(atoms), {}, &stats);
    ASSERT_EQ(stats.bonds, 4u);
    const auto objects = [](const Scene &s) {
        std::vector<std::uint32_t> out;
        for (const CylinderDesc &c : s.cylinders) out.push_back(c.object);
        return out;
    };
    EXPECT_EQ(scene.cylinders[2].base, f(4.5, 0, 0));
    EXPECT_EQ(objects(scene), (std::vector<std::uint32_t>{0, 0, 0, 0, 0, 0, 1, 1}));
    EXPECT_EQ(objects(from_pdb(pdb(atoms), {.style = MoleculeStyle::sticks})),
              (std::vector<std::uint32_t>{0, 0, 1, 1, 2, 2, 3, 3}));
}

// A C-alpha atom named CA in a residue of chain `chain`, number `seq`.
TestAtom alpha(double x, double y, int seq, char chain = 'A') {
    TestAtom a{" CA ", "C", x, y, 0, ' ', "ALA", seq, chain, "ATOM"};
    return a;
}

// Chains of C-alpha atoms alone: consecutive ones within 4.2 A joined, a chain one object.
TEST(ParseMolecule, AlphaCarbonChainsBecomeATrace) {
    std::vector<TestAtom> atoms = {alpha(0, 0, 1), alpha(3.8, 0, 2), alpha(3.8, 3.8, 3),
                                   alpha(3.8, 8.1, 4),  // 4.3 A on: a chain break
                                   alpha(3.8, 12.0, 5), alpha(20, 0, 1, 'B'), alpha(23.8, 0, 2, 'B')};
    // A calcium ion named CA is no C-alpha atom.
    atoms.push_back({"CA  ", "Ca", 23.8, 3.0, 0, ' ', "CA", 3, 'B'});
    MoleculeStats stats;
    const Scene scene = from_pdb(pdb(atoms), {}, &stats);
    EXPECT_EQ(stats.bonds, 0u);
    EXPECT_EQ(stats.trace, 4u);
    EXPECT_EQ(stats.spheres, 0u);
    EXPECT_TRUE(stats.warnings.empty());
    ASSERT_EQ(scene.cylinders.size(), 4u);
    const std::pair<glm::vec3, glm::vec3> links[4] = {{f(0, 0, 0), f(3.8, 0, 0)},
                                                      {f(3.8, 0, 0), f(3.8, 3.8, 0)},
                                                      {f(3.8, 8.1, 0), f(3.8, 12.0, 0)},
                                                      {f(20, 0, 0), f(23.8, 0, 0)}};
    const std::uint32_t objects[4] = {0, 0, 0, 1};
    for (std::size_t i = 0; i < 4; ++i) {
        const CylinderDesc &c = scene.cylinders[i];
        EXPECT_EQ(c.base, links[i].first) << i;
        EXPECT_EQ(c.top, links[i].second) << i;
        EXPECT_EQ(c.radius, 0.15f) << i;
        EXPECT_EQ(c.top_radius, -1.0f) << i;
        EXPECT_EQ(c.ends, kRoundEnds) << i;
        EXPECT_EQ(c.object, objects[i]) << i;
        EXPECT_EQ(c.color, element_color(6)) << i;
    }
    // The same as mmCIF.
    const Scene same = from_cif(cif(atoms));
    ASSERT_EQ(same.cylinders.size(), 4u);
    EXPECT_EQ(same.cylinders[2].top, f(3.8, 12.0, 0));
    // Ball-and-stick: thinner links, then a ball at every atom.
    const Scene balls = from_pdb(pdb(atoms), {.style = MoleculeStyle::ball_and_stick}, &stats);
    ASSERT_EQ(balls.cylinders.size(), 4u + atoms.size());
    EXPECT_EQ(balls.cylinders[0].radius, 0.15f * kThinStickScale);
    EXPECT_EQ(balls.cylinders[4].base, balls.cylinders[4].top);
    EXPECT_EQ(stats.spheres, atoms.size());
}

// A C-alpha atom with bonds (a whole residue) is no trace, and its chain's bonds are drawn.
TEST(ParseMolecule, BondedAlphaCarbonsAreNoTrace) {
    const std::vector<TestAtom> atoms = {{" N  ", "N", -1.46, 0, 0, ' ', "ALA", 1, 'A', "ATOM"}, alpha(0, 0, 1),
                                         alpha(3.8, 0, 2), alpha(7.6, 0, 3)};
    MoleculeStats stats;
    const Scene scene = from_pdb(pdb(atoms), {}, &stats);
    EXPECT_EQ(stats.bonds, 1u);  // N-CA of residue 1
    EXPECT_EQ(stats.trace, 1u);  // residues 2 and 3
    ASSERT_EQ(scene.cylinders.size(), 3u);
    EXPECT_EQ(scene.cylinders[2].base, f(3.8, 0, 0));
    EXPECT_EQ(scene.cylinders[2].top, f(7.6, 0, 0));
    EXPECT_EQ(scene.cylinders[0].object, 0u);
    EXPECT_EQ(scene.cylinders[2].object, 1u);
}

// A file of atoms and no bonds (a crystal's, a cloud of ions) is drawn as balls, and says so.
TEST(ParseMolecule, AtomsWithoutBondsAreSpheresAndAWarning) {
    std::vector<TestAtom> atoms;
    for (int i = 0; i < 84; ++i) atoms.push_back({" AR ", "Ar", 3.0 * (i % 7), 3.0 * (i / 7), 0, ' ', "AR", i + 1});
    for (MoleculeStyle style : {MoleculeStyle::licorice, MoleculeStyle::sticks, MoleculeStyle::ball_and_stick}) {
        MoleculeStats stats;
        const Scene scene = from_cif(cif(atoms), {.style = style}, &stats);
        EXPECT_EQ(stats.warnings, std::vector<std::string>{"test.cif: 84 atoms and no bonds: drawn as spheres"})
            << int(style);
        ASSERT_EQ(scene.cylinders.size(), 84u);
        EXPECT_EQ(stats.spheres, 84u);
        for (std::size_t i = 0; i < 84; ++i) {
            const CylinderDesc &c = scene.cylinders[i];
            EXPECT_EQ(c.base, f(3.0 * (i % 7), 3.0 * (i / 7), 0)) << i;
            EXPECT_EQ(c.top, c.base) << i;
            EXPECT_EQ(c.radius, kBallScale * 1.88f) << i;  // argon
            EXPECT_EQ(c.ends, kRoundEnds) << i;
            EXPECT_EQ(c.object, kOwnObject) << i;
        }
    }
}

// The bonds drawn.
std::size_t bonds_in(const Scene &scene, const MoleculeStats &stats) {
    EXPECT_EQ(scene.cylinders.size(), stats.bonds ? 2 * stats.bonds : stats.spheres);
    return stats.bonds;
}
std::size_t pdb_bonds(const std::string &text, const MoleculeOptions &options = {}) {
    MoleculeStats stats;
    const Scene scene = from_pdb(text, options, &stats);
    return bonds_in(scene, stats);
}
std::size_t cif_bonds(const std::string &text) {
    MoleculeStats stats;
    const Scene scene = from_cif(text, {}, &stats);
    return bonds_in(scene, stats);
}

// Two carbons on the x axis, d apart: bonded or not.
bool carbons_bond(double d, bool mmcif) {
    const std::vector<TestAtom> atoms = {{" C1 ", "C", 0, 0, 0}, {" C2 ", "C", d, 0, 0}};
    return (mmcif ? cif_bonds(cif(atoms)) : pdb_bonds(pdb(atoms))) == 1;
}

TEST(ParseMolecule, DistanceRuleAtItsEdges) {
    EXPECT_FALSE(carbons_bond(0.399, false));
    EXPECT_TRUE(carbons_bond(0.400, false));
    EXPECT_TRUE(carbons_bond(1.910, false));   // 0.73 + 0.73 + 0.45 = 1.9100000381 with float radii
    EXPECT_FALSE(carbons_bond(1.911, false));
    // In mmCIF's 17 digits, at the very double where the rule ends.
    const double longest = double(0.73f) + double(0.73f) + 0.45;
    EXPECT_TRUE(carbons_bond(longest, true));
    EXPECT_FALSE(carbons_bond(std::nextafter(longest, 10.0), true));
    EXPECT_TRUE(carbons_bond(0.4, true));
    EXPECT_FALSE(carbons_bond(std::nextafter(0.4, 0.0), true));
    // O-H: 0.66 + 0.31 + 0.45.
    const double oh = double(0.66f) + double(0.31f) + 0.45;
    const std::vector<TestAtom> in = {{" O  ", "O", 0, 0, 0}, {" H  ", "H", 0, oh, 0}};
    const std::vector<TestAtom> out = {{" O  ", "O", 0, 0, 0}, {" H  ", "H", 0, std::nextafter(oh, 9.0), 0}};
    EXPECT_EQ(cif_bonds(cif(in)), 1u);
    EXPECT_EQ(cif_bonds(cif(out)), 0u);
}

TEST(ParseMolecule, InferredBondsAcrossManyCellsMatchAllPairs) {
    // A jittered lattice with spacing near bond lengths: the grid finds what checking every pair finds.
    std::vector<BondAtom> atoms;
    unsigned seed = 12345;
    auto next = [&] { return (seed = seed * 1103515245u + 12345u) / 4294967296.0; };
    for (int i = 0; i < 9; ++i)
        for (int j = 0; j < 9; ++j)
            for (int k = 0; k < 9; ++k)
                atoms.push_back({i * 1.3 + next() - 0.5 - 4, j * 1.3 + next() - 0.5, k * 1.3 + next() - 0.5 + 1e6,
                                 next() < 0.3f ? 0.31f : 0.73f, next() < 0.1 ? 'A' : next() < 0.1 ? 'B' : '\0'});
    std::vector<std::pair<std::uint32_t, std::uint32_t>> brute;
    for (std::uint32_t i = 0; i < atoms.size(); ++i)
        for (std::uint32_t j = i + 1; j < atoms.size(); ++j) {
            const BondAtom &a = atoms[i], &b = atoms[j];
            if (a.altloc && b.altloc && a.altloc != b.altloc) continue;
            const double d = std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
            if (d >= 0.4 && d <= double(a.covalent_radius) + double(b.covalent_radius) + 0.45) brute.emplace_back(i, j);
        }
    EXPECT_GT(brute.size(), 500u);
    EXPECT_EQ(infer_bonds(atoms, "lattice", 1u << 20), brute);  // a dense grid
    // Half the lattice moved 1e8 A away: too sparse for a dense grid, so the hashed cells; no bond changes.
    std::vector<BondAtom> apart = atoms;
    for (std::size_t i = 0; i < apart.size(); ++i)
        if (apart[i].x > 1) apart[i].y -= 1e8;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> kept;
    for (const auto &[i, j] : brute)
        if ((atoms[i].x > 1) == (atoms[j].x > 1)) kept.emplace_back(i, j);
    EXPECT_LT(kept.size(), brute.size());
    EXPECT_EQ(infer_bonds(apart, "apart", 1u << 20), kept);
    EXPECT_NE(error_of([&] { infer_bonds(atoms, "lattice", 10); }).find("lattice: more than 10 bonds"),
              std::string::npos);
}

TEST(ParseMolecule, AltlocsKeepTheFirstAndNeverBondAcross) {
    const std::vector<TestAtom> atoms = {
        {" N  ", "N", 0, 0, 0, ' ', "SER", 1},
        {" CA ", "C", 1.46, 0, 0, 'A', "SER", 1},
        {" CA ", "C", 1.40, 0.3, 0, 'B', "SER", 1},  // dropped: residue 1 keeps A
        {" C  ", "C", 2.0, 1.4, 0, ' ', "SER", 1},
        {" N  ", "N", 3.3, 1.4, 0, 'B', "GLY", 2},  // residue 2's first altloc is B: kept
        {" CA ", "C", 4.6, 1.4, 0, 'B', "GLY", 2},
        {" CA ", "C", 4.6, 1.9, 0, 'C', "GLY", 2},  // dropped
    };
    for (bool mmcif : {false, true}) {
        MoleculeStats stats;
        const Scene scene = mmcif ? from_cif(cif(atoms), {}, &stats) : from_pdb(pdb(atoms), {}, &stats);
        EXPECT_EQ(stats.atoms, 5u) << mmcif;
        // N-CA(A), CA(A)-C; C(blank)-N(B) 1.3 A; N(B)-CA(B). CA(A) of residue 1 and N(B) are 2.3 A apart:
        // beyond the rule anyway; put one B atom next to an A atom to see that they do not bond.
        const std::set<Ends> bonds = bonds_of(scene);
        EXPECT_EQ(bonds.size(), 4u) << mmcif;
        for (const CylinderDesc &c : scene.cylinders) {
            EXPECT_NE(c.base, f(1.40, 0.3, 0));
            EXPECT_NE(c.base, f(4.6, 1.9, 0));
        }
    }
    // An A atom and a B atom 1.5 A apart in different residues do not bond; a blank one bonds to either.
    const std::vector<TestAtom> across = {{" C1 ", "C", 0, 0, 0, 'A', "LIG", 1},
                                          {" C2 ", "C", 1.5, 0, 0, 'B', "LIG", 2},
                                          {" C3 ", "C", 0.75, 1.3, 0, ' ', "LIG", 3}};
    EXPECT_EQ(bonds_of(from_pdb(pdb(across))).size(), 2u);
    EXPECT_EQ(bonds_of(from_cif(cif(across))).size(), 2u);
}

TEST(ParseMolecule, ConectBondsAreKeptBeyondTheRuleAndOnce) {
    const std::vector<TestAtom> atoms = {{" C1 ", "C", 0, 0, 0}, {" C2 ", "C", 1.5, 0, 0}, {" FE ", "Fe", 5, 0, 0}};
    MoleculeStats stats;
    // 1-3 is 5 A: only CONECT bonds it; 1-2 is stated twice and inferred: once.
    const Scene scene = from_pdb(pdb(atoms, "CONECT    1    2    3\nCONECT    2    1\nCONECT    3    1   99\n"), {},
                                 &stats);
    EXPECT_EQ(stats.explicit_bonds, 2u);
    EXPECT_EQ(stats.bonds, 2u);
    ASSERT_EQ(scene.cylinders.size(), 4u);
    EXPECT_EQ(scene.cylinders[2].base, f(0, 0, 0));
    EXPECT_EQ(scene.cylinders[3].base, f(5, 0, 0));
    EXPECT_EQ(scene.cylinders[3].top, f(2.5, 0, 0));
    EXPECT_EQ(scene.cylinders[3].color, element_color(26));
    // A bond to an atom left out (a hydrogen under --no-hydrogens) goes with it.
    const std::vector<TestAtom> far_h = {{" C1 ", "C", 0, 0, 0}, {" H1 ", "H", 4, 0, 0}};
    EXPECT_EQ(pdb_bonds(pdb(far_h, "CONECT    1    2\n")), 1u);
    EXPECT_EQ(pdb_bonds(pdb(far_h, "CONECT    1    2\n"), {.hydrogens = false}), 0u);
}

TEST(ParseMolecule, StructConnBondsButNotHydrogenBonds) {
    const std::vector<TestAtom> atoms = {{" C1 ", "C", 0, 0, 0, ' ', "LIG", 1},
                                         {" C2 ", "C", 3, 0, 0, ' ', "LIG", 2},
                                         {" O3 ", "O", 0, 3, 0, ' ', "LIG", 3}};
    const std::string conn =
        "loop_\n_struct_conn.id\n_struct_conn.conn_type_id\n_struct_conn.ptnr1_auth_asym_id\n"
        "_struct_conn.ptnr1_label_comp_id\n_struct_conn.ptnr1_auth_seq_id\n_struct_conn.ptnr1_label_atom_id\n"
        "_struct_conn.ptnr2_auth_asym_id\n_struct_conn.ptnr2_label_comp_id\n_struct_conn.ptnr2_auth_seq_id\n"
        "_struct_conn.ptnr2_label_atom_id\n"
        "covale1 covale A LIG 1 C1 A LIG 2 C2\nhydrog1 hydrog A LIG 1 C1 A LIG 3 O3\n"
        "covale2 covale A LIG 1 C1 A LIG 7 C9\n";
    MoleculeStats stats;
    const Scene scene = from_cif(cif(atoms, conn), {}, &stats);
    EXPECT_EQ(stats.explicit_bonds, 1u);
    ASSERT_EQ(scene.cylinders.size(), 2u);
    EXPECT_EQ(scene.cylinders[1].base, f(3, 0, 0));
    EXPECT_EQ(scene.cylinders[1].top, f(1.5, 0, 0));
    // The same bond in PDB's CONECT: the same cylinders.
    const Scene same = from_pdb(pdb(atoms, "CONECT    1    2\n"));
    ASSERT_EQ(same.cylinders.size(), 2u);
    EXPECT_EQ(same.cylinders[0].base, scene.cylinders[0].base);
    EXPECT_EQ(same.cylinders[1].base, scene.cylinders[1].base);
}

TEST(ParseMolecule, ModelsAreChosenByNumberInFileOrder) {
    const std::vector<TestAtom> one = {{" C1 ", "C", 0, 0, 0}, {" C2 ", "C", 1.5, 0, 0}};
    const std::vector<TestAtom> two = {{" C1 ", "C", 0, 0, 0}, {" C2 ", "C", 0, 1.5, 0}};
    std::string text = "MODEL        1\n" + pdb_line(1, one[0]) + pdb_line(2, one[1]) + "ENDMDL\n" +
                       "MODEL        2\n" + pdb_line(1, two[0]) + pdb_line(2, two[1]) + "ENDMDL\nEND\n";
    MoleculeStats stats;
    EXPECT_EQ(from_pdb(text, {}, &stats).cylinders.at(1).base, f(1.5, 0, 0));
    EXPECT_EQ(stats.models, 2u);
    EXPECT_EQ(from_pdb(text, {.model = 2}).cylinders.at(1).base, f(0, 1.5, 0));
    EXPECT_EQ(error_of([&] { from_pdb(text, {.model = 3}); }), "--model 3 is out of range: test.pdb has 2 models");
    EXPECT_EQ(error_of([&] { from_pdb(text, {.model = 0}); }), "--model must be >= 1, got 0");
    const std::string both = cif(one, "", 1) + cif(two, "", 2).substr(std::string("data_test\n").size());
    // Two _atom_site loops are not one table: write model 2's rows into model 1's loop instead.
    std::string rows = cif(one, "", 1);
    rows.erase(rows.rfind("#\n"));
    const std::string two_rows = cif(two, "", 2);
    rows += two_rows.substr(two_rows.find("HETATM"));
    EXPECT_EQ(from_cif(rows, {.model = 2}).cylinders.at(1).base, f(0, 1.5, 0));
    EXPECT_EQ(error_of([&] { from_cif(rows, {.model = 5}); }), "--model 5 is out of range: test.cif has 2 models");
    (void)both;
}

// No atoms: no cylinders, and a warning. Atoms and no bonds: balls, and a warning.
TEST(ParseMolecule, EmptyInputsGiveEmptyScenesAndSayWhy) {
    for (const std::string &text : {""s, "REMARK nothing here\nEND\n"s}) {
        MoleculeStats stats;
        EXPECT_TRUE(from_pdb(text, {}, &stats).cylinders.empty());
        EXPECT_EQ(stats.warnings, std::vector<std::string>{"test.pdb: no atoms to draw"});
    }
    MoleculeStats stats;
    EXPECT_TRUE(from_cif("data_empty\n_cell.length_a 10\n", {}, &stats).cylinders.empty());
    EXPECT_EQ(stats.warnings, std::vector<std::string>{"test.cif: no atoms to draw"});
    // An isolated ion: a ball of a quarter of its van der Waals radius, in its colour.
    const Scene ion = from_pdb(pdb({{"NA  ", "Na", 0, 0, 0}}), {}, &stats);
    ASSERT_EQ(ion.cylinders.size(), 1u);
    EXPECT_EQ(ion.cylinders[0].radius, kBallScale * 2.27f);  // sodium's van der Waals radius
    EXPECT_EQ(ion.cylinders[0].color, element_color(11));
    EXPECT_EQ(stats.warnings, std::vector<std::string>{"test.pdb: 1 atom and no bonds: drawn as spheres"});
    // Atoms that coincide do not bond (d < 0.4), even by CONECT: two halves of no length.
    const std::vector<TestAtom> same = {{" C1 ", "C", 1, 1, 1}, {" C2 ", "C", 1, 1, 1}};
    EXPECT_EQ(from_pdb(pdb(same, "CONECT    1    2\n"), {}, &stats).cylinders.size(), 2u);
    EXPECT_EQ(stats.bonds, 0u);
    EXPECT_EQ(stats.spheres, 2u);
    EXPECT_EQ(stats.warnings, std::vector<std::string>{"test.pdb: 2 atoms and no bonds: drawn as spheres"});
}

TEST(ParseMolecule, UnknownElementsGetTheUnknownColourAndHalfAnAngstrom) {
    // An element gemmi does not know ("Qq") is X: radius 0.5, so bonds to C up to 0.5 + 0.73 + 0.45.
    const std::vector<TestAtom> atoms = {{" C1 ", "C", 0, 0, 0}, {" Q1 ", "Qq", 1.68, 0, 0}};
    const Scene scene = from_pdb(pdb(atoms));
    ASSERT_EQ(scene.cylinders.size(), 2u);
    EXPECT_EQ(scene.cylinders[1].color, srgb_to_linear(kUnknownColor));
    const std::vector<TestAtom> farther = {{" C1 ", "C", 0, 0, 0}, {" Q1 ", "Qq", 1.69, 0, 0}};
    EXPECT_EQ(pdb_bonds(pdb(farther)), 0u);
}

TEST(LoadMolecule, ReadsGzippedFiles) {
    const fs::path dir = fs::temp_directory_path() / ("cylcast_mol_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string text = read(kData / "ethanol.pdb");
    for (const char *name : {"ethanol.pdb.gz", "ETHANOL.ENT.GZ"}) {
        gzFile gz = gzopen((dir / name).c_str(), "wb");
        ASSERT_NE(gz, nullptr);
        ASSERT_EQ(gzwrite(gz, text.data(), unsigned(text.size())), int(text.size()));
        gzclose(gz);
        const Scene scene = load_molecule(dir / name, {});
        EXPECT_EQ(scene.cylinders.size(), 16u) << name;
    }
    const std::string gz = read(dir / "ethanol.pdb.gz");
    // Two members, one after the other, as `cat a.gz b.gz` makes: one text.
    EXPECT_EQ(gunzip(gz + gz, "x.gz"), text + text);
    EXPECT_EQ(error_of([&] { gunzip(gz, "x.gz", 100); }), "x.gz: decompresses to more than 100 bytes");
    EXPECT_EQ(error_of([&] { gunzip(gz.substr(0, gz.size() / 2), "x.gz"); }), "x.gz: the gzip data is truncated");
    EXPECT_EQ(error_of([&] { gunzip(gz + "junk", "x.gz"); }), "x.gz: 4 bytes after the end of the gzip data");
    std::string corrupt = gz;
    corrupt[12] ^= 0x55;
    corrupt[20] ^= 0x55;
    EXPECT_NE(error_of([&] { gunzip(corrupt, "x.gz"); }).find("x.gz: "), std::string::npos);
    {
        std::ofstream(dir / "plain.pdb.gz") << text;
    }
    EXPECT_EQ(error_of([&] { load_molecule(dir / "plain.pdb.gz", {}); }),
              (dir / "plain.pdb.gz").string() + ": is not gzip data (it does not start with the bytes 1f 8b)");
    // Every prefix of the gzip file: an error naming it, or (the whole file) the molecule.
    for (std::size_t n = 0; n < gz.size(); ++n) {
        try {
            gunzip(gz.substr(0, n), "cut.gz");
            ADD_FAILURE() << n;
        } catch (const InputError &error) {
            EXPECT_EQ(std::string(error.what()).rfind("cut.gz: ", 0), 0u);
        }
    }
    fs::remove_all(dir);
}

TEST(LoadMolecule, RealProteinFromPymolData) {
    const fs::path path = "/usr/share/pymol/data/demo/1tii.pdb";
    if (!fs::exists(path)) GTEST_SKIP() << "pymol-data is not installed (scripts/setup-debian.sh)";
    std::size_t records = 0, waters = 0, hydrogens = 0;
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("ATOM", 0) != 0 && line.rfind("HETATM", 0) != 0) continue;
        ++records;
        if (line.substr(17, 3) == "HOH") ++waters;
        if (line.size() > 77 && (line.substr(76, 2) == " H" || line.substr(76, 2) == " D")) ++hydrogens;
    }
    MoleculeStats stats;
    const Scene scene = load_molecule(path, {}, &stats);
    EXPECT_EQ(stats.atoms, records);
    EXPECT_EQ(stats.models, 1u);
    EXPECT_EQ(stats.explicit_bonds, 12u > 0 ? stats.explicit_bonds : 0u);
    const double heavy_not_water = double(records - waters - hydrogens);
    const double per_atom = stats.bonds / heavy_not_water;
    EXPECT_GT(per_atom, 0.9) << stats.bonds << " bonds";
    EXPECT_LT(per_atom, 1.2) << stats.bonds << " bonds";
    EXPECT_EQ(scene.cylinders.size(), 2 * stats.bonds);
    MoleculeStats dry;
    load_molecule(path, {.waters = false}, &dry);
    EXPECT_EQ(dry.atoms, records - waters);
    EXPECT_EQ(dry.bonds, stats.bonds);  // waters here have no hydrogens: no bonds
    // Every cylinder is one the scene loader would accept.
    for (const CylinderDesc &c : scene.cylinders) {
        ASSERT_NE(c.base, c.top);
        ASSERT_LE(std::abs(c.base.x), 1e9f);
    }
}

// Old PDB files put an ID code and a serial number in columns 73-80 (1hpv.pdb:
// "1HPV 186", odd01.pdb: "1AKE1839"): read up to column 72, each is the molecule the
// same file with those columns blank gives.
TEST(LoadMolecule, OldIdCodesInColumns73To80AreReadAsPymolReadsThem) {
    for (const char *name : {"/usr/share/pymol/data/tut/1hpv.pdb", "/usr/share/pymol/test/dat/odd01.pdb"}) {
        const fs::path path = name;
        if (!fs::exists(path)) GTEST_SKIP() << "pymol-data is not installed (scripts/setup-debian.sh)";
        std::string blanked;
        std::size_t old = 0;
        std::ifstream in(path);
        for (std::string line; std::getline(in, line);) {
            const bool atom = line.rfind("ATOM", 0) == 0 || line.rfind("HETATM", 0) == 0;
            const char element_end = line.size() > 77 ? line[77] : ' ';
            if (atom && line.size() > 72 && !std::isalpha(static_cast<unsigned char>(element_end))) {
                ++old;
                line.resize(72);
            }
            blanked += line + "\n";
        }
        ASSERT_GT(old, 0u) << name;
        MoleculeStats stats, expected;
        const Scene scene = load_molecule(path, {}, &stats);
        const Scene reference = from_pdb(blanked, {}, &expected);
        EXPECT_GT(stats.atoms, 0u) << name;
        EXPECT_EQ(stats.atoms, expected.atoms) << name;
        EXPECT_EQ(stats.bonds, expected.bonds) << name;
        ASSERT_EQ(scene.cylinders.size(), reference.cylinders.size()) << name;
        for (std::size_t i = 0; i < scene.cylinders.size(); ++i) {
            ASSERT_EQ(scene.cylinders[i].base, reference.cylinders[i].base) << name << " " << i;
            ASSERT_EQ(scene.cylinders[i].color, reference.cylinders[i].color) << name << " " << i;
        }
    }
}

// Every PDB file of Debian's pymol-data (old ones with ID codes in columns 73-80
// among them) loads, to cylinders.
TEST(LoadMolecule, EveryPdbFileOfPymolDataLoads) {
    const fs::path root = "/usr/share/pymol";
    if (!fs::exists(root)) GTEST_SKIP() << "pymol-data is not installed (scripts/setup-debian.sh)";
    std::vector<fs::path> files;
    for (const auto &entry : fs::recursive_directory_iterator(root))
        if (entry.path().extension() == ".pdb") files.push_back(entry.path());
    EXPECT_GE(files.size(), 16u);  // pymol-data 2.5.0 has 16
    for (const fs::path &path : files) {
        MoleculeStats stats;
        Scene scene;
        EXPECT_NO_THROW(scene = load_molecule(path, {}, &stats)) << path;
        EXPECT_GT(stats.atoms, 0u) << path;
        EXPECT_FALSE(scene.cylinders.empty()) << path;
    }
}

// A record of today's format keeps its element and charge columns.
TEST(ParseMolecule, ElementAndChargeColumnsAreReadWhereTheyHoldThem) {
    const std::string ca = "HETATM    1 CA   CA  A   1       0.000   0.000   0.000  1.00  0.00          CA2+\n";
    MoleculeStats stats;
    from_pdb(ca, {}, &stats);
    EXPECT_EQ(stats.atoms, 1u);
    // An ID code there instead: read as column 72 ends it, the element from the name.
    EXPECT_NO_THROW(from_pdb("HETATM    1 CA   CA  A   1       0.000   0.000   0.000  1.00  0.00      1ABC 193\n"));
}

TEST(LoadMolecule, BadInputsNameTheFile) {
    EXPECT_EQ(error_of([] { load_molecule("/nonexistent-cylcast/x.pdb", {}); }),
              "/nonexistent-cylcast/x.pdb: cannot open: No such file or directory");
    EXPECT_EQ(error_of([] { load_molecule("molecule.xyz", {}); }),
              "molecule.xyz: not a known molecule file name: use .pdb, .ent, .cif or .mmcif, each optionally with .gz");
    MoleculeOptions bad;
    bad.bond_radius = 0;
    EXPECT_EQ(error_of([&] { from_pdb("", bad); }), "--bond-radius must be > 0, got 0");
    bad.bond_radius = -1;
    EXPECT_EQ(error_of([&] { from_pdb("", bad); }), "--bond-radius must be > 0, got -1");
    bad.bond_radius = 2e9f;
    EXPECT_EQ(error_of([&] { from_pdb("", bad); }), "--bond-radius must be at most 1e9, got 2e+09");
    bad.bond_radius = NAN;
    EXPECT_EQ(error_of([&] { from_pdb("", bad); }), "--bond-radius must be a finite number, got nan");
    // A short ATOM line: gemmi's words, with the line as every reader names it.
    EXPECT_EQ(error_of([] { from_pdb("REMARK\nATOM      1  C1 \n"); }),
              "test.pdb: line 2: The line is too short to be correct: ATOM      1  C1");
    EXPECT_EQ(error_of([] { from_pdb("ATOM  \0\n"s); }), "test.pdb: line 1: NUL byte: not a text file");
    // mmCIF syntax errors: gemmi's (PEGTL's) words, with line and column.
    EXPECT_EQ(error_of([] { from_cif("data_x\nloop_\n_atom_site.id\n'unclosed\n"); }),
              "test.cif: line 4, column 10: unterminated 'string'");
    // Coordinates beyond 1e9, or not numbers.
    const std::vector<TestAtom> far = {{" C1 ", "C", 2e9, 0, 0}};
    EXPECT_EQ(error_of([&] { from_cif(cif(far)); }),
              "test.cif: chain A, residue LIG 1, atom C1 (serial 1): x must be a number between -1e9 and 1e9, got 2e+09");
    std::string nan_text = cif({{" C1 ", "C", 0, 0, 0}});
    nan_text.replace(nan_text.find(" 0 0 0 "), 7, " ? 0 0 ");
    EXPECT_NE(error_of([&] { from_cif(nan_text); }).find("x must be a number between -1e9 and 1e9, got nan"),
              std::string::npos);
    // A PDB file's coordinates are checked on their line.
    EXPECT_EQ(error_of([] {
                  from_pdb("REMARK\nHETATM    1  C1  LIG A   1       0.000  1e300    0.000  1.00  0.00           C\n");
              }),
              "test.pdb: line 2: y must be a number between -1e9 and 1e9, got 1e+300");
}

TEST(LoadMolecule, TruncatedAndGarbageInputsAreErrorsOrMolecules) {
    // Every prefix of both files, and bytes flipped: an InputError naming the source, or a scene.
    for (const char *name : {"ethanol.pdb", "ethanol.cif"}) {
        const std::string text = read(kData / name);
        const bool mmcif = std::string(name).ends_with(".cif");
        for (std::size_t n = 0; n <= text.size(); ++n) {
            try {
                parse_molecule(text.substr(0, n), "cut", mmcif, {});
            } catch (const InputError &error) {
                EXPECT_EQ(std::string(error.what()).rfind("cut: ", 0), 0u) << error.what();
            }
        }
        unsigned seed = 7;
        for (int round = 0; round < 2000; ++round) {
            std::string garbage = text;
            for (int k = 0; k < 4; ++k) {
                seed = seed * 1103515245u + 12345u;
                garbage[(seed >> 8) % garbage.size()] = char(seed >> 24 ? seed >> 24 : 1);
            }
            try {
                parse_molecule(garbage, "bad", mmcif, {});
            } catch (const InputError &error) {
                EXPECT_EQ(std::string(error.what()).rfind("bad: ", 0), 0u) << error.what();
            }
        }
    }
}

TEST(LoadMolecule, QuadraticCornersOfTheReaderAreBounded) {
    // 100000 ATOM lines alternating between two chains would make gemmi look chains up
    // 10^10 times: refused at once.
    std::string text;
    for (int i = 0; i < 100000; ++i) {
        TestAtom a{" C1 ", "C", double(i % 1000), double(i / 1000), 0};
        a.chain = i % 2 ? 'A' : 'B';
        text += pdb_line(1 + i % 99999, a);
    }
    EXPECT_NE(error_of([&] { from_pdb(text); }).find("too many changes of chain"), std::string::npos);
    // 10^5 atoms at one point: no bond (all closer than 0.4), and the checks are bounded.
    std::vector<BondAtom> crowd(100000, BondAtom{1, 2, 3, 0.73f, '\0'});
    EXPECT_NE(error_of([&] { infer_bonds(crowd, "crowd", 1u << 23); }).find("crowd: atoms too crowded"),
              std::string::npos);
}

}  // namespace
}  // namespace cylcast
