// cylcast as a library: a scene from arrays or from any file `cylcast render` reads,
// rendered on the CPU or with Vulkan to the AOV images, saved as the command line
// saves them, and the CPU/GPU comparison of `cylcast check`. Errors are the
// exceptions of cylcast/error.h, with the command line's messages. docs/library.md
// has examples. The API is in cylcast::api; the rest of namespace cylcast is the
// renderer's inside, which the library does not export.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cylcast/error.h"
#include "cylcast/export.h"

namespace cylcast::api {

using cylcast::Cancelled;
using cylcast::InputError;
using cylcast::NoDeviceError;
using cylcast::RenderError;

CYLCAST_API const char *version();  // "1.0.0"

// A read-only view of a rows x columns array of float, double or bool, strided in
// bytes, as numpy lays arrays out: a transposed or sliced array is read where it is.
enum class Element { float32, float64, boolean };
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
    bool empty() const { return data == nullptr; }
};

// The cylinders as columns: N x 3 bases and tops, N radii, and optionally N x 3 linear
// colours and N caps flags (closed by default). They are checked as the scene file's
// cylinders are, and an error names the array and the row: "radius[3] must be > 0, got -1".
struct CylinderArrays {
    ArrayView base;
    ArrayView top;
    ArrayView radius;
    ArrayView color;  // empty: the scene file's default colour
    ArrayView caps;   // empty: capped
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
    // Any file `cylcast render` accepts: a scene file (.json), a molecule (.pdb, .cif,
    // also .gz), a neuron (.swc) or a table (.csv); an imported file with the settings
    // of docs/importers.md.
    static Scene load(const std::filesystem::path &path);

    std::size_t cylinder_count() const;
    unsigned width() const;
    unsigned height() const;
    // Lines about a valid scene that is most likely not what was meant (0-255 colours...),
    // as the command line prints them as warnings.
    std::vector<std::string> warnings() const;

    struct Data;  // the scene as the renderer reads it (src/api/scene_data.h)
    const Data &data() const { return *data_; }

private:
    explicit Scene(std::shared_ptr<const Data> data) : data_(std::move(data)) {}
    std::shared_ptr<const Data> data_;
};

// automatic: Vulkan on a GPU, else the CPU backend (also where no Vulkan device is
// there, with a warning on stderr), as `--backend auto`.
enum class Backend { automatic, vulkan, cpu };

struct RenderOptions {
    Backend backend = Backend::automatic;
    unsigned threads = 0;                    // CPU backend; 0: one a hardware thread
    std::optional<unsigned> device;          // Vulkan device index, as `cylcast devices` lists them
    bool validate = false;                   // the Khronos validation layer; any message is a RenderError
    double timeout_seconds = 120;            // longest wait for one GPU submission
    const std::atomic<bool> *cancel = nullptr;  // set it (from any thread) to stop with Cancelled
};

enum class Aov { color, id, depth, normal };
// "color", "id", "depth", "normal"; InputError for anything else.
CYLCAST_API Aov aov_from_name(std::string_view name);
CYLCAST_API const char *name_of(Aov aov);

// One AOV of a render, row-major from the top-left:
//   color:  3 floats a pixel, linear RGB; behind a transparent background 4, the fourth
//           the alpha (the pixel's coverage), the colour not premultiplied;
//   id:     in `ids`, cylinder index + 1 (in the order given), 0 for the background;
//   depth:  1 float a pixel, the distance from the eye (+infinity for the background);
//   normal: 3 floats a pixel, the outward unit normal (0 for the background).
struct Image {
    Aov aov = Aov::color;
    unsigned width = 0;
    unsigned height = 0;
    unsigned channels = 3;            // 0 for id; 4 for a transparent background's colour
    std::vector<float> values;        // color, depth, normal
    std::vector<std::uint32_t> ids;   // id
};

CYLCAST_API Image render(const Scene &scene, Aov aov = Aov::color, const RenderOptions &options = {});

// As `cylcast render -o PATH` writes the AOV: .png (sRGB colour, 8-bit ids, a grey
// depth ramp, mapped normals) or .pfm (floats; not for ids). `preview`: the id
// AOV's false colours. Written to a temporary file renamed over PATH when complete.
CYLCAST_API void save(const Image &image, const std::filesystem::path &path, bool preview = false);

// `cylcast check`: the scene rendered by Vulkan and the CPU backend, compared AOV by AOV.
enum class Tolerance { automatic, exact, gpu };  // automatic: exact on lavapipe, gpu elsewhere
struct AovComparison {
    Aov aov = Aov::color;
    std::size_t compared = 0;
    std::size_t identical = 0;       // every channel bit for bit
    std::size_t different = 0;
    double max_difference = 0;       // largest over the channels (ids: 0)
    std::size_t off_silhouette = 0;  // ids: differing pixels that are not a moved silhouette
    bool pass = false;
};
struct CheckResult {
    bool pass = false;
    bool exact = true;         // the tolerance applied
    std::string cpu, vulkan;   // the two renderers, as check prints them
    std::vector<AovComparison> aovs;  // color, id, depth, normal
};
CYLCAST_API CheckResult check(const Scene &scene, Tolerance tolerance = Tolerance::automatic,
                              const RenderOptions &options = {});

}  // namespace cylcast::api
