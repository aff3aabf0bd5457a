// The tractogram importers (src/import/tck.cpp, trk.cpp, streamlines.cpp): every rule of
// docs/importers.md#tractograms and every error of docs/bad-input.md's tractogram
// section, by its exact text, on files built here byte by byte in both byte orders.
#include "import/streamlines.h"
#include "import/tck.h"
#include "import/trk.h"

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "import/import.h"
#include "util/error.h"

namespace cylcast {
namespace {

using Triplet = std::array<double, 3>;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const Triplet kEndLine{kNan, kNan, kNan}, kEndFile{kInf, kInf, kInf};

template <class Word>
void put(std::string &out, Word w, bool big) {
    if (big != (std::endian::native == std::endian::big)) {
        if constexpr (sizeof(Word) == 2) w = __builtin_bswap16(w);
        if constexpr (sizeof(Word) == 4) w = __builtin_bswap32(w);
        if constexpr (sizeof(Word) == 8) w = __builtin_bswap64(w);
    }
    out.append(reinterpret_cast<const char *>(&w), sizeof w);
}

void put_float(std::string &out, double x, bool big, bool wide) {
    if (wide) put(out, std::bit_cast<std::uint64_t>(x), big);
    else put(out, std::bit_cast<std::uint32_t>(float(x)), big);
}

std::string tck(const std::vector<Triplet> &triplets, const std::string &datatype = "Float32LE",
                const std::string &extra = "") {
    const bool big = datatype.ends_with("BE"), wide = datatype.starts_with("Float64");
    const std::string start = "mrtrix tracks\ndatatype: " + datatype + "\n" + extra + "file: . ";
    std::size_t offset = start.size() + 2 + 5;  // "NN\nEND\n"
    if (offset >= 100) ++offset;
    std::string head = start + std::to_string(offset) + "\nEND\n";
    EXPECT_EQ(head.size(), offset);
    for (const Triplet &t : triplets)
        for (const double x : t) put_float(head, x, big, wide);
    return head;
}

// Two streamlines, of three points and of one, as MRtrix writes them.
const std::vector<Triplet> kTwoLines{{1, 2, 3}, {4, 5, 6}, {7, 8.5, -9}, kEndLine, {10, 11, 12}, kEndLine, kEndFile};

// The message a reader refuses the bytes with.
template <class Parse>
std::string error_of(Parse &&parse) {
    try {
        parse();
    } catch (const InputError &e) {
        return e.what();
    }
    return "no error";
}

std::string tck_error(const std::string &bytes) {
    return error_of([&] { parse_tck(bytes, "t.tck"); });
}

// The bytes as a file in the test's temporary folder; its path.
std::string written(const std::string &name, const std::string &bytes) {
    const std::string path = ::testing::TempDir() + "/" + name;
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    return path;
}

TEST(Tck, EveryDatatypeGivesTheSamePoints) {
    for (const char *type : {"Float32LE", "Float32BE", "Float64LE", "Float64BE", "float32le"}) {
        const Streamlines lines = parse_tck(tck(kTwoLines, type), "t.tck");
        ASSERT_EQ(lines.count(), 2u) << type;
        EXPECT_EQ(lines.ends, (std::vector<std::uint64_t>{3, 4})) << type;
        ASSERT_EQ(lines.points.size(), 4u);
        EXPECT_EQ(lines.points[2], glm::vec3(7, 8.5f, -9)) << type;
        EXPECT_EQ(lines.points[3], glm::vec3(10, 11, 12)) << type;
    }
}

TEST(Tck, KeysOfAnyCaseTheCountAndBytesAfterTheEndAreRead) {
    std::string bytes = tck(kTwoLines, "Float32LE", "Count: 2\ncommand_history: tckgen a.mif b.tck\nroi: x:y\n");
    bytes += "trailing bytes after the end triplet";
    EXPECT_EQ(parse_tck(bytes, "t.tck").count(), 2u);
}

TEST(Tck, ALastStreamlineWithoutItsNanTripletAndEmptyOnesAreStreamlines) {
    const Streamlines lines = parse_tck(tck({kEndLine, {1, 1, 1}, {2, 2, 2}, kEndFile}), "t.tck");
    EXPECT_EQ(lines.ends, (std::vector<std::uint64_t>{0, 2}));
}

TEST(Tck, BrokenFilesAreRefusedSayingWhatIsWrong) {
    const std::string good = tck(kTwoLines);
    EXPECT_EQ(tck_error("mrtrix image\nEND\n"),
              "t.tck: not a .tck file: its first line must be \"mrtrix tracks\", got \"mrtrix image\"");
    EXPECT_EQ(tck_error("mrtrix tracks\ndatatype: Float32LE\nfile: . 40\n"),
              "t.tck: the header has no END line: it runs to the end of the file");
    EXPECT_EQ(tck_error("mrtrix tracks\ndatatype: Float32LE\nfile: . 40\nEND"),
              "t.tck: the header's END line is the end of the file: there are no points after it");
    EXPECT_EQ(tck_error("mrtrix tracks\nfile: . 30\nEND\n"),
              "t.tck: the header has no datatype line (such as \"datatype: Float32LE\")");
    EXPECT_EQ(tck_error("mrtrix tracks\ndatatype: Float32LE\nEND\n"),
              "t.tck: the header has no file line (such as \"file: . 1024\")");
    EXPECT_EQ(tck_error(tck(kTwoLines, "Int16")),
              "t.tck: datatype must be Float32LE, Float32BE, Float64LE or Float64BE, got Int16");
    EXPECT_EQ(tck_error("mrtrix tracks\ndatatype: Float32LE\nfile: . 99999\nEND\n"),
              "t.tck: file: the points' offset 99999 lies beyond the file's 52 bytes");
    EXPECT_EQ(tck_error("mrtrix tracks\ndatatype: Float32LE\nfile: . 10\nEND\n"),
              "t.tck: file: the points' offset 10 lies inside the header, which ends at byte 49");
    EXPECT_EQ(tck_error("mrtrix tracks\ndatatype: Float32LE\nfile: other.dat 0\nEND\n"),
              "t.tck: line 3: file must be \". OFFSET\" (the points in this file; a separate data file is not "
              "read), got \"other.dat 0\"");
    EXPECT_EQ(tck_error("mrtrix tracks\ndatatype: Float32LE\nno colon here\nfile: . 62\nEND\n"),
              "t.tck: line 3: a header line is \"key: value\", got \"no colon here\"");
    EXPECT_EQ(tck_error(tck(kTwoLines, "Float32LE", "count: 3\n")),
              "t.tck: count: the header says 3 streamlines, the file holds 2");
    EXPECT_EQ(tck_error(tck(kTwoLines, "Float32LE", "count: -1\n")),
              "t.tck: line 3: count must be a whole number, got -1");
    EXPECT_EQ(tck_error(good.substr(0, good.size() - 12)),
              "t.tck: truncated: the points end after 4 points without the end-of-file triplet (three infinities)");
    EXPECT_EQ(tck_error(good.substr(0, good.size() - 5)),
              "t.tck: truncated: the points end in the middle of a triplet (79 bytes of points are not a whole "
              "number of 12-byte triplets)");
}

TEST(Tck, PointsMustBeCoordinatesOrDelimiters) {
    EXPECT_EQ(tck_error(tck({{1, 2, 3}, {kNan, 0, 0}, kEndFile})),
              "t.tck: streamline 1, point 2 (byte 61): three NaNs end a streamline and three infinities the file; "
              "one alone is not a coordinate, got nan, 0, 0");
    EXPECT_EQ(tck_error(tck({{1, 2, 3}, kEndLine, {0, 2e9, 0}, kEndFile})),
              "t.tck: streamline 2, point 1 (byte 73): y must be finite and within 1e9, got 2e+09");
}

TEST(Tck, ALoadedFileIsTheParsedBytes) {
    const std::string bytes = tck(kTwoLines, "Float64BE");
    const std::string path = written("two.tck", bytes);
    const Streamlines loaded = load_tck(path), parsed = parse_tck(bytes, path);
    EXPECT_EQ(loaded.ends, parsed.ends);
    EXPECT_EQ(std::vector<glm::vec3>(loaded.points.begin(), loaded.points.end()),
              std::vector<glm::vec3>(parsed.points.begin(), parsed.points.end()));
    EXPECT_EQ(error_of([] { load_tck("/dev/null"); }),
              "/dev/null: is not a regular file (a tractogram is read at offsets)");
}

// ---- .trk ------------------------------------------------------------------------

struct TrkSpec {
    bool big = false;
    std::array<std::int16_t, 3> dim{10, 20, 30};
    std::array<float, 3> voxel_size{2, 2, 2};
    std::array<float, 16> vox_to_ras{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    std::string order = "RAS";
    std::int16_t scalars = 0, properties = 0;
    std::int32_t count = 0, header_size = 1000;
};

std::string trk(const TrkSpec &spec, const std::vector<std::vector<Triplet>> &lines) {
    std::string h(1000, '\0');
    std::memcpy(h.data(), "TRACK", 5);
    const auto at = [&](std::size_t offset, auto word) {
        std::string w;
        put(w, word, spec.big);
        h.replace(offset, w.size(), w);
    };
    for (int i = 0; i < 3; ++i) at(6 + 2 * i, std::uint16_t(spec.dim[i]));
    for (int i = 0; i < 3; ++i) at(12 + 4 * i, std::bit_cast<std::uint32_t>(spec.voxel_size[i]));
    at(36, std::uint16_t(spec.scalars));
    at(238, std::uint16_t(spec.properties));
    for (int i = 0; i < 16; ++i) at(440 + 4 * i, std::bit_cast<std::uint32_t>(spec.vox_to_ras[i]));
    h.replace(948, spec.order.size(), spec.order);
    at(988, std::uint32_t(spec.count));
    at(992, std::uint32_t(2));
    at(996, std::uint32_t(spec.header_size));
    for (const auto &line : lines) {
        put(h, std::uint32_t(line.size()), spec.big);
        for (const Triplet &p : line) {
            for (const double x : p) put_float(h, x, spec.big, false);
            for (int s = 0; s < spec.scalars; ++s) put_float(h, 99, spec.big, false);
        }
        for (int s = 0; s < spec.properties; ++s) put_float(h, 77, spec.big, false);
    }
    return h;
}

std::string trk_error(const std::string &bytes) {
    return error_of([&] { parse_trk(bytes, "t.trk"); });
}

TEST(Trk, PointsGoFromVoxelMmToVoxelCentresThenByVoxToRasInEitherByteOrder) {
    for (const bool big : {false, true}) {
        TrkSpec spec;
        spec.big = big;
        spec.scalars = 2;
        spec.properties = 3;
        spec.count = 2;
        spec.vox_to_ras = {2, 0, 0, -10, 0, 2, 0, 5, 0, 0, 2, 1, 0, 0, 0, 1};
        const Streamlines lines = parse_trk(trk(spec, {{{1, 3, 5}, {3, 3, 5}}, {{9, 9, 9}}}), "t.trk");
        ASSERT_EQ(lines.ends, (std::vector<std::uint64_t>{2, 3})) << big;
        // (1, 3, 5) / 2 - 0.5 = (0, 1, 2) voxels, then 2 mm a voxel from (-10, 5, 1).
        EXPECT_EQ(lines.points[0], glm::vec3(-10, 7, 5)) << big;
        EXPECT_EQ(lines.points[1], glm::vec3(-8, 7, 5)) << big;
        EXPECT_EQ(lines.points[2], glm::vec3(-2, 13, 9)) << big;
    }
}

TEST(Trk, AVoxelOrderOtherThanTheAffinesFlipsThatAxisAsNibabelDoes) {
    TrkSpec spec;
    spec.order = "LAS";  // x runs left in the file, right in vox_to_ras: x' = (dim - 1) - x
    spec.voxel_size = {1, 1, 1};
    const Streamlines lines = parse_trk(trk(spec, {{{2.5, 0.5, 0.5}}}), "t.trk");
    EXPECT_EQ(lines.points[0], glm::vec3(7, 0, 0));
}

TEST(Trk, WhatIsNotRecordedIsTakenAsNibabelTakesItAndSaidSo) {
    TrkSpec spec;
    spec.vox_to_ras = {};
    spec.order = std::string(3, '\0');
    std::vector<std::string> warnings;
    const Streamlines lines = parse_trk(trk(spec, {{{4.5, 2.5, 0.5}}}), "t.trk", &warnings);
    EXPECT_EQ(warnings, (std::vector<std::string>{"t.trk: vox_to_ras is not recorded: taken as the identity",
                                                  "t.trk: voxel_order is not recorded: taken as LPS"}));
    // (4.5, 2.5, 0.5) / 2 - 0.5 = (1.75, 0.75, -0.25) voxels; LPS against the identity's
    // RAS: x and y flip, over 10 and 20 voxels.
    EXPECT_EQ(lines.points[0], glm::vec3(9 - 1.75f, 19 - 0.75f, -0.25f)) << "LPS flips";
}

TEST(Trk, BrokenFilesAreRefusedSayingWhatIsWrong) {
    TrkSpec spec;
    const std::string good = trk(spec, {{{1, 1, 1}, {2, 2, 2}}});
    EXPECT_EQ(trk_error(good.substr(0, 999)), "t.trk: is 999 bytes, shorter than a .trk header's 1000");
    EXPECT_EQ(trk_error("TRACX" + good.substr(5)), "t.trk: not a .trk file: it does not begin with \"TRACK\"");
    spec.header_size = 1001;
    EXPECT_EQ(trk_error(trk(spec, {})), "t.trk: hdr_size must be 1000 in either byte order, got 1001");
    spec.header_size = 1000;
    EXPECT_EQ(trk_error(good.substr(0, 1002)),
              "t.trk: streamline 1: truncated: its point count is cut off at byte 1000");
    EXPECT_EQ(trk_error(good.substr(0, good.size() - 1)),
              "t.trk: streamline 1: truncated: 2 points need 24 bytes from byte 1004, the file has 23");
    spec.count = 5;
    EXPECT_EQ(trk_error(trk(spec, {{{1, 1, 1}}})), "t.trk: n_count: the header says 5 streamlines, the file holds 1");
    spec.count = 0;
    spec.voxel_size[1] = 0;
    EXPECT_EQ(trk_error(trk(spec, {})), "t.trk: voxel_size's y must be > 0, got 0");
    spec.voxel_size[1] = 1;
    spec.order = "RAR";
    EXPECT_EQ(trk_error(trk(spec, {})),
              "t.trk: voxel_order must name each axis once from R or L, A or P, S or I, got RAR");
    spec.order = "RAS";
    spec.vox_to_ras = {0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    EXPECT_EQ(trk_error(trk(spec, {})), "t.trk: vox_to_ras is singular: column 1 maps to no world axis");
    spec.vox_to_ras = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    std::string negative = trk(spec, {});
    put(negative, std::uint32_t(-3), false);
    EXPECT_EQ(trk_error(negative), "t.trk: streamline 1: its point count (byte 1000) must be >= 0, got -3");
    EXPECT_EQ(trk_error(trk(spec, {{{1, 1, 1}, {1, std::nan(""), 1}}})),
              "t.trk: streamline 1, point 2 (byte 1016): y must be finite and within 1e9, got nan");
    spec.vox_to_ras[0] = 1e6;
    EXPECT_EQ(trk_error(trk(spec, {{{1, 1, 1}, {4000, 1, 1}}})),
              "t.trk: streamline 1, point 2 (byte 1016), in world mm: x must be finite and within 1e9, got 1.9995e+09");
}

// ---- streamlines as tubes -------------------------------------------------------

Streamlines lines_of(const std::vector<std::vector<glm::vec3>> &lines) {
    Streamlines out;
    for (const auto &line : lines) {
        out.points.insert(out.points.end(), line.begin(), line.end());
        out.ends.push_back(out.points.size());
    }
    return out;
}

TEST(Streamlines, EachIsATubeOfRoundJointsInItsDirectionsColours) {
    const Streamlines lines = lines_of({{{0, 0, 0}, {3, 0, 0}, {3, 4, 0}}, {{0, 0, 5}}});
    const Scene scene = streamline_scene(lines, {}, "t.tck", nullptr);
    ASSERT_EQ(scene.cylinders.size(), 3u);
    const CylinderDesc &a = scene.cylinders[0], &b = scene.cylinders[1], &ball = scene.cylinders[2];
    EXPECT_EQ(a.color, glm::vec3(1, 0, 0));
    EXPECT_EQ(b.color, glm::vec3(0, 1, 0));
    EXPECT_EQ(a.ends, (Ends{End::round, End::round}));
    EXPECT_EQ(a.object, 0u);
    EXPECT_EQ(b.object, 0u);
    EXPECT_EQ(ball.object, 1u);
    EXPECT_TRUE(ball.sphere());
    // The default radius: 1/1000 of the diagonal of the box (0, 0, 0)-(3, 4, 5).
    EXPECT_FLOAT_EQ(a.radius, float(1e-3 * std::sqrt(50.0)));
    EXPECT_EQ(ball.radius, a.radius);
}

TEST(Streamlines, ADiagonalSegmentsColourIsItsDirectionReadAsSrgb) {
    const Scene scene = streamline_scene(lines_of({{{0, 0, 0}, {1, 1, 0}}}), {}, "t.tck", nullptr);
    const double srgb = 1 / std::sqrt(2.0), linear = std::pow((srgb + 0.055) / 1.055, 2.4);
    EXPECT_FLOAT_EQ(scene.cylinders[0].color.x, float(linear));
    EXPECT_FLOAT_EQ(scene.cylinders[0].color.y, float(linear));
    EXPECT_EQ(scene.cylinders[0].color.z, 0.0f);
}

TEST(Streamlines, EveryKeepsEachKthPointAndTheLast) {
    std::vector<glm::vec3> line;
    for (int i = 0; i < 10; ++i) line.push_back({float(i), float(i * i), 0});
    StreamlineOptions options;
    options.every = 4;
    options.radius = 0.5f;
    const Scene scene = streamline_scene(lines_of({line}), options, "t.tck", nullptr);
    ASSERT_EQ(scene.cylinders.size(), 3u);  // points 0, 4, 8 and 9
    EXPECT_EQ(scene.cylinders[0].top, line[4]);
    EXPECT_EQ(scene.cylinders[1].top, line[8]);
    EXPECT_EQ(scene.cylinders[2].top, line[9]);
    EXPECT_EQ(scene.cylinders[0].radius, 0.5f);
}

TEST(Streamlines, MaxStreamlinesTakesAnEvenSampleAndOneColourGoesToAll) {
    std::vector<std::vector<glm::vec3>> many;
    for (int s = 0; s < 10; ++s) many.push_back({{float(s), 0, 0}, {float(s), 1, 0}});
    StreamlineOptions options;
    options.max_streamlines = 4;
    options.color = glm::vec3(0.2f, 0.3f, 0.4f);
    const Scene scene = streamline_scene(lines_of(many), options, "t.tck", nullptr);
    ASSERT_EQ(scene.cylinders.size(), 4u);
    std::vector<float> xs;
    for (const CylinderDesc &c : scene.cylinders) {
        xs.push_back(c.base.x);
        EXPECT_EQ(c.color, *options.color);
    }
    EXPECT_EQ(xs, (std::vector<float>{0, 2, 5, 7}));
}

TEST(Streamlines, NothingToDrawSaysSo) {
    std::vector<std::string> warnings;
    const Scene scene = streamline_scene(lines_of({{}, {}}), {}, "t.tck", &warnings);
    EXPECT_TRUE(scene.cylinders.empty());
    EXPECT_EQ(warnings, (std::vector<std::string>{"t.tck: 2 streamlines and 0 points: nothing to draw"}));
}

TEST(Streamlines, AnEmptyTractogramLoadsAsAnEmptySceneWithAWarning) {
    const std::string path = written("empty.tck", tck({kEndFile}, "Float32LE", "count: 0\n"));
    std::vector<std::string> warnings;
    InputOptions options;
    options.warnings = &warnings;
    const Scene scene = load_input(path, options);
    EXPECT_TRUE(scene.cylinders.empty());
    EXPECT_EQ(warnings, (std::vector<std::string>{path + ": 0 streamlines and 0 points: nothing to draw"}));
}

// Shares of a file, read in two passes, are the whole file's pieces to the bit, each
// with its index: for .tck and .trk, with and without --every and --max-streamlines,
// and shares that fall inside one streamline or hold none.
TEST(Streamlines, SharesReadInTwoPassesMakeTheWholeToTheBit) {
    std::vector<std::vector<Triplet>> lines;
    std::vector<Triplet> triplets;
    for (int s = 0; s < 9; ++s) {
        lines.emplace_back();
        for (int k = 0; k < (s * 7) % 12; ++k) {  // 0 to 11 points, a repeated one
            const Triplet p{s + 0.1 * k, std::sin(0.3 * k + s), k == 3 ? 0.25 * 2 : 0.25 * k};
            lines.back().push_back(p);
            triplets.push_back(p);
        }
        triplets.push_back(kEndLine);
    }
    triplets.push_back(kEndFile);
    const std::string tck_path = written("shares.tck", tck(triplets));
    const std::string trk_path = written("shares.trk", trk(TrkSpec{}, lines));
    for (const std::string &path : {tck_path, trk_path}) {
        const bool is_tck = path == tck_path;
        const Streamlines all = is_tck ? load_tck(path) : load_trk(path);
        for (const auto &[every, most] : {std::pair{1u, 0ull}, {3u, 0ull}, {1u, 5ull}, {2u, 4ull}}) {
            StreamlineOptions options;
            options.every = every;
            options.max_streamlines = most;
            const Scene whole = streamline_scene(all, options, path, nullptr);
            for (unsigned count : {1u, 2u, 3u, 7u, 200u}) {
                std::size_t next = 0;
                for (unsigned index = 0; index < count; ++index) {
                    const Scene share = streamline_share(is_tck ? tck_scan(path) : trk_scan(path), options,
                                                         {index, count}, path);
                    ASSERT_EQ(share.indices.size(), share.cylinders.size());
                    for (std::size_t k = 0; k < share.cylinders.size(); ++k, ++next) {
                        ASSERT_EQ(share.indices[k], next) << path << " every " << every << " share " << index;
                        const CylinderDesc &a = share.cylinders[k], &b = whole.cylinders[next];
                        EXPECT_TRUE(a.base == b.base && a.top == b.top && a.color == b.color && a.ends == b.ends &&
                                    a.object == b.object && std::memcmp(&a.radius, &b.radius, 4) == 0)
                            << path << " piece " << next;
                    }
                }
                EXPECT_EQ(next, whole.cylinders.size()) << path << " in " << count;
            }
        }
    }
}

}  // namespace
}  // namespace cylcast
