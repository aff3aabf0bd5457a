// Scenes: cylinders from arrays, or any file `cylcast render` reads, validated.
#pragma once

#include <array>
#include <atomic>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cylcast/export.h"

namespace cylcast::api {

// A read-only view of a rows x columns array of float, double, bool or 64-bit integers,
// strided in bytes, as numpy lays arrays out: a transposed or sliced array is read
// where it is.
enum class Element { float32, float64, boolean, int64 };
struct CYLCAST_API ArrayView {
    const void *data = nullptr;
    Element element = Element::float32;
    std::size_t rows = 0;
    std::size_t columns = 1;
    std::ptrdiff_t row_stride = 0;     // bytes from a row to the next (0 for one value every row)
    std::ptrdiff_t column_stride = 0;  // bytes from a column to the next

    ArrayView() = default;
    ArrayView(const void *data, Element element, std::size_t rows, std::size_t columns, std::ptrdiff_t row_stride,
              std::ptrdiff_t column_stride)
        : data(data), element(element), rows(rows), columns(columns), row_stride(row_stride),
          column_stride(column_stride) {}
    // C order: `values` holds values.size() / columns rows.
    ArrayView(std::span<const float> values, std::size_t columns);
    ArrayView(std::span<const double> values, std::size_t columns);
    explicit ArrayView(std::span<const bool> values);  // one column
    explicit ArrayView(std::span<const std::int64_t> values);  // one column
    bool empty() const { return data == nullptr; }
};

// How an end of a cylinder or a tube is closed, as the scene file's "caps" says it:
// a flat disc, a ball of that end's radius, or not at all. In an array, each end is
// its number here, as a float or an integer.
enum class End { flat, round, none };

// The cylinders as columns: N x 3 bases and tops, N radii, and optionally N x 3 linear
// colours and N caps flags (closed by default). They are checked as the scene file's
// cylinders are, and an error names the array and the row: "radius[3] must be > 0, got -1".
// With `top_radius`, cylinder k is a truncated cone from radius[k] at its base to
// top_radius[k] at its top (each >= 0, not both 0), as the file's "radii"; with
// `ends`, an N x 2 array of End numbers (base, top), in place of `caps`, its ends are
// each flat, round or none. Both ends round and base = top: a sphere. With no base,
// top and radius at all, there are no cylinders.
struct CylinderArrays {
    ArrayView base;
    ArrayView top;
    ArrayView radius;
    ArrayView color;       // empty: the scene file's default colour
    ArrayView caps;        // empty: capped
    ArrayView top_radius;  // empty: `radius`, a cylinder
    ArrayView ends;        // empty: as `caps` says
};

// Tubes as a ragged array (nibabel's streamlines, an ArraySequence, lay them out so):
// tube t runs through the points of rows offsets[t] to offsets[t + 1] - 1 of the M x 3
// `points`, so `offsets` has T + 1 entries (integers, or floats of whole numbers),
// from 0, never decreasing, to M. Each tube is drawn as the scene file's "tubes" draws
// it (docs/scene-format.md#tubes): cones between consecutive points, with round joints,
// one object. `radius`: M values, one a point (a row stride of 0 gives one to all);
// `color`: M x 3 (one a point) or T x 3 (one a tube), empty for the default grey.
// `caps` closes every tube's first and last points. Messages name the array as
// "tubes.radius[7]".
struct TubeArrays {
    ArrayView points;
    ArrayView offsets;
    ArrayView radius;
    ArrayView color;
    End first_cap = End::round;
    End last_cap = End::round;
};

// How a file is read (`cylcast render`'s input flags).
// --style (docs/molecules.md): licorice (round-ended half-bonds, smooth at every atom),
// sticks (flat-capped half-bonds) or ball-and-stick (balls at the atoms, thinner sticks).
enum class MoleculeStyle { licorice, sticks, ball_and_stick };
struct MoleculeOptions {
    float bond_radius = 0.15f;  // --bond-radius, in the file's units (Angstrom)
    int model = 1;              // --model: 1-based, in file order
    bool hydrogens = true;      // false: --no-hydrogens
    bool waters = true;         // false: --no-waters
    // --style; unset: licorice for a molecule, ball-and-stick for a crystal
    std::optional<MoleculeStyle> style;
    std::array<int, 3> cells{1, 1, 1};  // --cells A,B,C: a crystal's unit cell repeated, each 1 to 100
};
// Tractograms, .tck and .trk (docs/importers.md#tractograms): each streamline a tube,
// coloured by direction (|dx|, |dy|, |dz| of each segment, as sRGB) unless `color` is given.
struct StreamlineOptions {
    float radius = 0;                          // --streamline-radius, in mm; 0: 1/1000 of the bounding box's diagonal
    unsigned every = 1;                        // --every K: every K-th point, and each streamline's last
    std::uint64_t max_streamlines = 0;         // --max-streamlines N: an even sample of N; 0: all
    std::optional<std::array<float, 3>> color;  // --color R,G,B, linear, each in [0, 1]
};
struct LoadOptions {
    MoleculeOptions molecule;
    StreamlineOptions streamlines;
    std::string scene_defaults;    // --scene-defaults: a scene file without cylinders for an imported file
    std::optional<int> width;      // --width, --height, --spp: replace the file's, checked as its are
    std::optional<int> height;
    std::optional<int> spp;
    bool transparent = false;      // --transparent: alpha is each pixel's coverage
    unsigned threads = 0;          // parse a large scene file on this many threads (0: one a core)
    // The path "-" reads standard input, in this format: "json" (a scene file, the
    // default), "csv" or "swc" (--format). Empty for a file, whose extension says.
    std::string format;
    // Read only share `index` of `count` of the cylinders: those of scene-file index
    // [n * index / count, n * (index + 1) / count), each keeping its index. A scene
    // file and a tractogram are streamed and an HDF5 table read by hyperslab, so no
    // process holds the whole file; other formats are read whole and cut. For split_scene.
    struct Share {
        unsigned index = 0;
        unsigned count = 1;
    } share;
};

// A validated scene, cheap to copy (its cylinders are shared, never changed).
class CYLCAST_API Scene {
public:
    // `settings` is a scene file without "cylinders", as JSON text: any of its other
    // keys ("camera", "image", "lights", "background", ...; docs/scene-format.md),
    // read by the scene file's own parser, so its rules and messages are the file's.
    // `source` begins every message: "scene: radius[3] must be > 0, got -1",
    // "scene: camera.fov must be > 0 and < 180, got 200". Without a "camera", the
    // scene is framed.
    static Scene from_arrays(const CylinderArrays &cylinders, std::string_view settings = "{}",
                             const std::string &source = "scene");
    // The tubes' pieces follow the cylinders: in the id AOV the first tube's first piece
    // is N + 1. Tube t is object t (--aov object, --outline).
    static Scene from_arrays(const CylinderArrays &cylinders, const TubeArrays &tubes,
                             std::string_view settings = "{}", const std::string &source = "scene");
    // Any file `cylcast render` accepts: a scene file (.json), a molecule (.pdb, .cif,
    // also .gz), a neuron (.swc) or a table (.csv, or HDF5: .h5, .hdf5); an imported
    // file with the settings of docs/importers.md.
    static Scene load(const std::filesystem::path &path, const LoadOptions &options = {});

    std::size_t cylinder_count() const;
    unsigned width() const;
    unsigned height() const;
    unsigned samples() const;    // per pixel
    bool transparent() const;    // behind a transparent background
    const std::string &source() const;  // the name its messages give it
    // Lines about a valid scene that is most likely not what was meant (0-255 colours...),
    // after those its file's reader gave ("x.cif: 84 atoms and no bonds: drawn as
    // spheres"), as the command line prints them as warnings.
    std::vector<std::string> warnings() const;

    struct Data;  // the scene as the renderer reads it (src/api/scene_data.h)
    const Data &data() const { return *data_; }
    long data_use_count() const { return data_.use_count(); }
    explicit Scene(std::shared_ptr<const Data> data) : data_(std::move(data)) {}

private:
    std::shared_ptr<const Data> data_;
};

}  // namespace cylcast::api
