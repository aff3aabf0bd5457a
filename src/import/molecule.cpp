#include "import/molecule.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <unordered_map>
#include <utility>

#include <gemmi/cif.hpp>
#include <gemmi/mmcif.hpp>
#include <gemmi/model.hpp>
#include <gemmi/pdb.hpp>

#include "import/crystal.h"
#include "import/elements.h"
#include "import/formats.h"
#include "util/error.h"
#include "util/read_file.h"

// gemmi reads the atoms; what it does not read (CONECT) or reads in time that grows
// with the square of some count (chains looked up by name, residues of a chain, models,
// sheets, SSBOND and CISPEP records, struct_conn given by label_ ids) is done here, or
// kept from it: a PDB file reaches gemmi with only its ATOM, HETATM, MODEL, ENDMDL, TER
// and END lines (the others blanked, so its line numbers stay), an mmCIF block with only
// its _atom_site items, and the counts that remain quadratic are bounded first.

namespace cylcast {
namespace {

// gemmi's names of residues and records go through shifts of signed chars, undefined
// for bytes past 127: what it reads must be ASCII, as PDB and mmCIF files are.
void check_ascii(std::string_view text, const std::string &source, const std::string &where) {
    for (char c : text) {
        if ((c & 0x80) == 0) continue;
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02X", unsigned(static_cast<unsigned char>(c)));
        throw InputError(source + ": " + where + ": byte " + hex + " is not ASCII, which atom records must be");
    }
}

void check_ascii(const gemmi::cif::Block &block, const std::string &source) {
    for (const gemmi::cif::Item &item : block.items) {
        if (item.type == gemmi::cif::ItemType::Pair) {
            for (const std::string &value : item.pair) check_ascii(value, source, item.pair[0]);
        } else if (item.type == gemmi::cif::ItemType::Loop) {
            for (const std::string &value : item.loop.values) check_ascii(value, source, "the _atom_site loop");
        }
    }
}


constexpr const char *kLimitText = "the 2 GiB a molecule file may be";
// Models a file may have: gemmi finds each by name among those before it.
constexpr std::size_t kMaxModels = 10000;
// gemmi's cost in name comparisons of chains (PDB) or residues (mmCIF) looked up in a
// list: at most this many, about a second.
constexpr std::uint64_t kMaxLookups = 1000000000;

std::string show(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", value);
    return text;
}

// The line (and column) gemmi names, in the words of every other reader's messages:
// its PDB reader's "Problem in line 2: ", its CIF parser's "4:10: ".
std::string line_words(std::string message) {
    constexpr std::string_view kProblem = "Problem in line ";
    if (message.rfind(kProblem, 0) == 0) return "line " + message.substr(kProblem.size());
    std::size_t line_end = 0, column_end = 0;
    while (line_end < message.size() && std::isdigit(static_cast<unsigned char>(message[line_end]))) ++line_end;
    if (line_end == 0 || line_end >= message.size() || message[line_end] != ':') return message;
    column_end = line_end + 1;
    while (column_end < message.size() && std::isdigit(static_cast<unsigned char>(message[column_end]))) ++column_end;
    if (column_end == line_end + 1 || message.compare(column_end, 2, ": ") != 0) return message;
    return "line " + message.substr(0, line_end) + ", column " +
           message.substr(line_end + 1, column_end - line_end - 1) + message.substr(column_end);
}

// gemmi's message on one line, without a second copy of the source's name.
std::string gemmi_message(const std::string &source, const char *what) {
    std::string message = what;
    if (message.rfind(source + ":", 0) == 0) message.erase(0, source.size() + 1);
    for (char &c : message)
        if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    while (!message.empty() && message.back() == ' ') message.pop_back();
    while (!message.empty() && message.front() == ' ') message.erase(0, 1);
    if (message.size() > 300) message = message.substr(0, 300) + "...";
    return source + ": " + line_words(message);
}

void check_options(const MoleculeOptions &options) {
    const float r = options.bond_radius;
    if (!std::isfinite(r)) throw InputError("--bond-radius must be a finite number, got " + show(r));
    if (!(r > 0)) throw InputError("--bond-radius must be > 0, got " + show(r));
    if (r > kMaxCoordinate) throw InputError("--bond-radius must be at most 1e9, got " + show(r));
    if (options.model < 1) throw InputError("--model must be >= 1, got " + std::to_string(options.model));
    const std::array<int, 3> &n = options.cells;
    if (std::any_of(n.begin(), n.end(), [](int k) { return k < 1 || k > kMaxCells; }))
        throw InputError("--cells must be A,B,C, three whole numbers from 1 to " + std::to_string(kMaxCells) +
                         ", got " + std::to_string(n[0]) + "," + std::to_string(n[1]) + "," +
                         std::to_string(n[2]));
}

// --cells is a crystal's alone: a molecule given it is told so, not drawn once.
void check_not_repeated(const MoleculeOptions &options, const std::string &source) {
    if (options.cells != std::array<int, 3>{1, 1, 1})
        throw InputError("--cells repeats a crystal's unit cell; " + source +
                         " is a molecule, not a crystal (coreCIF, with _atom_site_fract_x)");
}

// --- PDB ------------------------------------------------------------------------

struct PdbText {
    std::string for_gemmi;                   // the text with only the lines gemmi reads
    std::vector<std::pair<int, int>> conect;  // serial pairs, in file order
};

// Whether columns 73-80 of an atom record hold what old PDB files put there (an ID
// code and a serial number, "1HPV 186") rather than an element (77-78: letters,
// right-justified, or blank) and a charge (79-80: a digit and a sign, or blank). Such
// a record is read up to column 72, as PyMOL and VMD read it: the element then comes
// from the atom's name.
bool old_columns(std::string_view line) {
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.size() <= 72) return false;
    auto at = [&](std::size_t i) { return i < line.size() ? line[i] : ' '; };
    auto letter_or_blank = [](char c) { return c == ' ' || (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); };
    auto digit = [](char c) { return c >= '0' && c <= '9'; };
    auto sign = [](char c) { return c == '+' || c == '-'; };
    const char q0 = at(78), q1 = at(79);
    const bool element = letter_or_blank(at(76)) && letter_or_blank(at(77));
    const bool charge = (q0 == ' ' && q1 == ' ') || (digit(q0) && sign(q1)) || (sign(q0) && digit(q1));
    return !(element && charge);
}

// Columns 31-54, read as gemmi reads them, checked here where the line is known.
void check_coordinates(std::string_view line, const std::string &source, std::size_t line_number) {
    char columns[55];
    std::memset(columns, ' ', sizeof columns);
    std::memcpy(columns, line.data(), std::min<std::size_t>(line.size(), 54));
    columns[54] = '\0';
    for (int axis = 0; axis < 3; ++axis) {
        const double v = gemmi::pdb_impl::read_double(columns + 30 + 8 * axis, 8);
        if (!(std::abs(v) <= kMaxCoordinate))
            throw InputError(source + ": line " + std::to_string(line_number) + ": " + "xyz"[axis] +
                             " must be a number between -1e9 and 1e9, got " + show(v));
    }
}

PdbText scan_pdb(std::string_view text, const std::string &source) {
    using gemmi::pdb_impl::is_record_type;
    using gemmi::pdb_impl::is_record_type3;
    PdbText out;
    out.for_gemmi.reserve(text.size());
    std::size_t models = 0;
    bool in_model = false;  // MODEL seen, ENDMDL not yet
    bool have_chain = false;
    char chain[2] = {0, 0};
    std::uint64_t chains_in_model = 0, lookups = 0;
    std::size_t line_number = 0;
    for (std::size_t start = 0; start < text.size();) {
        std::size_t end = text.find('\n', start);
        const std::size_t next = end == std::string_view::npos ? text.size() : end + 1;
        if (end == std::string_view::npos) end = text.size();
        const std::string_view line = text.substr(start, end - start);
        ++line_number;
        char head[8] = {0};
        std::memcpy(head, line.data(), std::min<std::size_t>(line.size(), 4));
        // gemmi shifts signed chars: only ASCII may reach it (a PDB file is ASCII).
        const bool ascii_head = std::all_of(head, head + 4, [](char c) { return (c & 0x80) == 0; });
        const bool atom = ascii_head && (is_record_type(head, "ATOM") || is_record_type(head, "HETATM"));
        const bool keep = atom || (ascii_head && (is_record_type(head, "MODEL") || is_record_type(head, "ENDMDL") ||
                                                  is_record_type3(head, "TER") || is_record_type3(head, "END")));
        if (keep) check_ascii(line, source, "line " + std::to_string(line_number));
        if (atom) check_coordinates(line, source, line_number);
        if (atom && old_columns(line)) {
            out.for_gemmi.append(line.substr(0, 72));
            out.for_gemmi.push_back('\n');
        } else if (keep) {
            out.for_gemmi.append(text.substr(start, next - start));
        } else {
            out.for_gemmi.push_back('\n');
        }
        if (!ascii_head) {
            // no record cylcast or gemmi reads
        } else if (atom) {
            const char c0 = line.size() > 20 ? line[20] : ' ', c1 = line.size() > 21 ? line[21] : ' ';
            if (!in_model && !have_chain) {  // at the start, or after ENDMDL without MODEL: a new model
                if (++models > kMaxModels)
                    throw InputError(source + ": line " + std::to_string(line_number) + ": more than " +
                                     std::to_string(kMaxModels) + " models");
                chains_in_model = 0;
            }
            if (!have_chain || c0 != chain[0] || c1 != chain[1]) {
                lookups += ++chains_in_model;
                chain[0] = c0, chain[1] = c1;
                have_chain = true;
            }
        } else if (is_record_type(head, "MODEL")) {
            if (++models > kMaxModels)
                throw InputError(source + ": line " + std::to_string(line_number) + ": more than " +
                                 std::to_string(kMaxModels) + " models");
            in_model = true, have_chain = false, chains_in_model = 0;
        } else if (is_record_type(head, "ENDMDL")) {
            in_model = false, have_chain = false;
        } else if (is_record_type(head, "CONECT")) {
            // Columns 7-11 the atom, 12-16, 17-21, 22-26 and 27-31 those bonded to it;
            // what follows in old files (hydrogen bonds, salt bridges) is not read.
            char fields[32];
            std::memset(fields, ' ', sizeof fields);
            std::memcpy(fields, line.data(), std::min<std::size_t>(line.size(), 31));
            fields[31] = '\0';
            auto serial = [&](int column) -> int {
                for (int k = column; k < column + 5; ++k)
                    if (fields[k] != ' ') return gemmi::pdb_impl::read_serial(fields + column);
                return 0;
            };
            const int from = serial(6);
            if (from != 0)
                for (int column : {11, 16, 21, 26})
                    if (int to = serial(column); to != 0) out.conect.emplace_back(from, to);
        } else if (is_record_type3(head, "END")) {
            break;
        }
        if (lookups > kMaxLookups)
            throw InputError(source + ": line " + std::to_string(line_number) +
                             ": too many changes of chain in one model for the reader (at most about 44000)");
        start = next;
    }
    return out;
}

// --- mmCIF ----------------------------------------------------------------------

bool starts_with_nocase(const std::string &text, const char *prefix) {
    const std::size_t n = std::strlen(prefix);
    if (text.size() < n) return false;
    for (std::size_t i = 0; i < n; ++i)
        if (std::tolower(static_cast<unsigned char>(text[i])) != prefix[i]) return false;
    return true;
}

bool item_in(const gemmi::cif::Item &item, const char *prefix) {
    if (item.type == gemmi::cif::ItemType::Pair) return starts_with_nocase(item.pair[0], prefix);
    if (item.type == gemmi::cif::ItemType::Loop)
        return !item.loop.tags.empty() && starts_with_nocase(item.loop.tags[0], prefix);
    return false;
}

// The block with the coordinates (the first with _atom_site, else the first), cut to
// the items under `prefix`.
gemmi::cif::Block items_of(gemmi::cif::Document &doc, const char *prefix) {
    gemmi::cif::Block *chosen = nullptr;
    for (gemmi::cif::Block &block : doc.blocks) {
        for (const gemmi::cif::Item &item : block.items)
            if (item_in(item, "_atom_site.")) {
                chosen = &block;
                break;
            }
        if (chosen != nullptr) break;
    }
    if (chosen == nullptr && !doc.blocks.empty()) chosen = &doc.blocks[0];
    gemmi::cif::Block out;
    if (chosen == nullptr) return out;
    out.name = chosen->name;
    for (gemmi::cif::Item &item : chosen->items)
        if (item_in(item, prefix)) out.items.push_back(std::move(item));
    return out;
}

// gemmi finds each new model among the models before it, and each new residue among
// its chain's residues: bounds those counts before it starts.
void check_atom_site(gemmi::cif::Block &block, const std::string &source) {
    enum { kId, kModel, kAuthAsym, kLabelAsym, kAuthComp, kLabelComp, kSeq, kIns };
    gemmi::cif::Table table =
        block.find("_atom_site.", {"id", "?pdbx_PDB_model_num", "?auth_asym_id", "?label_asym_id", "?auth_comp_id",
                                   "?label_comp_id", "?auth_seq_id", "?pdbx_PDB_ins_code"});
    if (!table.ok()) return;
    const int asym = table.has_column(kAuthAsym) ? kAuthAsym : kLabelAsym;
    const int comp = table.has_column(kAuthComp) ? kAuthComp : kLabelComp;
    auto value = [](gemmi::cif::Table::Row &row, int i) -> const std::string * {
        return row.has(i) ? &row[i] : nullptr;
    };
    auto same = [](const std::string *a, const std::string *b) { return a == b || (a && b && *a == *b); };
    const std::string *model = nullptr, *chain = nullptr, *res[3] = {nullptr, nullptr, nullptr};
    std::size_t model_changes = 0;
    std::uint64_t residues = 0, lookups = 0;
    bool first = true;
    for (auto row : table) {
        const std::string *m = value(row, kModel), *c = value(row, asym);
        const std::string *r[3] = {value(row, comp), value(row, kSeq), value(row, kIns)};
        if (first || !same(m, model)) {
            if (++model_changes > kMaxModels)
                throw InputError(source + ": _atom_site: more than " + std::to_string(kMaxModels) + " models");
        }
        if (first || !same(m, model) || !same(c, chain)) residues = 0;
        if (first || residues == 0 || !same(r[0], res[0]) || !same(r[1], res[1]) || !same(r[2], res[2])) {
            lookups += residues++;
            if (lookups > kMaxLookups)
                throw InputError(source + ": _atom_site: too many residues in one chain for the reader (at most about 44000 in a row)");
        }
        model = m, chain = c, res[0] = r[0], res[1] = r[1], res[2] = r[2];
        first = false;
    }
}

// --- Atoms ----------------------------------------------------------------------

struct Kept {
    const gemmi::Chain *chain;
    const gemmi::Residue *residue;
    const gemmi::Atom *atom;
};

std::string describe(const Kept &k) {
    return "chain " + k.chain->name + ", residue " + k.residue->name + " " + k.residue->seqid.str() + ", atom " +
           k.atom->name + " (serial " + std::to_string(k.atom->serial) + ")";
}

std::vector<Kept> keep_atoms(const gemmi::Model &model, const MoleculeOptions &options, const std::string &source) {
    std::vector<Kept> kept;
    for (const gemmi::Chain &chain : model.chains) {
        const gemmi::Residue *previous = nullptr;
        char chosen = '\0';  // the altloc kept in this group of residues (one sequence id)
        for (const gemmi::Residue &residue : chain.residues) {
            if (previous == nullptr || !(previous->seqid == residue.seqid)) chosen = '\0';
            previous = &residue;
            const bool water = residue.is_water();
            for (const gemmi::Atom &atom : residue.atoms) {
                if (atom.altloc != '\0') {
                    if (chosen == '\0') chosen = atom.altloc;
                    if (atom.altloc != chosen) continue;
                }
                if (!options.waters && water) continue;
                if (!options.hydrogens && atom.is_hydrogen()) continue;
                const Kept k{&chain, &residue, &atom};
                const double xyz[3] = {atom.pos.x, atom.pos.y, atom.pos.z};
                for (int axis = 0; axis < 3; ++axis)
                    if (!(std::abs(xyz[axis]) <= kMaxCoordinate))
                        throw InputError(source + ": " + describe(k) + ": " + "xyz"[axis] +
                                         " must be a number between -1e9 and 1e9, got " + show(xyz[axis]));
                kept.push_back(k);
            }
        }
    }
    if (kept.size() > UINT32_MAX) throw InputError(source + ": more than 2^32 atoms");
    return kept;
}

using Bond = std::pair<std::uint32_t, std::uint32_t>;

void add_bond(std::vector<Bond> &bonds, std::uint32_t a, std::uint32_t b) {
    if (a != b) bonds.emplace_back(std::min(a, b), std::max(a, b));
}

std::vector<Bond> conect_bonds(const std::vector<Kept> &kept, const std::vector<std::pair<int, int>> &conect) {
    std::vector<Bond> bonds;
    if (conect.empty()) return bonds;
    std::unordered_map<int, std::uint32_t> by_serial;
    by_serial.reserve(kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) by_serial.try_emplace(kept[i].atom->serial, std::uint32_t(i));
    for (const auto &[from, to] : conect) {
        auto a = by_serial.find(from), b = by_serial.find(to);
        if (a != by_serial.end() && b != by_serial.end()) add_bond(bonds, a->second, b->second);
    }
    return bonds;
}

// struct_conn's bonds (covalent, disulfide, metal coordination; not hydrogen bonds,
// not bonds to a symmetry mate), found by the ids gemmi gives the atoms.
std::vector<Bond> struct_conn_bonds(const std::vector<Kept> &kept, gemmi::cif::Block &block) {
    std::vector<Bond> bonds;
    enum { kId, kType, kAuthAsym, kLabelAsym = 4, kComp = 6, kAtom = 8, kAlt = 10, kAuthSeq = 12, kLabelSeq = 14,
           kIns = 16, kSym = 18 };
    gemmi::cif::Table table = block.find(
        "_struct_conn.", {"id", "?conn_type_id", "?ptnr1_auth_asym_id", "?ptnr2_auth_asym_id", "?ptnr1_label_asym_id",
                          "?ptnr2_label_asym_id", "?ptnr1_label_comp_id", "?ptnr2_label_comp_id",
                          "?ptnr1_label_atom_id", "?ptnr2_label_atom_id", "?pdbx_ptnr1_label_alt_id",
                          "?pdbx_ptnr2_label_alt_id", "?ptnr1_auth_seq_id", "?ptnr2_auth_seq_id",
                          "?ptnr1_label_seq_id", "?ptnr2_label_seq_id", "?pdbx_ptnr1_PDB_ins_code",
                          "?pdbx_ptnr2_PDB_ins_code", "?ptnr1_symmetry", "?ptnr2_symmetry"});
    if (!table.ok() || table.length() == 0) return bonds;
    const char sep = '\x1f';
    auto key = [&](char kind, const std::string &chain, int seq, char icode, const std::string &comp,
                   const std::string &atom) {
        std::string k(1, kind);
        k += chain, k += sep, k += std::to_string(seq), k += sep, k += icode, k += sep, k += comp, k += sep,
            k += atom;
        return k;
    };
    std::unordered_map<std::string, std::uint32_t> atoms;
    atoms.reserve(2 * kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) {
        const Kept &k = kept[i];
        if (k.residue->seqid.num.has_value())
            atoms.try_emplace(key('A', k.chain->name, k.residue->seqid.num.value, k.residue->seqid.icode,
                                  k.residue->name, k.atom->name),
                              std::uint32_t(i));
        if (k.residue->label_seq.has_value())
            atoms.try_emplace(key('L', k.residue->subchain, k.residue->label_seq.value, ' ', k.residue->name,
                                  k.atom->name),
                              std::uint32_t(i));
    }
    for (auto row : table) {
        if (row.has2(kType) && starts_with_nocase(row.str(kType), "hydrog")) continue;
        if (row.has2(kSym) && row.has2(kSym + 1) && row.str(kSym) != row.str(kSym + 1)) continue;
        std::uint32_t ends[2];
        bool found = true;
        for (int p = 0; p < 2 && found; ++p) {
            const std::string comp = row.has(kComp + p) ? row.str(kComp + p) : "";
            const std::string atom = row.has(kAtom + p) ? row.str(kAtom + p) : "";
            std::string k;
            if (row.has2(kAuthAsym + p) && row.has2(kAuthSeq + p)) {
                const gemmi::SeqId seq = gemmi::impl::make_seqid(row.str(kAuthSeq + p), row.ptr_at(kIns + p));
                if (!seq.num.has_value()) {
                    found = false;
                    break;
                }
                k = key('A', row.str(kAuthAsym + p), seq.num.value, seq.icode, comp, atom);
            } else if (row.has2(kLabelAsym + p) && row.has2(kLabelSeq + p)) {
                k = key('L', row.str(kLabelAsym + p), gemmi::cif::as_int(row[kLabelSeq + p]), ' ', comp, atom);
            } else {
                found = false;
                break;
            }
            auto it = atoms.find(k);
            if (it == atoms.end()) {
                found = false;
                break;
            }
            const char alt = row.has2(kAlt + p) ? gemmi::cif::as_char(row[kAlt + p], '\0') : '\0';
            const char kept_alt = kept[it->second].atom->altloc;
            if (alt != '\0' && kept_alt != '\0' && alt != kept_alt) found = false;
            ends[p] = it->second;
        }
        if (found) add_bond(bonds, ends[0], ends[1]);
    }
    return bonds;
}

// --- Grid -----------------------------------------------------------------------

struct Cell {
    std::int64_t x, y, z;
    bool operator==(const Cell &o) const { return x == o.x && y == o.y && z == o.z; }
};

std::uint64_t hash(const Cell &c) {
    std::uint64_t h = std::uint64_t(c.x) * 0x9E3779B97F4A7C15ull;
    h ^= std::uint64_t(c.y) * 0xC2B2AE3D27D4EB4Full;
    h ^= std::uint64_t(c.z) * 0x165667B19E3779F9ull;
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 29;
    return h;
}

}  // namespace

std::vector<Bond> infer_bonds(const std::vector<BondAtom> &atoms, const std::string &source, std::size_t max_bonds) {
    std::vector<Bond> bonds;
    const std::size_t n = atoms.size();
    if (n < 2) return bonds;
    double max_r = 0;
    for (const BondAtom &a : atoms) max_r = std::max(max_r, double(a.covalent_radius));
    const double size = 2 * max_r + kBondTolerance;  // the longest bond: no bond spans more than one cell

    // Each atom's cell. A dense grid over the atoms' box when it has at most 4 cells per
    // atom (any real structure); else a hash table of the cells that hold atoms (a few
    // atoms 10^8 A apart). Either way: `cells` lists the cells that hold atoms, `start`
    // their ranges in `order`, the atoms sorted by cell (stable: file order within one).
    auto cell_at = [&](std::size_t i) {
        return Cell{std::int64_t(std::floor(atoms[i].x / size)), std::int64_t(std::floor(atoms[i].y / size)),
                    std::int64_t(std::floor(atoms[i].z / size))};
    };
    Cell lo{INT64_MAX, INT64_MAX, INT64_MAX}, hi{INT64_MIN, INT64_MIN, INT64_MIN};
    for (std::size_t i = 0; i < n; ++i) {
        const Cell c = cell_at(i);
        lo = {std::min(lo.x, c.x), std::min(lo.y, c.y), std::min(lo.z, c.z)};
        hi = {std::max(hi.x, c.x), std::max(hi.y, c.y), std::max(hi.z, c.z)};
    }
    const std::int64_t nx = hi.x - lo.x + 1, ny = hi.y - lo.y + 1, nz = hi.z - lo.z + 1;
    const bool dense = double(nx) * double(ny) * double(nz) <= 4.0 * double(n) + 1024;
    std::vector<Cell> cells;
    std::vector<std::uint32_t> cell_of(n);
    std::vector<std::int32_t> slots;  // hashed: slot -> cell, or -1
    std::vector<std::uint32_t> dense_cell;  // dense: linear index -> cell + 1, or 0
    std::size_t mask = 0;
    auto linear = [&](const Cell &c) { return std::size_t(((c.x - lo.x) * ny + (c.y - lo.y)) * nz + (c.z - lo.z)); };
    auto slot_of = [&](const Cell &c) -> std::size_t {
        std::size_t s = hash(c) & mask;
        while (slots[s] >= 0 && !(cells[slots[s]] == c)) s = (s + 1) & mask;
        return s;
    };
    if (dense) {
        dense_cell.assign(std::size_t(nx * ny * nz), 0);
        for (std::size_t i = 0; i < n; ++i) dense_cell[linear(cell_at(i))] = 1;
        for (std::size_t k = 0; k < dense_cell.size(); ++k)
            if (dense_cell[k] != 0) {
                const std::int64_t z = std::int64_t(k) % nz, y = std::int64_t(k) / nz % ny, x = std::int64_t(k) / nz / ny;
                cells.push_back({x + lo.x, y + lo.y, z + lo.z});
                dense_cell[k] = std::uint32_t(cells.size());
            }
        for (std::size_t i = 0; i < n; ++i) cell_of[i] = dense_cell[linear(cell_at(i))] - 1;
    } else {
        std::size_t capacity = 16;
        while (capacity < 2 * n) capacity *= 2;
        mask = capacity - 1;
        slots.assign(capacity, -1);
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t s = slot_of(cell_at(i));
            if (slots[s] < 0) {
                slots[s] = std::int32_t(cells.size());
                cells.push_back(cell_at(i));
            }
            cell_of[i] = std::uint32_t(slots[s]);
        }
    }
    // The cell's index in `cells`, or -1 when no atom is in it.
    auto find_cell = [&](const Cell &c) -> std::int64_t {
        if (dense) {
            if (c.x < lo.x || c.x > hi.x || c.y < lo.y || c.y > hi.y || c.z < lo.z || c.z > hi.z) return -1;
            return std::int64_t(dense_cell[linear(c)]) - 1;
        }
        return slots[slot_of(c)];
    };
    std::vector<std::uint32_t> start(cells.size() + 1, 0), order(n);
    for (std::uint32_t c : cell_of) ++start[c + 1];
    for (std::size_t c = 0; c < cells.size(); ++c) start[c + 1] += start[c];
    {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t i = 0; i < n; ++i) order[fill[cell_of[i]]++] = std::uint32_t(i);
    }

    const std::uint64_t budget = 1024 * std::uint64_t(n) + (std::uint64_t(1) << 26);
    std::uint64_t checks = 0;
    auto charge = [&](std::uint64_t count) {
        checks += count;
        if (checks > budget)
            throw InputError(source + ": atoms too crowded to find their bonds (more than " +
                             std::to_string(budget) + " distance checks for " + std::to_string(n) +
                             " atoms): are the coordinates right?");
    };
    // The atoms in cell order, compact: the inner loop reads them in sequence.
    struct Packed {
        double x, y, z, r;
        std::uint32_t index;
        char altloc;
    };
    std::vector<Packed> packed(n);
    for (std::size_t p = 0; p < n; ++p) {
        const BondAtom &a = atoms[order[p]];
        packed[p] = {a.x, a.y, a.z, double(a.covalent_radius), order[p], a.altloc};
    }
    const double reach = 2 * max_r + kBondTolerance;
    const double far2 = reach * reach * (1 + 1e-9);                       // beyond any bond: no sqrt needed
    const double near2 = kMinBondLength * kMinBondLength * (1 - 1e-9);  // below any bond
    std::vector<std::uint64_t> found;
    found.reserve(std::min<std::size_t>(2 * n, max_bonds + 1));  // a real structure has about 1 bond per atom
    auto test = [&](const Packed &a, const Packed &b) {
        const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 > far2 || d2 < near2) return;
        if (a.altloc != '\0' && b.altloc != '\0' && a.altloc != b.altloc) return;
        const double d = std::sqrt(d2);
        if (d >= kMinBondLength && d <= a.r + b.r + kBondTolerance) {
            const std::uint32_t i = std::min(a.index, b.index), j = std::max(a.index, b.index);
            found.push_back(std::uint64_t(i) << 32 | j);
            if (found.size() > max_bonds)
                throw InputError(source + ": more than " + std::to_string(max_bonds) +
                                 " bonds, more than a scene may hold (two cylinders each, at most " +
                                 std::to_string(kMaxCylinders) + ")");
        }
    };
    static constexpr int kForward[13][3] = {{1, -1, -1}, {1, -1, 0}, {1, -1, 1}, {1, 0, -1}, {1, 0, 0},
                                            {1, 0, 1},   {1, 1, -1}, {1, 1, 0},  {1, 1, 1},  {0, 1, -1},
                                            {0, 1, 0},   {0, 1, 1},  {0, 0, 1}};
    for (std::size_t c = 0; c < cells.size(); ++c) {
        const std::uint32_t a0 = start[c], a1 = start[c + 1];
        const std::uint64_t na = a1 - a0;
        charge(na * (na - 1) / 2);
        for (std::uint32_t p = a0; p < a1; ++p)
            for (std::uint32_t q = p + 1; q < a1; ++q) test(packed[p], packed[q]);
        for (const auto &o : kForward) {
            const std::int64_t other = find_cell({cells[c].x + o[0], cells[c].y + o[1], cells[c].z + o[2]});
            if (other < 0) continue;
            const std::uint32_t b0 = start[other], b1 = start[other + 1];
            charge(na * (b1 - b0));
            for (std::uint32_t p = a0; p < a1; ++p)
                for (std::uint32_t q = b0; q < b1; ++q) test(packed[p], packed[q]);
        }
    }
    std::sort(found.begin(), found.end());
    bonds.reserve(found.size());
    for (std::uint64_t key : found) bonds.emplace_back(std::uint32_t(key >> 32), std::uint32_t(key));
    return bonds;
}

// Ball-and-stick's are thinner, unless that rounds a tiny radius to 0.
float stick_radius(const MoleculeOptions &options) {
    if (options.style != MoleculeStyle::ball_and_stick) return options.bond_radius;
    const float thin = options.bond_radius * kThinStickScale;
    return thin > 0 ? thin : options.bond_radius;
}

BondedSets::BondedSets(std::size_t atoms) : parent_(atoms), object_(atoms, kOwnObject) {
    for (std::size_t i = 0; i < atoms; ++i) parent_[i] = std::uint32_t(i);
}

std::uint32_t BondedSets::root(std::uint32_t a) {
    while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
    return a;
}

void BondedSets::join(std::uint32_t a, std::uint32_t b) {
    a = root(a), b = root(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
}

std::uint32_t BondedSets::object(std::uint32_t a, bool licorice, std::uint32_t &objects) {
    if (!licorice) return objects++;
    std::uint32_t &object = object_[root(a)];
    if (object == kOwnObject) object = objects++;
    return object;
}

namespace {

// The cylinders so far, and the objects numbered from 0 in the order they are first drawn.
struct Drawing {
    Scene scene;
    std::uint32_t objects = 0;
    std::uint32_t new_object() { return objects++; }
};

constexpr Ends kRound{End::round, End::round};

glm::vec3 position(const Kept &k) {
    return {float(k.atom->pos.x), float(k.atom->pos.y), float(k.atom->pos.z)};
}

glm::vec3 color(const Kept &k) { return element_color(int(k.atom->element.elem)); }

void check_room(const Drawing &drawing, std::size_t more, const std::string &what, const std::string &source) {
    if (drawing.scene.cylinders.size() + more > kMaxCylinders)
        throw InputError(source + ": " + what + " make " + std::to_string(drawing.scene.cylinders.size() + more) +
                         " cylinders, more than the " + std::to_string(kMaxCylinders) + " a scene may hold");
}

// Each bond two halves, from each atom to the midpoint. Sticks are the bond's object;
// licorice's, round at both ends, are one object for each set of bonded atoms, so
// that an outline sees one surface.
void draw_bonds(Drawing &drawing, const std::vector<Kept> &kept, const std::vector<Bond> &bonds,
                const MoleculeOptions &options, std::vector<bool> &bonded, MoleculeStats &stats) {
    const bool licorice = options.style == MoleculeStyle::licorice;
    BondedSets sets(licorice ? kept.size() : 0);
    for (const auto &[i, j] : bonds) {
        bonded[i] = bonded[j] = true;
        if (licorice) sets.join(i, j);
    }
    CylinderDesc half;
    half.radius = stick_radius(options);
    if (options.style != MoleculeStyle::sticks) half.ends = kRound;
    drawing.scene.cylinders.reserve(2 * bonds.size());
    for (const auto &[i, j] : bonds) {
        const gemmi::Position &a = kept[i].atom->pos, &b = kept[j].atom->pos;
        const glm::vec3 fa = position(kept[i]), fb = position(kept[j]);
        const glm::vec3 mid(float((a.x + b.x) / 2), float((a.y + b.y) / 2), float((a.z + b.z) / 2));
        if (fa == mid || fb == mid) continue;  // too short for a float to tell its ends apart
        half.object = sets.object(i, licorice, drawing.objects);
        half.base = fa, half.top = mid, half.color = color(kept[i]);
        drawing.scene.cylinders.push_back(half);
        half.base = fb, half.top = mid, half.color = color(kept[j]);
        drawing.scene.cylinders.push_back(half);
        ++stats.bonds;
    }
}

bool alpha_carbon(const Kept &k) { return k.atom->name == "CA" && k.atom->element.elem == gemmi::El::C; }

// Chains of C-alpha atoms alone, as PyMOL and VMD draw them: consecutive C-alpha atoms
// of a chain, neither bonded, joined within kTraceReach; a chain one object.
void draw_trace(Drawing &drawing, const std::vector<Kept> &kept, const std::vector<bool> &bonded,
                const MoleculeOptions &options, const std::string &source, MoleculeStats &stats) {
    const gemmi::Chain *chain = nullptr;
    std::size_t previous = SIZE_MAX;
    std::uint32_t object = kOwnObject;
    CylinderDesc link;
    link.radius = stick_radius(options);
    link.ends = kRound;
    for (std::size_t i = 0; i < kept.size(); ++i) {
        if (kept[i].chain != chain) chain = kept[i].chain, previous = SIZE_MAX, object = kOwnObject;
        if (!alpha_carbon(kept[i])) continue;
        const std::size_t p = std::exchange(previous, i);
        if (p == SIZE_MAX || bonded[p] || bonded[i] || kept[p].atom->pos.dist(kept[i].atom->pos) > kTraceReach)
            continue;
        link.base = position(kept[p]), link.top = position(kept[i]);
        if (link.base == link.top) continue;
        check_room(drawing, 1, "the C-alpha trace's links", source);
        if (object == kOwnObject) object = drawing.new_object();
        link.object = object;
        link.color = color(kept[p]);
        drawing.scene.cylinders.push_back(link);
        ++stats.trace;
    }
}

// A ball at every atom, each a surface of its own.
void draw_balls(Drawing &drawing, const std::vector<Kept> &kept, const std::string &source, MoleculeStats &stats) {
    check_room(drawing, kept.size(), std::to_string(kept.size()) + " balls and " + std::to_string(stats.bonds) +
                                         " bonds", source);
    CylinderDesc ball;
    ball.ends = kRound;
    for (const Kept &k : kept) {
        ball.base = ball.top = position(k);
        ball.radius = kBallScale * k.atom->element.vdw_r();
        ball.color = color(k);
        drawing.scene.cylinders.push_back(ball);
    }
    stats.spheres = kept.size();
}

Scene draw(const std::vector<Kept> &kept, std::vector<Bond> bonds, const MoleculeOptions &options,
           const std::string &source, MoleculeStats &stats) {
    std::sort(bonds.begin(), bonds.end());
    bonds.erase(std::unique(bonds.begin(), bonds.end()), bonds.end());
    if (bonds.size() > kMaxCylinders / 2)
        throw InputError(source + ": " + std::to_string(bonds.size()) + " bonds make " +
                         std::to_string(2 * bonds.size()) + " cylinders, more than the " +
                         std::to_string(kMaxCylinders) + " a scene may hold");
    Drawing drawing;
    std::vector<bool> bonded(kept.size(), false);
    draw_bonds(drawing, kept, bonds, options, bonded, stats);
    draw_trace(drawing, kept, bonded, options, source, stats);
    if (kept.empty()) {
        stats.warnings.push_back(source + ": no atoms to draw");
    } else if (drawing.scene.cylinders.empty()) {
        // Never a blank image without a word: what has no bonds is shown as balls.
        stats.warnings.push_back(source + ": " + std::to_string(kept.size()) +
                                 (kept.size() == 1 ? " atom" : " atoms") + " and no bonds: drawn as spheres");
        draw_balls(drawing, kept, source, stats);
    } else if (options.style == MoleculeStyle::ball_and_stick) {
        draw_balls(drawing, kept, source, stats);
    }
    return std::move(drawing.scene);
}

Scene build(const gemmi::Structure &st, const std::vector<std::pair<int, int>> *conect, gemmi::cif::Block *conn,
            const MoleculeOptions &options, const std::string &source, MoleculeStats &stats) {
    const std::size_t models = st.models.size();
    stats.models = models;
    if (std::size_t(options.model) > models) {
        if (options.model == 1) return draw({}, {}, options, source, stats);  // no atoms at all
        throw InputError("--model " + std::to_string(options.model) + " is out of range: " + source + " has " +
                         std::to_string(models) + (models == 1 ? " model" : " models"));
    }
    const std::vector<Kept> kept = keep_atoms(st.models[options.model - 1], options, source);
    stats.atoms = kept.size();
    std::vector<Bond> bonds = conect ? conect_bonds(kept, *conect) : struct_conn_bonds(kept, *conn);
    std::sort(bonds.begin(), bonds.end());
    bonds.erase(std::unique(bonds.begin(), bonds.end()), bonds.end());
    stats.explicit_bonds = bonds.size();
    std::vector<BondAtom> atoms;
    atoms.reserve(kept.size());
    for (const Kept &k : kept)
        atoms.push_back({k.atom->pos.x, k.atom->pos.y, k.atom->pos.z, k.atom->element.covalent_r(), k.atom->altloc});
    std::vector<Bond> inferred = infer_bonds(atoms, source, kMaxCylinders / 2);
    bonds.insert(bonds.end(), inferred.begin(), inferred.end());
    return draw(kept, std::move(bonds), options, source, stats);
}

}  // namespace

Scene parse_molecule(std::string_view text, const std::string &source, bool mmcif, const MoleculeOptions &options,
                     MoleculeStats *stats_out) {
    check_options(options);
    MoleculeStats ignored;
    MoleculeStats &stats = stats_out ? *stats_out : ignored;
    stats = MoleculeStats{};
    if (text.size() > kMaxMoleculeBytes)
        throw InputError(source + ": is " + std::to_string(text.size()) + " bytes, more than " + kLimitText);
    if (const void *nul = std::memchr(text.data(), '\0', text.size())) {
        const std::size_t at = static_cast<const char *>(nul) - text.data();
        const std::size_t line = 1 + std::count(text.begin(), text.begin() + at, '\n');
        throw InputError(source + ": line " + std::to_string(line) + ": NUL byte: not a text file");
    }
    MoleculeOptions resolved = options;
    resolved.style = options.style.value_or(MoleculeStyle::licorice);
    try {
        if (!mmcif) {
            check_not_repeated(options, source);
            const PdbText pdb = scan_pdb(text, source);
            const gemmi::Structure st =
                gemmi::read_pdb_from_memory(pdb.for_gemmi.data(), pdb.for_gemmi.size(), source);
            return build(st, &pdb.conect, nullptr, resolved, source, stats);
        }
        gemmi::cif::Document doc = gemmi::cif::read_memory(text.data(), text.size(), source.c_str());
        if (is_crystal(doc)) return parse_crystal(doc, text, source, options, stats);
        check_not_repeated(options, source);
        gemmi::cif::Block atom_site = items_of(doc, "_atom_site.");
        gemmi::cif::Block conn = items_of(doc, "_struct_conn.");
        check_ascii(atom_site, source);
        check_atom_site(atom_site, source);
        const gemmi::Structure st = gemmi::make_structure_from_block(atom_site);
        return build(st, nullptr, &conn, resolved, source, stats);
    } catch (const InputError &) {
        throw;
    } catch (const std::bad_alloc &) {
        throw InputError(source + ": memory ran out while reading it");
    } catch (const std::exception &error) {
        throw InputError(gemmi_message(source, error.what()));
    }
}

std::string gunzip(std::string_view data, const std::string &source, std::size_t limit) {
    const std::string limit_text = limit == kMaxMoleculeBytes ? kLimitText : std::to_string(limit) + " bytes";
    if (data.size() < 2 || static_cast<unsigned char>(data[0]) != 0x1f || static_cast<unsigned char>(data[1]) != 0x8b)
        throw InputError(source + ": is not gzip data (it does not start with the bytes 1f 8b)");
    z_stream z{};
    if (inflateInit2(&z, 15 + 16) != Z_OK) throw InputError(source + ": cannot start zlib");
    struct End {
        z_stream *z;
        ~End() { inflateEnd(z); }
    } end{&z};
    std::string out;
    std::size_t produced = 0, consumed = 0;
    try {
        out.resize(std::min(std::max<std::size_t>(4 * data.size(), 1 << 16), limit + 1));
        for (;;) {
            if (produced == out.size()) {
                if (produced > limit) throw InputError(source + ": decompresses to more than " + limit_text);
                out.resize(std::min(2 * out.size(), limit + 1));
            }
            z.next_in = reinterpret_cast<Bytef *>(const_cast<char *>(data.data() + consumed));
            z.avail_in = uInt(std::min<std::size_t>(data.size() - consumed, UINT_MAX));
            z.next_out = reinterpret_cast<Bytef *>(out.data() + produced);
            z.avail_out = uInt(std::min<std::size_t>(out.size() - produced, UINT_MAX));
            const uInt in_before = z.avail_in, out_before = z.avail_out;
            const int status = inflate(&z, Z_NO_FLUSH);
            consumed += in_before - z.avail_in;
            produced += out_before - z.avail_out;
            if (status == Z_STREAM_END) {
                if (consumed == data.size()) break;
                const std::string_view rest = data.substr(consumed);
                if (rest.size() < 2 || static_cast<unsigned char>(rest[0]) != 0x1f ||
                    static_cast<unsigned char>(rest[1]) != 0x8b)
                    throw InputError(source + ": " + std::to_string(rest.size()) +
                                     " bytes after the end of the gzip data");
                inflateReset(&z);  // the next member of a concatenated gzip file
                continue;
            }
            if (status == Z_NEED_DICT || status == Z_DATA_ERROR)
                throw InputError(source + ": invalid gzip data: " + (z.msg ? z.msg : "corrupt"));
            if (status == Z_MEM_ERROR) throw std::bad_alloc();
            if (status == Z_BUF_ERROR && consumed == data.size() && produced < out.size())
                throw InputError(source + ": the gzip data is truncated");
            if (status != Z_OK && status != Z_BUF_ERROR)
                throw InputError(source + ": invalid gzip data (zlib status " + std::to_string(status) + ")");
            if (consumed == data.size() && produced < out.size() && in_before == 0)
                throw InputError(source + ": the gzip data is truncated");
        }
    } catch (const std::bad_alloc &) {
        throw InputError(source + ": memory ran out decompressing it, after " + std::to_string(produced >> 20) +
                         " MiB");
    }
    out.resize(produced);
    return out;
}

Scene load_molecule(const std::filesystem::path &path, const MoleculeOptions &options, MoleculeStats *stats) {
    check_options(options);
    const std::string source = path.string();
    const std::optional<NamedFormat> named = format_of(path);
    if (!named || (named->format != InputFormat::pdb && named->format != InputFormat::mmcif)) {
        throw InputError(source + ": not a known molecule file name: use " + molecule_extensions() +
                         ", each optionally with .gz");
    }
    std::string bytes = read_whole_file(path, {kMaxMoleculeBytes, kLimitText});
    if (named->gzipped) bytes = gunzip(bytes, source);
    return parse_molecule(bytes, source, named->format == InputFormat::mmcif, options, stats);
}

}  // namespace cylcast
