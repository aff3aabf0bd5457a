#include "import/trk.h"

#include <array>
#include <bit>
#include <cmath>
#include <cstring>

#include "import/byte_source.h"
#include "import/fields.h"
#include "util/error.h"

namespace cylcast {
namespace {

// Byte offsets of the header's fields that the points need.
constexpr std::size_t kDim = 6, kVoxelSize = 12, kScalars = 36, kProperties = 238, kVoxToRas = 440,
                      kVoxelOrder = 948, kCount = 988, kHeaderSize = 996;

[[noreturn]] void fail(const std::string &source, const std::string &problem) {
    throw InputError(source + ": " + problem);
}

std::string number(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", x);
    return text;
}

// A word of the file in its byte order.
struct Words {
    bool swap;
    std::uint32_t u32(const char *p) const {
        std::uint32_t w;
        std::memcpy(&w, p, 4);
        return swap ? __builtin_bswap32(w) : w;
    }
    std::int32_t i32(const char *p) const { return std::int32_t(u32(p)); }
    std::int16_t i16(const char *p) const {
        std::uint16_t w;
        std::memcpy(&w, p, 2);
        return std::int16_t(swap ? __builtin_bswap16(w) : w);
    }
    float f32(const char *p) const { return std::bit_cast<float>(u32(p)); }
};

// An axis of voxel space as a world axis (0 x, 1 y, 2 z) and its sign: nibabel's "ornt".
struct Axis {
    int world;
    int sign;
};
using Orientation = std::array<Axis, 3>;

Orientation orientation_of(std::string_view order, const std::string &source) {
    static constexpr std::string_view kCodes = "RLAPSI";
    Orientation o{};
    bool seen[3] = {};
    for (int i = 0; i < 3; ++i) {
        const char c = char(order[i] >= 'a' && order[i] <= 'z' ? order[i] - 32 : order[i]);
        const std::size_t k = kCodes.find(c);
        if (k == std::string_view::npos || seen[k / 2]) {
            fail(source, "voxel_order must name each axis once from R or L, A or P, S or I, got " +
                             fields::show(order));
        }
        seen[k / 2] = true;
        o[i] = {int(k / 2), k % 2 == 0 ? 1 : -1};
    }
    return o;
}

// The orientation vox_to_ras's columns give, as nibabel's aff2axcodes finds it: column
// by column, the largest remaining world axis of each, normalised by its length.
Orientation orientation_of(const std::array<double, 16> &a, const std::string &source) {
    double m[3][3];
    for (int c = 0; c < 3; ++c) {
        const double length = std::sqrt(a[c] * a[c] + a[4 + c] * a[4 + c] + a[8 + c] * a[8 + c]);
        for (int r = 0; r < 3; ++r) m[r][c] = length > 0 ? a[4 * r + c] / length : 0;
    }
    Orientation o{};
    for (int c = 0; c < 3; ++c) {
        int best = -1;
        for (int r = 0; r < 3; ++r)
            if (m[r][c] != 0 && (best < 0 || std::abs(m[r][c]) > std::abs(m[best][c]))) best = r;
        if (best < 0) fail(source, "vox_to_ras is singular: column " + std::to_string(c + 1) + " maps to no world axis");
        o[c] = {best, m[best][c] < 0 ? -1 : 1};
        for (int k = 0; k < 3; ++k) m[best][k] = 0;
    }
    return o;
}

// Voxel-mm to world mm, every step in double.
struct PointMap {
    glm::dvec3 voxel_size;
    std::array<double, 16> vox_to_ras;
    std::array<int, 3> from;   // the axis each header axis's coordinate is read from
    std::array<double, 3> flip_end;  // dim - 1 where that axis flips, else 0
    std::array<bool, 3> flips;

    glm::dvec3 operator()(const glm::dvec3 &voxmm) const {
        const glm::dvec3 q = voxmm / voxel_size - 0.5;
        glm::dvec3 v;
        for (int i = 0; i < 3; ++i) v[i] = flips[i] ? flip_end[i] - q[from[i]] : q[from[i]];
        glm::dvec3 r;
        for (int i = 0; i < 3; ++i)
            r[i] = vox_to_ras[4 * i] * v.x + vox_to_ras[4 * i + 1] * v.y + vox_to_ras[4 * i + 2] * v.z +
                   vox_to_ras[4 * i + 3];
        return r;
    }
};

struct TrkHeader {
    Words words{};
    int scalars = 0;
    int properties = 0;
    std::uint32_t count = 0;  // 0: not recorded
    PointMap map{};
};

Words byte_order(const char *h, const std::string &source) {
    if (std::memcmp(h, "TRACK", 5) != 0) fail(source, "not a .trk file: it does not begin with \"TRACK\"");
    const Words little{std::endian::native != std::endian::little}, big{std::endian::native != std::endian::big};
    if (little.i32(h + kHeaderSize) == std::int32_t(kTrkHeaderBytes)) return little;
    if (big.i32(h + kHeaderSize) == std::int32_t(kTrkHeaderBytes)) return big;
    fail(source, "hdr_size must be 1000 in either byte order, got " + std::to_string(little.i32(h + kHeaderSize)));
}

std::array<double, 16> vox_to_ras(const char *h, const Words &w, const std::string &source,
                                  std::vector<std::string> *warnings) {
    std::array<double, 16> a{};
    for (int i = 0; i < 16; ++i) a[i] = w.f32(h + kVoxToRas + 4 * i);
    for (int i = 0; i < 16; ++i)
        if (!std::isfinite(a[i])) fail(source, "vox_to_ras[" + std::to_string(i / 4) + "][" + std::to_string(i % 4) +
                                                   "] must be finite, got " + number(a[i]));
    if (a[15] != 0) return a;
    if (warnings) warnings->push_back(source + ": vox_to_ras is not recorded: taken as the identity");
    return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

PointMap point_map(const char *h, const Words &w, const std::string &source, std::vector<std::string> *warnings) {
    PointMap map{};
    static const char *const kAxes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
        map.voxel_size[i] = w.f32(h + kVoxelSize + 4 * i);
        if (!(map.voxel_size[i] > 0) || !std::isfinite(map.voxel_size[i]))
            fail(source, std::string("voxel_size's ") + kAxes[i] + " must be > 0, got " + number(map.voxel_size[i]));
    }
    map.vox_to_ras = vox_to_ras(h, w, source, warnings);
    std::string_view order(h + kVoxelOrder, 3);
    if (order[0] == '\0') {
        if (warnings) warnings->push_back(source + ": voxel_order is not recorded: taken as LPS");
        order = "LPS";
    }
    const Orientation header = orientation_of(order, source), affine = orientation_of(map.vox_to_ras, source);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            if (affine[j].world != header[i].world) continue;
            map.from[i] = j;
            map.flips[i] = header[i].sign != affine[j].sign;
            map.flip_end[i] = double(w.i16(h + kDim + 2 * i)) - 1;
        }
    }
    return map;
}

TrkHeader parse_header(const ByteSource &bytes, const std::string &source, std::vector<std::string> *warnings) {
    if (bytes.size() < kTrkHeaderBytes)
        fail(source, "is " + std::to_string(bytes.size()) + " bytes, shorter than a .trk header's 1000");
    char h[kTrkHeaderBytes];
    bytes.read(0, kTrkHeaderBytes, h);
    TrkHeader header;
    header.words = byte_order(h, source);
    header.scalars = header.words.i16(h + kScalars);
    header.properties = header.words.i16(h + kProperties);
    if (header.scalars < 0) fail(source, "n_scalars must be >= 0, got " + std::to_string(header.scalars));
    if (header.properties < 0) fail(source, "n_properties must be >= 0, got " + std::to_string(header.properties));
    const std::int32_t count = header.words.i32(h + kCount);
    if (count < 0) fail(source, "n_count must be >= 0 (0: not recorded), got " + std::to_string(count));
    header.count = std::uint32_t(count);
    header.map = point_map(h, header.words, source, warnings);
    return header;
}

// Names the file's coordinate where it is not one, else the world's that it gives.
[[noreturn]] void fail_point(const glm::dvec3 &voxmm, const glm::dvec3 &world, const std::string &where,
                             std::int32_t k, std::uint64_t at) {
    const std::string place = where + ", point " + std::to_string(k + 1) + " (byte " + std::to_string(at) + ")";
    if (!point_in_range(voxmm)) cylcast::fail_point(voxmm, place);
    cylcast::fail_point(world, place + ", in world mm");
}

// Streamline `index` (from 0) to the sink; `points` counts those read so far.
void read_streamline(SequentialReader &in, const TrkHeader &header, const std::string &source, std::uint64_t index,
                     std::uint64_t &points, PointSink &sink) {
    const std::uint64_t at = in.position();
    const std::string where = source + ": streamline " + std::to_string(index + 1);
    if (in.left() < 4) fail(where, "truncated: its point count is cut off at byte " + std::to_string(at));
    const std::int32_t n = header.words.i32(in.take(4));
    if (n < 0) fail(where, "its point count (byte " + std::to_string(at) + ") must be >= 0, got " + std::to_string(n));
    const std::uint64_t stride = 4 * (3 + std::uint64_t(header.scalars));
    const std::uint64_t bytes = stride * std::uint64_t(n) + 4 * std::uint64_t(header.properties);
    if (bytes > in.left()) {
        fail(where, "truncated: " + std::to_string(n) + " points need " + std::to_string(bytes) +
                        " bytes from byte " + std::to_string(at + 4) + ", the file has " + std::to_string(in.left()));
    }
    if (points + std::uint64_t(n) + index >= kMaxTractogramPoints) {
        fail(where, "the file holds more than " + std::to_string(kMaxTractogramPoints) +
                        " points and streamlines, the most a tractogram may");
    }
    for (std::int32_t k = 0; k < n; ++k) {
        const char *p = in.take(std::size_t(stride));
        const glm::dvec3 voxmm{header.words.f32(p), header.words.f32(p + 4), header.words.f32(p + 8)};
        const glm::dvec3 world = header.map(voxmm);
        if (!point_in_range(voxmm) || !point_in_range(world)) fail_point(voxmm, world, where, k, in.position() - stride);
        sink.point(glm::vec3(world));
    }
    points += std::uint64_t(n);
    if (header.properties > 0) in.take(4 * std::size_t(header.properties));
    sink.end_line();
}

void scan(const ByteSource &bytes, const std::string &source, std::vector<std::string> *warnings, PointSink &sink) {
    const TrkHeader header = parse_header(bytes, source, warnings);
    SequentialReader in(bytes, kTrkHeaderBytes);
    std::uint64_t lines = 0, points = 0;
    while (in.left() > 0) read_streamline(in, header, source, lines++, points, sink);
    if (header.count != 0 && header.count != lines) {
        fail(source, "n_count: the header says " + std::to_string(header.count) + " streamlines, the file holds " +
                         std::to_string(lines));
    }
}

Streamlines parse(const ByteSource &bytes, const std::string &source, std::vector<std::string> *warnings) {
    // At most one point a 12 bytes after the header: reserved once, so never copied.
    const std::uint64_t data = bytes.size() > kTrkHeaderBytes ? bytes.size() - kTrkHeaderBytes : 0;
    HoldingSink sink(std::size_t(std::min<std::uint64_t>(data / 12, kMaxTractogramPoints)));
    scan(bytes, source, warnings, sink);
    return std::move(sink.lines);
}

}  // namespace

Streamlines parse_trk(std::string_view bytes, const std::string &source, std::vector<std::string> *warnings) {
    return parse(*memory_source(bytes), source, warnings);
}

Streamlines load_trk(const std::filesystem::path &path, std::vector<std::string> *warnings) {
    return parse(*file_source(path), path.string(), warnings);
}

PointScan trk_scan(const std::filesystem::path &path) {
    return [path](PointSink &sink) { scan(*file_source(path), path.string(), nullptr, sink); };
}

}  // namespace cylcast
