// cylcast_import_bench: how fast the molecule importer is on a synthetic structure of
// 10^6 atoms (default; the first argument sets another count).
//   1. infer_bonds alone on a jittered lattice of C, N, O and H atoms whose spacing
//      makes bonds of about the usual lengths;
//   2. the whole import (PDB text -> gemmi -> bonds -> cylinders) of the same atoms
//      written as a PDB file in memory, and the same again as mmCIF.
// Prints one line per figure; the best of 3 runs each.
// With --tractogram FILE..., instead: each .tck or .trk read (from a warm file: the
// first of the runs warms it), then drawn as tubes, each timed alone (bench/tractogram.py).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "import/csv.h"
#include "import/molecule.h"
#include "import/swc.h"
#include "import/tck.h"
#include "import/trk.h"

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

template <typename F>
double best_of_3(F &&run) {
    double best = 1e30;
    for (int i = 0; i < 3; ++i) {
        const auto start = std::chrono::steady_clock::now();
        run();
        best = std::min(best, seconds_since(start));
    }
    return best;
}

struct Atom {
    double x, y, z;
    const char *element;
    float radius;
};

}  // namespace

// A neuron of `count` samples, one long branch, its lines shuffled (so that no
// lookup is helped by the order), and a table of as many rows.
void bench_swc_and_csv(std::size_t count) {
    std::vector<std::string> lines;
    char line[160];
    for (std::size_t i = 1; i <= count; ++i) {
        std::snprintf(line, sizeof line, "%zu 3 %.3f %.3f 0 0.5 %ld\n", i, double(i) * 0.5, double(i % 7),
                      i == 1 ? -1L : long(i - 1));
        lines.push_back(line);
    }
    std::shuffle(lines.begin(), lines.end(), std::mt19937(7));
    std::string swc;
    for (const std::string &l : lines) swc += l;
    std::size_t cylinders = 0;
    const double swc_s = best_of_3([&] { cylinders = cylcast::parse_swc(swc, "bench.swc").cylinders.size(); });
    std::printf("parse_swc: %zu MB, %zu samples shuffled, %zu cylinders: %.3f s\n", swc.size() >> 20, count,
                cylinders, swc_s);
    std::string csv = "x0,y0,z0,x1,y1,z1,radius,r,g,b,caps\n";
    for (std::size_t i = 0; i < count; ++i) {
        const double x = double(i) * 0.001;
        std::snprintf(line, sizeof line, "%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,0.05,0.5,0.25,1,%zu\n", x, 2 * x, -3 * x,
                      x + 1, 2 * x, -3 * x, i % 2);
        csv += line;
    }
    const double csv_s = best_of_3([&] { cylinders = cylcast::parse_csv(csv, "bench.csv").cylinders.size(); });
    std::printf("parse_csv: %zu MB, %zu rows, %zu cylinders: %.3f s\n", csv.size() >> 20, count, cylinders, csv_s);
}

// Reading alone, and drawing alone, of a tractogram file.
int bench_tractograms(int count, char **paths) {
    for (int i = 0; i < count; ++i) {
        const std::string path = paths[i];
        const bool tck = path.ends_with(".tck");
        if (!tck && !path.ends_with(".trk")) {
            std::fprintf(stderr, "cylcast_import_bench: %s: a tractogram is a .tck or a .trk\n", path.c_str());
            return 2;
        }
        cylcast::Streamlines lines;
        const double read = best_of_3([&] { lines = tck ? cylcast::load_tck(path) : cylcast::load_trk(path); });
        std::size_t pieces = 0;
        const double draw = best_of_3(
            [&] { pieces = cylcast::streamline_scene(lines, {}, path, nullptr).cylinders.size(); });
        const double megabytes = double(std::filesystem::file_size(path)) / 1e6;
        std::printf("%s: %zu streamlines, %zu points, %zu tube pieces: read %.3f s (%.0f MB/s), draw %.3f s\n",
                    path.c_str(), lines.count(), lines.points.size(), pieces, read, megabytes / read, draw);
    }
    return 0;
}

int main(int argc, char **argv) {
    if (argc > 1 && std::string(argv[1]) == "--tractogram") return bench_tractograms(argc - 2, argv + 2);
    const long count = argc > 1 ? std::atol(argv[1]) : 1000000;
    if (count <= 0 || count > 20000000) {
        std::fprintf(stderr, "usage: cylcast_import_bench [atoms, 1..20000000]\n");
        return 2;
    }
    // A cubic lattice with 1.5 A spacing, jittered by up to +-0.15 A: each atom bonds to
    // some of its 6 neighbours, as in an organic solid. 4 elements in turn.
    const char *elements[4] = {"C", "N", "O", "H"};
    const float radii[4] = {0.73f, 0.71f, 0.66f, 0.31f};
    const long side = long(std::ceil(std::cbrt(double(count))));
    std::vector<Atom> atoms;
    atoms.reserve(count);
    unsigned seed = 1;
    auto jitter = [&] { return ((seed = seed * 1103515245u + 12345u) >> 8) / 16777216.0 * 0.3 - 0.15; };
    for (long i = 0; long(atoms.size()) < count; ++i) {
        const long x = i % side, y = i / side % side, z = i / side / side;
        atoms.push_back({x * 1.5 + jitter(), y * 1.5 + jitter(), z * 1.5 + jitter(), elements[i % 4], radii[i % 4]});
    }
    std::vector<cylcast::BondAtom> bond_atoms;
    for (const Atom &a : atoms) bond_atoms.push_back({a.x, a.y, a.z, a.radius, '\0'});
    std::size_t bonds = 0;
    const double infer = best_of_3([&] { bonds = cylcast::infer_bonds(bond_atoms, "bench", 1u << 23).size(); });
    std::printf("infer_bonds: %ld atoms, %zu bonds: %.3f s\n", count, bonds, infer);

    // PDB: one residue per 10 atoms, chains of 9999 residues (A, B, ... then round again).
    std::string pdb;
    pdb.reserve(count * 81);
    char line[128];
    for (long i = 0; i < count; ++i) {
        const long residue = i / 10;
        const char chain = char('A' + residue / 9999 % 26);
        std::snprintf(line, sizeof line, "HETATM%5ld  %-3s LIG %c%4ld    %8.3f%8.3f%8.3f  1.00  0.00          %2s\n",
                      i % 99999 + 1, atoms[i].element, chain, residue % 9999 + 1, atoms[i].x, atoms[i].y, atoms[i].z,
                      atoms[i].element);
        pdb += line;
    }
    pdb += "END\n";
    cylcast::MoleculeStats stats;
    std::size_t cylinders = 0;
    const double whole = best_of_3([&] {
        cylinders = cylcast::parse_molecule(pdb, "bench.pdb", false, {}, &stats).cylinders.size();
    });
    std::printf("parse_molecule PDB: %zu MB, %zu atoms, %zu bonds, %zu cylinders: %.3f s\n", pdb.size() >> 20,
                stats.atoms, stats.bonds, cylinders, whole);

    std::string cif =
        "data_bench\nloop_\n_atom_site.group_PDB\n_atom_site.id\n_atom_site.type_symbol\n_atom_site.label_atom_id\n"
        "_atom_site.label_alt_id\n_atom_site.label_comp_id\n_atom_site.label_asym_id\n_atom_site.label_entity_id\n"
        "_atom_site.label_seq_id\n_atom_site.Cartn_x\n_atom_site.Cartn_y\n_atom_site.Cartn_z\n"
        "_atom_site.occupancy\n_atom_site.B_iso_or_equiv\n_atom_site.auth_seq_id\n_atom_site.auth_asym_id\n"
        "_atom_site.pdbx_PDB_model_num\n";
    cif.reserve(count * 70);
    for (long i = 0; i < count; ++i) {
        const long residue = i / 10;
        const char chain = char('A' + residue / 9999 % 26);
        std::snprintf(line, sizeof line, "HETATM %ld %s %s%ld . LIG %c 1 . %.3f %.3f %.3f 1 0 %ld %c 1\n", i + 1,
                      atoms[i].element, atoms[i].element, i % 10, chain, atoms[i].x, atoms[i].y, atoms[i].z,
                      residue % 9999 + 1, chain);
        cif += line;
    }
    const double whole_cif = best_of_3([&] {
        cylinders = cylcast::parse_molecule(cif, "bench.cif", true, {}, &stats).cylinders.size();
    });
    std::printf("parse_molecule mmCIF: %zu MB, %zu atoms, %zu bonds, %zu cylinders: %.3f s\n", cif.size() >> 20,
                stats.atoms, stats.bonds, cylinders, whole_cif);
    bench_swc_and_csv(std::size_t(count));
    return 0;
}
