#include "import/crystal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

// smcif.hpp's writer formats numbers through sprintf.hpp, which warns of Debian's
// stb_sprintf; nothing here writes, and this gives it the C library's snprintf.
#define USE_STD_SNPRINTF
#include <gemmi/cifdoc.hpp>
#include <gemmi/smcif.hpp>
#include <gemmi/symmetry.hpp>

#include "import/elements.h"
#include "util/error.h"

// gemmi reads the cell, the space group's name and the sites (smcif.hpp), applies
// the symmetry and merges images on special positions (small.hpp); the symmetry
// operations a file lists, the checks and the lines messages name, the images beyond
// the cell's faces and the drawing are done here.

namespace cylcast {
namespace {

using gemmi::cif::Block;
using Site = gemmi::SmallStructure::Site;

// Past this many images looked at (sites x cells and their neighbours), the cell is too
// small for its atoms: about a second.
constexpr double kMaxImagesLooked = double(1 << 26);
// Atoms a cubic Angstrom, at most: 5 times diamond's 0.18, so that no cell hides
// millions of atoms within a bond of one another.
constexpr double kMaxDensity = 1.0;
// The cell's edges, linear dark grey.
constexpr glm::vec3 kCellEdgeColor{0.05f, 0.05f, 0.05f};
constexpr Ends kRound{End::round, End::round};
// An atom this near a face of the cells drawn (fractional: 1e-3 of the cell, as files
// give 4 or 5 digits) is on it, and drawn.
constexpr double kOnFace = 1e-3;

std::string show(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", value);
    return text;
}

bool mmcif_atoms(const Block &block) {
    for (const gemmi::cif::Item &item : block.items) {
        if (item.type == gemmi::cif::ItemType::Pair && gemmi::istarts_with(item.pair[0], "_atom_site.")) return true;
        if (item.type == gemmi::cif::ItemType::Loop && !item.loop.tags.empty() &&
            gemmi::istarts_with(item.loop.tags[0], "_atom_site."))
            return true;
    }
    return false;
}

bool fractional_atoms(Block &block) { return block.find_values("_atom_site_fract_x").item() != nullptr; }

// The line an item starts on (a loop's: its loop_), 0 where there is none.
int line_of(Block &block, const std::string &tag) {
    const gemmi::cif::Item *item = block.find_values(tag).item();
    return item ? std::max(item->line_number, 0) : 0;
}

// Whether `value` is one of the line's words (between blanks or quotes).
bool has_word(std::string_view line, const std::string &value) {
    auto edge = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\'' || c == '"'; };
    for (std::size_t at = line.find(value); at != std::string_view::npos; at = line.find(value, at + 1)) {
        const std::size_t after = at + value.size();
        if ((at == 0 || edge(line[at - 1])) && (after == line.size() || edge(line[after]))) return true;
    }
    return false;
}

// The first line from `from` on with the word `value` in it: the row of a loop that
// holds it (gemmi keeps no line for a loop's values).
int line_with(std::string_view text, int from, const std::string &value) {
    int line = 1;
    for (std::size_t start = 0; start < text.size(); ++line) {
        std::size_t end = text.find('\n', start);
        if (end == std::string_view::npos) end = text.size();
        if (line >= from && has_word(text.substr(start, end - start), value)) return line;
        start = end + 1;
    }
    return from;
}

// A file's value as a message shows it: printable ASCII, at most 40 characters.
std::string shown(const std::string &value) {
    std::string text = value.substr(0, 40);
    for (char &c : text)
        if (c < 0x20 || c > 0x7E) c = '?';
    return value.size() > 40 ? text + "..." : text;
}

std::string at_line(const std::string &source, int line) {
    return source + ": line " + std::to_string(line) + ": ";
}

// --- Cell and symmetry -----------------------------------------------------------

void check_cell(const gemmi::UnitCell &cell, Block &block, const std::string &source) {
    if (!cell.is_crystal()) {
        throw InputError(at_line(source, line_of(block, "_atom_site_fract_x")) +
                         "atom sites in fractional coordinates need a cell: _cell_length_a, _b, _c and "
                         "_cell_angle_alpha, _beta, _gamma, numbers");
    }
    const double lengths[3] = {cell.a, cell.b, cell.c}, angles[3] = {cell.alpha, cell.beta, cell.gamma};
    const char *angle_names[3] = {"alpha", "beta", "gamma"};
    for (int k = 0; k < 3; ++k) {
        const std::string length = std::string("_cell_length_") + "abc"[k], angle = std::string("_cell_angle_") + angle_names[k];
        if (!(lengths[k] > 0 && lengths[k] <= kMaxCellLength))
            throw InputError(at_line(source, line_of(block, length)) + length +
                             " must be a length in Angstrom, above 0 and at most 1e5, got " + show(lengths[k]));
        if (!(angles[k] > 0 && angles[k] < 180))
            throw InputError(at_line(source, line_of(block, angle)) + angle +
                             " must be an angle in degrees, above 0 and below 180, got " + show(angles[k]));
    }
    if (!(cell.volume > 0))
        throw InputError(at_line(source, line_of(block, "_cell_angle_alpha")) + "the cell's angles " +
                         show(cell.alpha) + ", " + show(cell.beta) +
                         ", " + show(cell.gamma) + " make no cell (its volume is not above 0)");
}

struct Symmetry {
    std::vector<gemmi::Op> operations;  // the identity among them
    bool known = true;                  // false: none given, the sites taken as they are (P 1)
};

// The operations the file lists, each as it is written: "x,1/2+y,-z".
std::vector<gemmi::Op> listed_operations(Block &block, std::string_view text, const std::string &source) {
    std::vector<gemmi::Op> ops;
    for (const char *tag : {"_space_group_symop_operation_xyz", "_symmetry_equiv_pos_as_xyz"}) {
        gemmi::cif::Column column = block.find_values(tag);
        if (!column) continue;
        const int first = line_of(block, tag);
        if (std::size_t(column.length()) > kMaxSymmetryOperations)
            throw InputError(at_line(source, first) + std::to_string(column.length()) + " symmetry operations (" +
                             tag + "), more than the " + std::to_string(kMaxSymmetryOperations) +
                             " of the largest space group");
        for (const std::string &raw : column) {
            const std::string triplet = gemmi::cif::as_string(raw);
            try {
                ops.push_back(gemmi::parse_triplet(triplet));
            } catch (const std::exception &error) {
                throw InputError(at_line(source, line_with(text, first, raw)) + "symmetry operation '" + shown(triplet) +
                                 "' (" + tag + "): " + error.what());
            }
        }
        return ops;
    }
    return ops;
}

// A group's operations, its centring's included.
std::vector<gemmi::Op> all_of(const gemmi::GroupOps &group) {
    std::vector<gemmi::Op> ops;
    for (const gemmi::Op &op : group) ops.push_back(op);
    return ops;
}

// The Hall symbol's operations, or none where there is no symbol.
std::vector<gemmi::Op> hall_operations(Block &block, const std::string &source) {
    for (const char *tag : {"_space_group_name_Hall", "_symmetry_space_group_name_Hall"}) {
        const std::string *value = block.find_value(tag);
        if (!value || gemmi::cif::is_null(*value)) continue;
        const std::string hall = gemmi::cif::as_string(*value);
        try {
            return all_of(gemmi::symops_from_hall(hall.c_str()));
        } catch (const std::exception &error) {
            throw InputError(at_line(source, line_of(block, tag)) + "Hall symbol '" + shown(hall) + "' (" + tag +
                             "): " + error.what());
        }
    }
    return {};
}

// The space group's name as gemmi knows it, a remark in braces left out ("R 3 c
// {rhombohedral axes}": the cell's angles say which axes).
std::vector<gemmi::Op> named_operations(const gemmi::SmallStructure &st) {
    gemmi::SmallStructure named = st;
    named.spacegroup_hm = named.spacegroup_hm.substr(0, named.spacegroup_hm.find('{'));
    const gemmi::SpaceGroup *group = named.find_spacegroup();
    if (!group) return {};
    return all_of(group->operations());
}

// The operations listed, else the Hall symbol's, else the space group name's, else P 1.
Symmetry symmetry_of(Block &block, const gemmi::SmallStructure &st, std::string_view text, const std::string &source) {
    Symmetry symmetry;
    symmetry.operations = listed_operations(block, text, source);
    if (symmetry.operations.empty()) symmetry.operations = hall_operations(block, source);
    if (symmetry.operations.empty()) symmetry.operations = named_operations(st);
    if (symmetry.operations.empty()) {
        symmetry.operations = {gemmi::Op::identity()};
        symmetry.known = false;
    }
    if (symmetry.operations.size() > kMaxSymmetryOperations)
        throw InputError(source + ": the space group has " + std::to_string(symmetry.operations.size()) +
                         " operations, more than " + std::to_string(kMaxSymmetryOperations));
    return symmetry;
}

void set_images(gemmi::UnitCell &cell, const std::vector<gemmi::Op> &operations) {
    cell.images.clear();
    for (const gemmi::Op &op : operations)
        if (!(op == gemmi::Op::identity()))
            cell.images.push_back(gemmi::Transform{gemmi::rot_as_mat33(op), gemmi::tran_as_vec3(op)});
    cell.cs_count = short(cell.images.size());
}

// --- Sites -----------------------------------------------------------------------

// gemmi's element from the type symbol, or from the label; a label such as "Ow1"
// (water's oxygen) is its first letter's element, as Jmol reads it.
void settle_element(Site &site) {
    if (site.element != gemmi::El::X || site.type_symbol.empty()) return;
    const char first = site.type_symbol[0];
    if (std::isalpha(static_cast<unsigned char>(first)))
        site.element = gemmi::impl::find_single_letter_element(char(first & ~0x20));
}

// Each site's coordinates numbers, checked against the file's own text.
void check_sites(const gemmi::SmallStructure &st, Block &block, std::string_view text, const std::string &source) {
    const int loop = line_of(block, "_atom_site_fract_x");
    gemmi::cif::Table table = block.find("_atom_site_", {"label", "fract_x", "fract_y", "fract_z"});
    if (!table.ok())
        throw InputError(at_line(source, loop) + "_atom_site_fract_x needs _atom_site_label, _atom_site_fract_y "
                         "and _atom_site_fract_z beside it");
    std::size_t r = 0;
    for (auto row : table) {
        const Site &site = st.sites.at(r++);
        for (int axis = 0; axis < 3; ++axis) {
            if (std::isfinite(site.fract.at(axis))) continue;
            throw InputError(at_line(source, line_with(text, loop + 1, row[0])) + "atom site '" +
                             shown(row[0]) + "': _atom_site_fract_" + "xyz"[axis] + " must be a number, got '" +
                             shown(row[1 + axis]) + "'");
        }
    }
}

// A disorder group's atoms bond with those of no other group, as altlocs do.
char altloc_of(const Site &site) {
    return site.disorder_group == 0 ? '\0' : char(1 + unsigned(site.disorder_group) % 127u);
}

float covalent_radius(const Site &site) {
    const float r = site.element.covalent_r();
    return r > 0 ? r : 1.0f;
}

// The unit cell's atoms, in [0, 1) along each axis: every site's images, merged on
// special positions.
std::vector<Site> unit_cell_sites(const gemmi::SmallStructure &st, MoleculeStats &stats, const std::string &source) {
    const double ops = double(st.cell.images.size() + 1);
    if (double(st.sites.size()) * ops * ops > kMaxImagesLooked)
        throw InputError(source + ": " + std::to_string(st.sites.size()) + " atom sites and " + show(ops) +
                         " symmetry operations: too many for the reader to merge their images");
    std::vector<Site> all = st.get_all_unit_cell_sites();
    for (Site &site : all) {
        site.fract = site.fract.wrap_to_unit();
        for (int axis = 0; axis < 3; ++axis)  // -1e-17 wraps to 1.0: that is 0
            if (site.fract.at(axis) >= 1) site.fract.at(axis) = 0;
    }
    if (double(all.size()) > kMaxDensity * st.cell.volume)
        throw InputError(source + ": " + std::to_string(all.size()) + (all.size() == 1 ? " atom" : " atoms") +
                         " in a unit cell of " +
                         show(st.cell.volume) + " cubic Angstrom, more than " + show(kMaxDensity) +
                         " a cubic Angstrom, denser than any crystal: are the cell and the sites right?");
    stats.cell_atoms = all.size();
    stats.merged = st.sites.size() * std::size_t(ops) - all.size();
    return all;
}

// --- Cells and their neighbours ---------------------------------------------------

struct Placed {
    std::vector<BondAtom> atoms;     // those in the cells drawn first, then their images nearby
    std::vector<const Site *> site;  // each one's site
    std::size_t inside = 0;
};

// Where each axis' images are looked for: from cell `lo` to cell `hi` (inclusive),
// those within `margin` (fractional) of the cells drawn kept.
struct Reach {
    int lo[3], hi[3];
    double margin[3];
};

Reach reach_of(const gemmi::UnitCell &cell, const std::vector<Site> &sites, const MoleculeOptions &options,
               const std::string &source) {
    float max_r = 0;
    for (const Site &site : sites) max_r = std::max(max_r, covalent_radius(site));
    const double bond = 2 * double(max_r) + kBondTolerance;
    // The distance between the cell's faces is 1 / |a*| (and b*, c*): a bond spans this
    // many cells at most.
    const double reciprocal[3] = {cell.ar, cell.br, cell.cr};
    Reach reach{};
    double images = double(std::max<std::size_t>(sites.size(), 1));
    for (int k = 0; k < 3; ++k) {
        reach.margin[k] = bond * reciprocal[k];
        const double layers = std::ceil(reach.margin[k]);
        images *= double(options.cells[k]) + 2 * layers;
        if (!(images <= kMaxImagesLooked))
            throw InputError(source + ": the cell is too small for its atoms: finding the bonds across its faces "
                             "would look at more than 2^26 of their images");
        reach.lo[k] = -int(layers);
        reach.hi[k] = options.cells[k] - 1 + int(layers);
    }
    return reach;
}

// Whether an image is near enough to the cells drawn to bond with them, and whether it
// is in them, their far faces included: an atom at a corner is drawn at all 8 corners.
bool within(const gemmi::Fractional &f, const Reach &reach, const std::array<int, 3> &cells, bool &inside) {
    inside = true;
    for (int k = 0; k < 3; ++k) {
        const double v = f.at(k);
        if (v < -reach.margin[k] || v > cells[k] + reach.margin[k]) return false;
        if (v < -kOnFace || v > cells[k] + kOnFace) inside = false;
    }
    return true;
}

void place(Placed &placed, const gemmi::UnitCell &cell, const Site &site, const gemmi::Fractional &f) {
    const gemmi::Position p = cell.orthogonalize(f);
    placed.atoms.push_back({p.x, p.y, p.z, covalent_radius(site), altloc_of(site)});
    placed.site.push_back(&site);
}

// The atoms of the cells drawn, then those of the cells around them near enough to bond.
Placed place_atoms(const gemmi::UnitCell &cell, const std::vector<Site> &sites, const MoleculeOptions &options,
                   const std::string &source) {
    const Reach reach = reach_of(cell, sites, options, source);
    Placed placed;
    std::vector<std::pair<const Site *, gemmi::Fractional>> outside;
    for (int i = reach.lo[0]; i <= reach.hi[0]; ++i)
        for (int j = reach.lo[1]; j <= reach.hi[1]; ++j)
            for (int k = reach.lo[2]; k <= reach.hi[2]; ++k)
                for (const Site &site : sites) {
                    const gemmi::Fractional f = site.fract + gemmi::Fractional(i, j, k);
                    bool inside = false;
                    if (!within(f, reach, options.cells, inside)) continue;
                    if (placed.atoms.size() + outside.size() >= kMaxCrystalAtoms)
                        throw InputError(source + ": the cells drawn and the atoms near them are more than " +
                                         std::to_string(kMaxCrystalAtoms) + " atoms");
                    if (inside) {
                        place(placed, cell, site, f);
                    } else {
                        outside.emplace_back(&site, f);
                    }
                }
    placed.inside = placed.atoms.size();
    for (const auto &[site, f] : outside) place(placed, cell, *site, f);
    return placed;
}

// --- Drawing -----------------------------------------------------------------------

struct Drawing {
    Scene scene;
    std::uint32_t objects = 0;
    std::uint32_t new_object() { return objects++; }
};

glm::vec3 position(const BondAtom &a) { return {float(a.x), float(a.y), float(a.z)}; }

// Bonds within the cells drawn whole, as two halves; a bond across their outer faces
// as its half inside, which the next cell's half meets when the cell is repeated.
void draw_bonds(Drawing &drawing, const Placed &placed, const std::vector<std::pair<std::uint32_t, std::uint32_t>> &bonds,
                const MoleculeOptions &options, MoleculeStats &stats) {
    const bool licorice = options.style == MoleculeStyle::licorice;
    BondedSets sets(licorice ? placed.inside : 0);
    for (const auto &[i, j] : bonds)
        if (licorice && j < placed.inside) sets.join(i, j);
    CylinderDesc half;
    half.radius = stick_radius(options);
    if (options.style != MoleculeStyle::sticks) half.ends = kRound;
    for (const auto &[i, j] : bonds) {
        if (i >= placed.inside) continue;  // both outside (i < j)
        const BondAtom &a = placed.atoms[i], &b = placed.atoms[j];
        const glm::vec3 fa = position(a), fb = position(b);
        const glm::vec3 mid(float((a.x + b.x) / 2), float((a.y + b.y) / 2), float((a.z + b.z) / 2));
        if (fa == mid || fb == mid) continue;  // too short for a float to tell its ends apart
        half.object = sets.object(i, licorice, drawing.objects);
        half.base = fa, half.top = mid, half.color = element_color(int(placed.site[i]->element.elem));
        drawing.scene.cylinders.push_back(half);
        if (j < placed.inside) {
            half.base = fb, half.top = mid, half.color = element_color(int(placed.site[j]->element.elem));
            drawing.scene.cylinders.push_back(half);
        }
        ++stats.bonds;
    }
}

void draw_balls(Drawing &drawing, const Placed &placed, MoleculeStats &stats) {
    CylinderDesc ball;
    ball.ends = kRound;
    for (std::size_t i = 0; i < placed.inside; ++i) {
        const Site &site = *placed.site[i];
        ball.base = ball.top = position(placed.atoms[i]);
        ball.radius = kBallScale * site.element.vdw_r();
        ball.color = element_color(int(site.element.elem));
        drawing.scene.cylinders.push_back(ball);
    }
    stats.spheres = placed.inside;
}

// The lattice's lines through the cells drawn, each the length of the whole row: the
// 12 edges of one cell, and no edge twice where cells meet. One object.
void draw_edges(Drawing &drawing, const gemmi::UnitCell &cell, const MoleculeOptions &options, MoleculeStats &stats) {
    CylinderDesc edge;
    edge.radius = options.bond_radius * kCellEdgeScale;
    if (!(edge.radius > 0)) edge.radius = options.bond_radius;
    edge.ends = kRound;
    edge.color = kCellEdgeColor;
    edge.object = drawing.new_object();
    const std::array<int, 3> &n = options.cells;
    for (int axis = 0; axis < 3; ++axis) {
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        for (int i = 0; i <= n[u]; ++i)
            for (int j = 0; j <= n[v]; ++j) {
                gemmi::Fractional from(0, 0, 0);
                from.at(u) = i, from.at(v) = j;
                gemmi::Fractional to = from;
                to.at(axis) = n[axis];
                const gemmi::Position a = cell.orthogonalize(from), b = cell.orthogonalize(to);
                edge.base = {float(a.x), float(a.y), float(a.z)};
                edge.top = {float(b.x), float(b.y), float(b.z)};
                drawing.scene.cylinders.push_back(edge);
                ++stats.cell_edges;
            }
    }
}

Scene draw(const gemmi::UnitCell &cell, const Placed &placed, const MoleculeOptions &options,
           const std::string &source, MoleculeStats &stats) {
    const auto bonds = infer_bonds(placed.atoms, source, kMaxCylinders / 2);
    const std::array<int, 3> &n = options.cells;
    const std::size_t edges = std::size_t(n[1] + 1) * (n[2] + 1) + std::size_t(n[0] + 1) * (n[2] + 1) +
                              std::size_t(n[0] + 1) * (n[1] + 1);
    if (2 * bonds.size() + placed.inside + edges > kMaxCylinders)
        throw InputError(source + ": " + std::to_string(placed.inside) + " atoms and " + std::to_string(bonds.size()) +
                         " bonds make more than the " + std::to_string(kMaxCylinders) + " cylinders a scene may hold");
    Drawing drawing;
    draw_bonds(drawing, placed, bonds, options, stats);
    if (placed.inside == 0) {
        stats.warnings.push_back(source + ": no atoms to draw: the cell's edges alone");
    } else if (drawing.scene.cylinders.empty()) {
        stats.warnings.push_back(source + ": " + std::to_string(placed.inside) +
                                 (placed.inside == 1 ? " atom" : " atoms") + " and no bonds: drawn as spheres");
        draw_balls(drawing, placed, stats);
    } else if (options.style == MoleculeStyle::ball_and_stick) {
        draw_balls(drawing, placed, stats);
    }
    draw_edges(drawing, cell, options, stats);
    return std::move(drawing.scene);
}

Block &crystal_block(gemmi::cif::Document &doc) {
    for (Block &block : doc.blocks)
        if (fractional_atoms(block)) return block;
    return doc.blocks.at(0);  // is_crystal() found one
}

}  // namespace

bool is_crystal(gemmi::cif::Document &doc) {
    bool fractional = false;
    for (Block &block : doc.blocks) {
        if (mmcif_atoms(block)) return false;
        fractional = fractional || fractional_atoms(block);
    }
    return fractional;
}

Scene parse_crystal(gemmi::cif::Document &doc, std::string_view text, const std::string &source,
                    const MoleculeOptions &options, MoleculeStats &stats) {
    if (options.model != 1)
        throw InputError("--model " + std::to_string(options.model) + " is out of range: " + source +
                         " has 1 model");
    MoleculeOptions resolved = options;
    resolved.style = options.style.value_or(MoleculeStyle::ball_and_stick);
    Block &block = crystal_block(doc);
    gemmi::SmallStructure st = gemmi::make_small_structure_from_block(block);
    check_cell(st.cell, block, source);
    check_sites(st, block, text, source);
    const Symmetry symmetry = symmetry_of(block, st, text, source);
    if (!symmetry.known)
        stats.warnings.push_back(source + ": no symmetry operations and no space group gemmi knows" +
                                 (st.spacegroup_hm.empty() ? "" : " ('" + shown(st.spacegroup_hm) + "')") +
                                 ": the atom sites are drawn as listed (P 1)");
    set_images(st.cell, symmetry.operations);
    for (Site &site : st.sites) settle_element(site);
    if (!options.hydrogens) st.remove_hydrogens();
    stats.models = 1;
    stats.sites = st.sites.size();
    stats.symmetry_operations = st.cell.images.size() + 1;
    const std::vector<Site> sites = unit_cell_sites(st, stats, source);
    const Placed placed = place_atoms(st.cell, sites, resolved, source);
    stats.atoms = placed.inside;
    return draw(st.cell, placed, resolved, source, stats);
}

}  // namespace cylcast
