// libFuzzer's entry point: bytes -> a reader -> prepare_scene, the path from an input
// file to what both backends read. The first byte picks the reader (kReaders, by its
// value modulo their number; the corpus uses 0, 1, 2, ..., which stay what they are
// when a reader is appended) and the rest is the file's text: JSON, SWC, CSV, PDB,
// mmCIF (licorice; 6 and 7 are PDB as ball-and-stick and mmCIF as sticks), one
// field for the importers' shared field readers (import/fields.cpp) and element table
// (import/elements.cpp), or the bytes of a tractogram (8 .tck, 9 .trk), also read as a
// file in shares (fuzz_tractogram).
//
// JSON: bytes -> parse_scene -> prepare_scene. An InputError is the right answer to bad
// bytes; any other exception escapes, and like a crash, a sanitizer report, a leak or a
// timeout it is a finding. So is a file on which simdjson's fast path and nlohmann, the
// loader's second opinion, disagree, and one that the loader reads differently, or
// rejects with another message, when it cuts the cylinders array into chunks (at a
// size taken from the input, so that every cut is tried). The text is also written to
// a file and read in shares (scene_file.h: load_scene_share) of 2 to 4: they never
// crash, and where the whole text is read, so is every share, and the shares make the
// whole, every cylinder with its index, to the bit, each with the whole's settings.
// Built by scripts/fuzz.sh (-DCYLCAST_FUZZ=ON).
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "render/frame_setup.h"
#include "scene/json_diagnosis.h"
#include "import/csv.h"
#include "import/elements.h"
#include "import/fields.h"
#include "import/formats.h"
#include "import/molecule.h"
#include "import/swc.h"
#include "import/tck.h"
#include "import/trk.h"
#include "scene/scene_file.h"
#include "scene/scene_writer.h"
#include "util/error.h"

namespace {

bool finite(const glm::vec3 &v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// What the kernel takes for granted in every scene the loader accepts: finite rays, and
// unit axes of positive height, and shapes of finite pieces. A scene that breaks it is a
// finding too.
bool usable(const cylcast::DeviceScene &device) {
    const cylcast::kernel::CameraRays &camera = device.frame.camera;
    if (!finite(camera.origin) || !finite(camera.origin_step_x) || !finite(camera.origin_step_y) || !finite(camera.corner) || !finite(camera.step_x) || !finite(camera.step_y)) return false;
    for (const cylcast::kernel::Cylinder &cylinder : device.cylinders)
        if (!finite(cylinder.axis) || !(cylinder.height > 0) || !std::isfinite(cylinder.height)) return false;
    for (const cylcast::kernel::SegmentShape &s : device.shapes) {
        const float values[] = {s.slope, s.side_radius, s.side_lo, s.side_hi, s.base_ball, s.top_ball};
        for (float v : values)
            if (!std::isfinite(v)) return false;
        if (s.base_ball < 0 || s.top_ball < 0 || !(s.side_lo <= s.side_hi)) return false;
    }
    for (const cylcast::kernel::Light &light : device.lights)
        if (!finite(light.to_light)) return false;
    return true;
}

bool same(const glm::vec3 &a, const glm::vec3 &b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

bool same(float a, float b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

// The figure's settings; a transparent background's colour is never seen, nor written.
bool same_figure(const cylcast::Scene &a, const cylcast::Scene &b) {
    const cylcast::FogDesc &f = a.fog, &g = b.fog;
    return a.transparent == b.transparent && (a.transparent || same(a.background, b.background)) &&
           a.occlusion.samples == b.occlusion.samples && same(a.occlusion.distance, b.occlusion.distance) &&
           same(a.material.specular, b.material.specular) && a.material.shininess == b.material.shininess &&
           f.enabled == g.enabled && f.automatic == g.automatic && same(f.start, g.start) && same(f.end, g.end) &&
           f.has_color == g.has_color && same(f.color, g.color);
}

bool same(const cylcast::Scene &a, const cylcast::Scene &b) {
    // No top radius (-1) and one equal to the base's are the same cylinder, written as "radius".
    const auto same_cylinder = [](const cylcast::CylinderDesc &x, const cylcast::CylinderDesc &y) {
        return same(x.base, y.base) && same(x.top, y.top) && same(x.radius, y.radius) && same(x.color, y.color) &&
               x.ends == y.ends && same(x.radius_at_top(), y.radius_at_top()) && x.object == y.object && same(x.specular, y.specular);
    };
    const auto same_light = [](const cylcast::LightDesc &x, const cylcast::LightDesc &y) {
        return same(x.direction, y.direction) && same(x.color, y.color) && x.space == y.space &&
               x.positional == y.positional && same(x.position, y.position) && x.falloff == y.falloff;
    };
    return a.has_camera == b.has_camera && same(a.camera.eye, b.camera.eye) && same(a.camera.target, b.camera.target) &&
           same(a.camera.up, b.camera.up) && same(a.camera.fov_degrees, b.camera.fov_degrees) &&
           a.camera.projection == b.camera.projection && same(a.camera.height, b.camera.height) &&
           a.image.width == b.image.width && a.image.height == b.image.height && a.image.spp == b.image.spp &&
           same_figure(a, b) && same(a.ambient, b.ambient) && a.shadows == b.shadows &&
           std::equal(a.lights.begin(), a.lights.end(), b.lights.begin(), b.lights.end(), same_light) &&
           std::equal(a.cylinders.begin(), a.cylinders.end(), b.cylinders.begin(), b.cylinders.end(), same_cylinder);
}

// The outcome of a parse: the scene, or the message.
struct Outcome {
    std::optional<cylcast::Scene> scene;
    std::string message;
};

Outcome parse(std::string_view text, const cylcast::ParseOptions &options) {
    try {
        return {cylcast::parse_scene(text, "fuzz.json", options), {}};
    } catch (const cylcast::InputError &error) {
        return {std::nullopt, error.what()};
    }
}

// nlohmann's verdict, the loader's second opinion: valid JSON without duplicate keys.
bool valid(std::string_view text) {
    try {
        cylcast::check_json(text, "fuzz.json");
        return true;
    } catch (const cylcast::InputError &) {
        return false;
    }
}

// What the renderers assume of every cylinder, checked on the Scene itself too: the
// limits of scene.h, as every reader must enforce them.
bool within_limits(const cylcast::Scene &scene) {
    const auto inside = [](const glm::vec3 &v) {
        return finite(v) && std::abs(v.x) <= cylcast::kMaxCoordinate && std::abs(v.y) <= cylcast::kMaxCoordinate &&
               std::abs(v.z) <= cylcast::kMaxCoordinate;
    };
    if (scene.cylinders.size() > cylcast::kMaxCylinders) return false;
    const auto radius = [](float r) { return r >= 0 && r <= cylcast::kMaxCoordinate; };
    for (const cylcast::CylinderDesc &c : scene.cylinders) {
        const bool ball = c.ends.round() && c.radius_at_top() == c.radius;
        if (!inside(c.base) || !inside(c.top) || (c.top == c.base && !ball)) return false;
        if (!radius(c.radius) || !(c.top_radius < 0 || radius(c.top_radius)) || !(c.largest_radius() > 0))
            return false;
        if (!finite(c.color) || c.color.x < 0 || c.color.y < 0 || c.color.z < 0) return false;
    }
    return true;
}

// What `convert` writes reads back as the very same scene, every float to the bit.
void written_back_the_same(const cylcast::Scene &scene) {
    if (!same(cylcast::parse_scene(cylcast::scene_json(scene), "written.json"), scene)) std::abort();
}

std::optional<cylcast::Scene> load_share(const std::filesystem::path &path, cylcast::Share share, std::size_t chunk) {
    try {
        return cylcast::load_scene_share(path, share, {.threads = 1, .chunk_bytes = chunk});
    } catch (const cylcast::InputError &error) {
        if (!std::string(error.what()).starts_with(path.string() + ": ")) std::abort();
        return std::nullopt;
    }
}

// Shares 0 to count - 1 of a whole, `read(index)` each: together the whole's cylinders,
// each with its index, to the bit, and each with the whole's settings. Without a whole,
// only that none crashes, or, `fail_together`, that each fails too.
template <class Read>
void shares_make_the_whole(const std::optional<cylcast::Scene> &whole, unsigned count, Read &&read, bool fail_together) {
    std::size_t next = 0;
    for (unsigned index = 0; index < count; ++index) {
        const std::optional<cylcast::Scene> share = read(index);
        if (fail_together && whole.has_value() != share.has_value()) std::abort();
        if (!whole) continue;
        if (!share || share->indices.size() != share->cylinders.size()) std::abort();
        for (std::size_t k = 0; k < share->indices.size(); ++k)
            if (share->indices[k] != next + k) std::abort();
        if (next + share->cylinders.size() > whole->cylinders.size()) std::abort();
        cylcast::Scene expected = *whole;
        expected.cylinders.assign(whole->cylinders.begin() + std::ptrdiff_t(next),
                                  whole->cylinders.begin() + std::ptrdiff_t(next + share->cylinders.size()));
        if (!same(*share, expected)) std::abort();
        next += share->cylinders.size();
    }
    if (whole && next != whole->cylinders.size()) std::abort();
}

// The files as_file writes, one an extension, taken away when the fuzzer exits (a
// finding aborts, and leaves its file beside the input libFuzzer saved).
struct TemporaryFiles {
    std::vector<std::filesystem::path> paths;
    ~TemporaryFiles() {
        std::error_code ignored;
        for (const std::filesystem::path &path : paths) std::filesystem::remove(path, ignored);
    }
};

// The text as a file, for the readers of files in shares.
std::filesystem::path as_file(std::string_view text, const char *extension) {
    static TemporaryFiles written;
    const std::filesystem::path path = std::filesystem::temp_directory_path() /
        ("cylcast_scene_fuzz_" + std::to_string(::getpid()) + extension);
    if (std::find(written.paths.begin(), written.paths.end(), path) == written.paths.end()) written.paths.push_back(path);
    std::ofstream(path, std::ios::binary | std::ios::trunc).write(text.data(), std::streamsize(text.size()));
    return path;
}

// The shares of the text as a file (load_scene_share), read in chunks of a size taken
// from the text.
void fuzz_shares(std::string_view text, const std::optional<cylcast::Scene> &whole) {
    const std::filesystem::path path = as_file(text, ".json");
    const unsigned count = 2 + unsigned(text.size() % 3);
    shares_make_the_whole(whole, count, [&](unsigned index) {
        return load_share(path, {index, count}, 1 + text.size() % 97);
    }, false);
}

void fuzz_json(std::string_view text) {
    const Outcome whole = parse(text, {.threads = 1, .chunk_bytes = SIZE_MAX});
    fuzz_shares(text, whole.scene);
    const Outcome chunked = parse(text, {.threads = 1, .chunk_bytes = 1 + text.size() % 251});
    if (whole.message != chunked.message || whole.scene.has_value() != chunked.scene.has_value()) std::abort();
    if (!whole.scene) {
        // "invalid JSON" for a text nlohmann finds valid is simdjson's fallback message:
        // a valid file the loader no longer reads as it did.
        if (whole.message.starts_with("fuzz.json: invalid JSON: ") && valid(text)) std::abort();
        return;
    }
    if (!same(*whole.scene, *chunked.scene)) std::abort();
    if (!valid(text)) std::abort();
    if (!within_limits(*whole.scene) || !usable(cylcast::prepare_scene(*whole.scene))) std::abort();
    written_back_the_same(*whole.scene);
}

// An importer of another format: an InputError naming the source, or a scene within
// the limits that the renderers can use. The same text must give the same answer twice.
template <cylcast::Scene (*parse)(std::string_view, const std::string &)>
void fuzz_import(std::string_view text, const char *source) {
    const auto outcome = [&]() -> Outcome {
        try {
            return {parse(text, source), {}};
        } catch (const cylcast::InputError &error) {
            return {std::nullopt, error.what()};
        }
    };
    const Outcome first = outcome();
    if (!first.scene) {
        if (!first.message.starts_with(std::string(source) + ": ")) std::abort();
        return;
    }
    if (!within_limits(*first.scene) || !usable(cylcast::prepare_scene(*first.scene))) std::abort();
    const Outcome second = outcome();
    if (!second.scene || !same(*first.scene, *second.scene)) std::abort();
    cylcast::Scene framed = *first.scene;
    framed.has_camera = false;
    written_back_the_same(framed);
}

// A file that draws nothing warns, naming the file: the warning is made and checked too.
template <cylcast::Scene (*parse)(std::string_view, const std::string &, std::vector<std::string> *)>
cylcast::Scene parse_warning(std::string_view text, const std::string &source) {
    std::vector<std::string> warnings;
    cylcast::Scene scene = parse(text, source, &warnings);
    if (scene.cylinders.empty() == warnings.empty()) std::abort();
    for (const std::string &warning : warnings)
        if (!warning.starts_with(source + ": ")) std::abort();
    return scene;
}

cylcast::Scene parse_pdb(std::string_view text, const std::string &source) {
    return cylcast::parse_molecule(text, source, false, {});
}
cylcast::Scene parse_mmcif(std::string_view text, const std::string &source) {
    return cylcast::parse_molecule(text, source, true, {});
}
cylcast::Scene parse_pdb_balls(std::string_view text, const std::string &source) {
    return cylcast::parse_molecule(text, source, false, {.style = cylcast::MoleculeStyle::ball_and_stick});
}
cylcast::Scene parse_mmcif_sticks(std::string_view text, const std::string &source) {
    return cylcast::parse_molecule(text, source, true, {.style = cylcast::MoleculeStyle::sticks});
}

// Tractograms as the command line draws them: --every and --max-streamlines from the
// bytes' length, so both are tried at many values.
cylcast::StreamlineOptions streamline_options(std::string_view text) {
    return {0, unsigned(text.size() % 4) + 1, text.size() % 3, std::nullopt};
}
cylcast::Scene parse_tck_tubes(std::string_view text, const std::string &source, std::vector<std::string> *warnings) {
    return cylcast::streamline_scene(cylcast::parse_tck(text, source), streamline_options(text), source, warnings);
}
// The header's own warnings (what it does not record) are not about drawing nothing.
cylcast::Scene parse_trk_tubes(std::string_view text, const std::string &source, std::vector<std::string> *warnings) {
    return cylcast::streamline_scene(cylcast::parse_trk(text, source), streamline_options(text), source, warnings);
}

// A tractogram as fuzz_import reads it, then its bytes as a file (import/byte_source.h's
// file reader), read in shares (streamline_share, two passes each): a share fails where
// the whole does, and the shares make the whole's pieces, each with its index, to the bit.
template <bool kTck>
void fuzz_tractogram(std::string_view text) {
    constexpr auto parse = kTck ? parse_tck_tubes : parse_trk_tubes;
    const char *source = kTck ? "fuzz.tck" : "fuzz.trk";
    fuzz_import<parse_warning<parse>>(text, source);
    const std::filesystem::path path = as_file(text, kTck ? ".tck" : ".trk");
    std::optional<cylcast::Scene> whole;
    try {
        whole = parse(text, source, nullptr);
    } catch (const cylcast::InputError &) {
    }
    const unsigned count = 2 + unsigned(text.size() % 3);
    shares_make_the_whole(whole, count, [&](unsigned index) -> std::optional<cylcast::Scene> {
        try {
            return cylcast::streamline_share(kTck ? cylcast::tck_scan(path) : cylcast::trk_scan(path),
                                             streamline_options(text), {index, count}, path.string());
        } catch (const cylcast::InputError &error) {
            if (!std::string(error.what()).starts_with(path.string() + ": ")) std::abort();
            return std::nullopt;
        }
    }, true);
}

struct Reader {
    void (*fuzz)(std::string_view text);
};

// The extension table of import/formats.h, with the text as a file name: a name and
// the same name in upper case go to the same reader, or to none, and never throw.
void fuzz_file_name(std::string_view text) {
    std::string upper(text);
    for (char &c : upper) c = char(std::toupper(static_cast<unsigned char>(c)));
    const std::optional<cylcast::NamedFormat> a = cylcast::format_of(std::string(text)), b = cylcast::format_of(upper);
    if (a.has_value() != b.has_value()) std::abort();
    if (a && (a->format != b->format || a->gzipped != b->gzipped)) std::abort();
}

// The pieces the text and molecule importers share, read directly: the field readers
// of import/fields.h must give a finite float within their range or a problem, and a
// shown field must be printable ASCII of bounded length; the element table of
// import/elements.h must give a colour within [0, 1] for any element number,
// unknown ones included; and the file-name table (fuzz_file_name).
void fuzz_fields(std::string_view text) {
    fuzz_file_name(text);
    namespace f = cylcast::fields;
    float x = 0;
    if (f::coordinate(text, x) == nullptr && !(std::abs(x) <= cylcast::kMaxCoordinate)) std::abort();
    if (f::radius(text, x) == nullptr && !(x >= 0 && x <= cylcast::kMaxCoordinate)) std::abort();
    if (f::color_component(text, x) == nullptr && !(x >= 0 && x <= cylcast::kMaxColor)) std::abort();
    std::int64_t n = 0;
    if (f::integer(text, n) == nullptr && text.find_first_of(".eE") != std::string_view::npos) std::abort();
    const std::string shown = f::show(text);
    if (shown.size() > 200) std::abort();
    for (char c : shown)
        if (c < 0x20 || c > 0x7E) std::abort();
    const int element = text.empty() ? 0 : static_cast<unsigned char>(text[0]) - 8;  // below 0 and past 119 too
    const glm::vec3 color = cylcast::element_color(element);
    for (int k = 0; k < 3; ++k)
        if (!(color[k] >= 0 && color[k] <= 1)) std::abort();
}

// One line a reader; append new ones at the end so the corpus keeps its meaning.
constexpr Reader kReaders[] = {
    {fuzz_json},                                                               // 0
    {[](std::string_view text) { fuzz_import<parse_warning<cylcast::parse_swc>>(text, "fuzz.swc"); }},  // 1
    {[](std::string_view text) { fuzz_import<parse_warning<cylcast::parse_csv>>(text, "fuzz.csv"); }},  // 2
    {[](std::string_view text) { fuzz_import<parse_pdb>(text, "fuzz.pdb"); }},           // 3
    {[](std::string_view text) { fuzz_import<parse_mmcif>(text, "fuzz.cif"); }},         // 4
    {fuzz_fields},                                                                         // 5
    {[](std::string_view text) { fuzz_import<parse_pdb_balls>(text, "fuzz.pdb"); }},     // 6: ball-and-stick
    {[](std::string_view text) { fuzz_import<parse_mmcif_sticks>(text, "fuzz.cif"); }},  // 7: sticks
    {fuzz_tractogram<true>},                                                               // 8: .tck
    {fuzz_tractogram<false>},                                                              // 9: .trk
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    if (size == 0) return 0;
    const std::size_t reader = data[0] % std::size(kReaders);
    kReaders[reader].fuzz(std::string_view(reinterpret_cast<const char *>(data) + 1, size - 1));
    return 0;
}
