// Images (src/image): AOV encodings, PNG and PFM files, atomic writes, and the diff.
#include <gtest/gtest.h>
#include <libdeflate.h>

#include <algorithm>
#include <functional>

#include <bit>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "image/frame_compare.h"
#include "image/image_diff.h"
#include "image/image_file.h"
#include "util/output_file.h"
#include "util/error.h"
#include "bytes_read.h"

namespace {

using namespace cylcast;
namespace fs = std::filesystem;

fs::path temp_dir() {
    fs::path dir = fs::temp_directory_path() / ("cylcast_image_test_" + std::to_string(::getpid()));
    fs::remove_all(dir);  // what a failed test before this one left
    fs::create_directories(dir);
    return dir;
}

Frame two_pixel_frame() {
    Frame f;
    f.width = 2;
    f.height = 1;
    f.pixels.resize(2);
    f.pixels[0] = {glm::vec3(1, 0.5f, 0), 3.5f, glm::vec3(0, 0, 1), 1 + 2 * 256 + 3 * 65536};
    f.pixels[1] = {glm::vec3(0.2f), std::numeric_limits<float>::infinity(), glm::vec3(0), 0};
    return f;
}

TEST(Aov, IdsAreRgbLittleEndian) {
    Image ids = aov_image(two_pixel_frame(), Aov::id, true);
    ASSERT_EQ(ids.channels, 3u);
    EXPECT_EQ(ids.bytes[0], 1);
    EXPECT_EQ(ids.bytes[1], 2);
    EXPECT_EQ(ids.bytes[2], 3);
    EXPECT_EQ(decode_ids(ids), (std::vector<std::uint32_t>{1 + 2 * 256 + 3 * 65536, 0}));
}

TEST(Aov, ColorIsSrgbEncoded) {
    EXPECT_EQ(srgb_encode(0), 0);
    EXPECT_EQ(srgb_encode(1), 255);
    EXPECT_EQ(srgb_encode(0.5f), 188);  // 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354
    EXPECT_EQ(srgb_encode(0.001f), 3);  // linear segment: 12.92 * 0.001 * 255 = 3.29
    EXPECT_EQ(srgb_encode(7), 255);
    Image c = aov_image(two_pixel_frame(), Aov::color, true);
    EXPECT_EQ(c.bytes[0], 255);
    EXPECT_EQ(c.bytes[1], 188);
}

TEST(Aov, NormalsAndDepth) {
    Image n = aov_image(two_pixel_frame(), Aov::normal, true);
    EXPECT_EQ(n.bytes[0], 128);  // 0 -> 127.5, rounded
    EXPECT_EQ(n.bytes[2], 255);
    Image d = aov_image(two_pixel_frame(), Aov::depth, false);
    ASSERT_EQ(d.channels, 1u);
    EXPECT_EQ(d.samples[0], 3.5f);
    EXPECT_TRUE(std::isinf(d.samples[1]));
}

TEST(Aov, LossyEncodingsAreRefused) {
    EXPECT_THROW(aov_image(two_pixel_frame(), Aov::id, false), InputError);
    EXPECT_THROW(aov_image(two_pixel_frame(), Aov::id, false, true), InputError);
}

TEST(ImageFile, PngAndPfmRoundTrip) {
    fs::path dir = temp_dir();
    Image c = aov_image(two_pixel_frame(), Aov::color, true);
    write_image(dir / "c.png", c);
    Image back = read_image(dir / "c.png");
    EXPECT_EQ(back.bytes, c.bytes);
    EXPECT_TRUE(back.eight_bit);

    Frame tall;
    tall.width = 1;
    tall.height = 2;
    tall.pixels = two_pixel_frame().pixels;
    Image d = aov_image(tall, Aov::depth, false);
    write_image(dir / "d.PFM", d);
    Image dback = read_image(dir / "d.PFM");
    ASSERT_EQ(dback.samples.size(), 2u);
    EXPECT_EQ(dback.samples[0], 3.5f);  // rows come back in top-down order
    EXPECT_TRUE(std::isinf(dback.samples[1]));
    fs::remove_all(dir);
}

TEST(ImageFile, PfmIsBottomUpLittleEndian) {
    fs::path dir = temp_dir();
    Image d{1, 2, 1, false, {1.0f, 2.0f}};
    write_image(dir / "d.pfm", d);
    std::ifstream in(dir / "d.pfm", std::ios::binary);
    std::string content((std::istreambuf_iterator<char>(in)), {});
    ASSERT_EQ(content.substr(0, 12), "Pf\n1 2\n-1.0\n");
    float first;
    std::memcpy(&first, content.data() + 12, 4);
    EXPECT_EQ(first, 2.0f);
    fs::remove_all(dir);
}

TEST(ImageFile, WritesAreAtomicAndKeepPermissions) {
    fs::path dir = temp_dir();
    Image c = aov_image(two_pixel_frame(), Aov::color, true);
    write_image(dir / "out.png", c);
    struct stat st {};
    ASSERT_EQ(::stat((dir / "out.png").c_str(), &st), 0);
    mode_t mask = umask(0);
    umask(mask);
    EXPECT_EQ(st.st_mode & 0777, 0666 & ~mask);
    // A float image cannot go to a PNG: the old file stays, and no temporary is left.
    EXPECT_THROW(write_image(dir / "out.png", aov_image(two_pixel_frame(), Aov::depth, false)), InputError);
    EXPECT_EQ(read_image(dir / "out.png").bytes, c.bytes);
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
    fs::remove_all(dir);
}

TEST(ImageFile, BadPathsAndFiles) {
    fs::path dir = temp_dir();
    Image c = aov_image(two_pixel_frame(), Aov::color, true);
    EXPECT_THROW(write_image(dir / "missing" / "out.png", c), InputError);
    EXPECT_THROW(write_image(dir / "out.jpg", c), InputError);
    EXPECT_THROW(read_image(dir / "none.png"), InputError);
    EXPECT_THROW(read_image(dir), InputError);
    std::ofstream(dir / "junk.png") << "not a png";
    EXPECT_THROW(read_image(dir / "junk.png"), InputError);
    for (const char *header_only : {"PF 1 1 -1.0", "PF\n1 1\n", "PF", "Pf\n0 1\n-1.0\n", "PF\n1 1\n1.0\n"}) {
        std::ofstream(dir / "header.pfm") << header_only;
        EXPECT_THROW(read_image(dir / "header.pfm"), InputError) << header_only;
    }
    std::ofstream(dir / "short.pfm") << "PF\n4 4\n-1.0\n1234";
    try {
        read_image(dir / "short.pfm");
        ADD_FAILURE() << "a truncated PFM was accepted";
    } catch (const InputError &e) {
        EXPECT_NE(std::string(e.what()).find("short.pfm"), std::string::npos);
    }
    fs::remove_all(dir);
}

// ---- replacing the output ---------------------------------------------------------

std::vector<std::string> names_in(const fs::path &dir) {
    std::vector<std::string> names;
    for (const fs::directory_entry &e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

mode_t mode_of(const fs::path &path) {
    struct stat st {};
    EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
    return st.st_mode & 07777;
}

mode_t plain_create_mode() {
    mode_t mask = umask(0);
    umask(mask);
    return 0666 & ~mask;
}

std::string input_error(const std::function<void()> &call) {
    try {
        call();
    } catch (const InputError &e) {
        return e.what();
    }
    ADD_FAILURE() << "no InputError";
    return "";
}

// Through a link, as cp and sed -i write: the file it names is replaced, the link stays.
TEST(ImageFile, WritesThroughASymbolicLink) {
    fs::path dir = temp_dir();
    Image c = aov_image(two_pixel_frame(), Aov::color, true);
    std::ofstream(dir / "real.png") << "old";
    fs::create_symlink("real.png", dir / "link.png");
    write_image(dir / "link.png", c);
    ASSERT_TRUE(fs::is_symlink(dir / "link.png"));
    EXPECT_EQ(fs::read_symlink(dir / "link.png"), "real.png");
    EXPECT_EQ(read_image(dir / "real.png").bytes, c.bytes);
    EXPECT_EQ(names_in(dir), (std::vector<std::string>{"link.png", "real.png"}));
    fs::remove_all(dir);
}

// A private file stays private; set-id and sticky bits are not carried over.
TEST(ImageFile, ReplacingAFileKeepsItsPermissionBits) {
    fs::path dir = temp_dir();
    Image c = aov_image(two_pixel_frame(), Aov::color, true);
    for (mode_t mode : {0600, 0640, 0755, 04755}) {
        std::ofstream(dir / "out.png") << "old";
        ASSERT_EQ(::chmod((dir / "out.png").c_str(), mode), 0);
        write_image(dir / "out.png", c);
        EXPECT_EQ(mode_of(dir / "out.png"), mode & 0777) << std::oct << mode;
        EXPECT_EQ(read_image(dir / "out.png").bytes, c.bytes);
    }
    EXPECT_EQ(names_in(dir), std::vector<std::string>{"out.png"});
    fs::remove_all(dir);
}

// Each relative target is resolved against its own link's folder, to the chain's end.
TEST(ImageFile, FollowsAChainOfLinks) {
    fs::path dir = temp_dir();
    Image c = aov_image(two_pixel_frame(), Aov::color, true);
    fs::create_directory(dir / "sub");
    std::ofstream(dir / "real.png") << "old";
    ASSERT_EQ(::chmod((dir / "real.png").c_str(), 0600), 0);
    fs::create_symlink("sub/hop.png", dir / "first.png");
    fs::create_symlink("../real.png", dir / "sub" / "hop.png");
    EXPECT_EQ(check_output_path(dir / "first.png"), FileFormat::png);
    write_image(dir / "first.png", c);
    EXPECT_TRUE(fs::is_symlink(dir / "first.png"));
    EXPECT_TRUE(fs::is_symlink(dir / "sub" / "hop.png"));
    EXPECT_EQ(read_image(dir / "real.png").bytes, c.bytes);
    EXPECT_EQ(mode_of(dir / "real.png"), 0600u);
    EXPECT_EQ(names_in(dir), (std::vector<std::string>{"first.png", "real.png", "sub"}));
    EXPECT_EQ(names_in(dir / "sub"), std::vector<std::string>{"hop.png"});
    fs::remove_all(dir);
}

// A link to nothing names the file to create, as `echo > link` would.
TEST(ImageFile, DanglingLinkCreatesItsTarget) {
    fs::path dir = temp_dir();
    Image c = aov_image(two_pixel_frame(), Aov::color, true);
    fs::create_symlink("new.png", dir / "relative.png");
    fs::create_symlink(dir / "absolute_new.png", dir / "absolute.png");
    for (const char *link : {"relative.png", "absolute.png"}) {
        EXPECT_EQ(check_output_path(dir / link), FileFormat::png);
        write_image(dir / link, c);
        EXPECT_TRUE(fs::is_symlink(dir / link));
    }
    for (const char *created : {"new.png", "absolute_new.png"}) {
        EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(dir / created))) << created;
        EXPECT_EQ(read_image(dir / created).bytes, c.bytes);
        EXPECT_EQ(mode_of(dir / created), plain_create_mode());
    }
    EXPECT_EQ(names_in(dir).size(), 4u);
    fs::remove_all(dir);
}

// Refused before a render, not after it: a loop of links, a folder as the target,
// directly or through a link, and a FIFO. The loop is left as it was.
TEST(ImageFile, LoopsFoldersAndFifosAreRefusedUpFront) {
    fs::path dir = temp_dir();
    Image c = aov_image(two_pixel_frame(), Aov::color, true);
    fs::create_symlink("loop.png", dir / "loop.png");
    fs::create_directory(dir / "folder.png");
    fs::create_symlink("folder.png", dir / "to_folder.png");
    const std::string loop = (dir / "loop.png").string();
    EXPECT_EQ(input_error([&] { check_output_path(loop); }),
              loop + ": cannot follow the symbolic links: Too many levels of symbolic links");
    EXPECT_EQ(input_error([&] { write_image(loop, c); }),
              loop + ": cannot follow the symbolic links: Too many levels of symbolic links");
    EXPECT_TRUE(fs::is_symlink(dir / "loop.png"));
    EXPECT_EQ(input_error([&] { check_output_path(dir / "folder.png"); }),
              (dir / "folder.png").string() + ": is a directory, not an image file");
    EXPECT_EQ(input_error([&] { check_output_path(dir / "to_folder.png"); }),
              (dir / "to_folder.png").string() + " -> " + (dir / "folder.png").string() +
                  ": is a directory, not an image file");
    ASSERT_EQ(mkfifo((dir / "fifo.png").c_str(), 0600), 0);
    EXPECT_EQ(input_error([&] { check_output_path(dir / "fifo.png"); }),
              (dir / "fifo.png").string() + ": exists and is not a regular file");
    EXPECT_EQ(names_in(dir), (std::vector<std::string>{"fifo.png", "folder.png", "loop.png", "to_folder.png"}));
    fs::remove_all(dir);
}

// ---- PNG files from elsewhere (what tests/fuzz/image_fuzz.cpp found) --------------

std::string big_endian32(std::uint32_t v) {
    return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
}

// A PNG chunk: its length, type, data and CRC (which stb does not look at).
std::string png_chunk(const std::string &type, const std::string &data) {
    const std::string typed = type + data;
    return big_endian32(std::uint32_t(data.size())) + typed +
           big_endian32(std::uint32_t(libdeflate_crc32(0, typed.data(), typed.size())));
}

std::string png_header(std::uint32_t width, std::uint32_t height, char depth, char color_type) {
    return "\x89PNG\r\n\x1a\n" +
           png_chunk("IHDR", big_endian32(width) + big_endian32(height) + std::string{depth, color_type, 0, 0, 0});
}

// `rows` (each with its filter byte) as zlib data, the way a PNG's IDAT holds them.
std::string zlib_of(const std::string &rows) {
    libdeflate_compressor *compressor = libdeflate_alloc_compressor(12);
    std::string out(libdeflate_zlib_compress_bound(compressor, rows.size()), '\0');
    out.resize(libdeflate_zlib_compress(compressor, rows.data(), rows.size(), out.data(), out.size()));
    libdeflate_free_compressor(compressor);
    return out;
}

std::string png_error(const fs::path &dir, const std::string &bytes) {
    std::ofstream(dir / "in.png", std::ios::binary) << bytes;
    return input_error([&] { read_image(dir / "in.png"); });
}

// Bytes of another format named .png were decoded by whichever of the dozen decoders
// of Debian's libstb recognised them: this PGM (the fuzzer's) as an image of no
// pixels, which `diff` then found to agree with anything as empty. Only a PNG is read.
TEST(PngFile, OnlyAPngIsReadAsOne) {
    fs::path dir = temp_dir();
    const std::string name = (dir / "in.png").string();
    EXPECT_EQ(png_error(dir, std::string("P5\375\n1 \246\377", 8)), name + ": not a readable PNG: no PNG signature");
    EXPECT_EQ(png_error(dir, "BM" + std::string(60, '\0')), name + ": not a readable PNG: no PNG signature");
    EXPECT_EQ(png_error(dir, "\x89PNG\r\n\x1a\n"), name + ": not a readable PNG: the file ends after its signature");
    EXPECT_EQ(png_error(dir, "\x89PNG\r\n\x1a\n" + png_chunk("IDAT", "") + png_chunk("IEND", "")),
              name + ": not a readable PNG: the first chunk is not a 13-byte IHDR");
    fs::remove_all(dir);
}

// stb grows its buffer to a chunk's length before it reads the chunk: 120 bytes saying
// their IDAT holds a gigabyte made it allocate one. Every chunk must fit in the file.
TEST(PngFile, AChunkPastTheEndIsRefusedUnallocated) {
    fs::path dir = temp_dir();
    const std::string file = png_header(1, 1, 8, 2) + big_endian32(0x3ffffff0) + "IDAT" + std::string(16, '\0');
    EXPECT_EQ(png_error(dir, file), (dir / "in.png").string() +
                                        ": not a readable PNG: chunk IDAT at byte 33 says it holds 1073741808 bytes, "
                                        "more than the 12 left in the file");
    EXPECT_EQ(png_error(dir, png_header(1, 1, 8, 2) + std::string(2, '\0')),
              (dir / "in.png").string() + ": not a readable PNG: the file ends within the chunk at byte 33");
    // A header and nothing else, and a file cut after its data: stb read zeros past
    // the end, an unknown chunk of no name, and gave "" as the reason.
    EXPECT_EQ(png_error(dir, png_header(1, 1, 8, 2)),
              (dir / "in.png").string() + ": not a readable PNG: no IDAT chunk: the file holds no pixels");
    EXPECT_EQ(png_error(dir, png_header(1, 1, 8, 2) + png_chunk("IDAT", zlib_of(std::string(4, '\0')))),
              (dir / "in.png").string() + ": not a readable PNG: the file ends before its IEND chunk");
    fs::remove_all(dir);
}

// stb sizes the decoded rows from the header alone, before it inflates them: a header
// of 20000x20000 RGBA over a few bytes of data made it allocate 1.6 GB. The data must
// be able to hold the rows (DEFLATE packs at most 1032 bytes into one), and a side is
// at most 65536 pixels, as a PFM's.
TEST(PngFile, AHeaderPromisingMoreThanItsDataIsRefused) {
    fs::path dir = temp_dir();
    const std::string name = (dir / "in.png").string();
    const std::string data = png_chunk("IDAT", zlib_of(std::string(4000, '\0'))) + png_chunk("IEND", "");
    EXPECT_EQ(png_error(dir, png_header(20000, 20000, 8, 6) + data),
              name + ": not a readable PNG: IHDR size 20000x20000 needs 1600020000 bytes of rows, more than its " +
                  std::to_string(zlib_of(std::string(4000, '\0')).size()) + " bytes of IDAT can hold");
    EXPECT_EQ(png_error(dir, png_header(70000, 1, 8, 0) + data),
              name + ": not a readable PNG: IHDR size 70000x1 (at most 65536 on a side)");
    EXPECT_EQ(png_error(dir, png_header(0, 5, 8, 0) + data),
              name + ": not a readable PNG: IHDR size 0x5 (at most 65536 on a side)");
    EXPECT_EQ(png_error(dir, png_header(4, 4, 8, 5) + data), name + ": not a readable PNG: IHDR colour type 5");
    // The same rows, whole, are a PNG: 40x25 grey, 41 bytes a row with its filter byte.
    std::ofstream(dir / "in.png", std::ios::binary)
        << png_header(40, 25, 8, 0) + png_chunk("IDAT", zlib_of(std::string(41 * 25, '\0'))) + png_chunk("IEND", "");
    const Image grey = read_image(dir / "in.png");
    EXPECT_EQ(grey.width * grey.height * grey.channels, 1000u);
    fs::remove_all(dir);
}

// An empty IDAT before the image data had stb copy it from a buffer not yet
// allocated, memcpy from null (the fuzzer's find, which UBSan stops at); such chunks
// hold nothing and are left out. The fuzzer's file has no other IDAT.
TEST(PngFile, EmptyImageDataChunksHoldNothing) {
    fs::path dir = temp_dir();
    std::string rows;
    for (int y = 0; y < 2; ++y) rows += std::string(1, '\0') + std::string{char(10 * y), 20, 30, 40, 50, char(60 + y)};
    const std::string data = png_chunk("IDAT", zlib_of(rows)), end = png_chunk("IEND", "");
    std::ofstream(dir / "plain.png", std::ios::binary) << png_header(2, 2, 8, 2) + data + end;
    std::ofstream(dir / "empty.png", std::ios::binary)
        << png_header(2, 2, 8, 2) + png_chunk("IDAT", "") + data + png_chunk("IDAT", "") + end;
    const Image plain = read_image(dir / "plain.png"), empty = read_image(dir / "empty.png");
    EXPECT_EQ(plain.bytes, (LargeVector<std::uint8_t>{0, 20, 30, 40, 50, 60, 10, 20, 30, 40, 50, 61}));
    EXPECT_EQ(empty.bytes, plain.bytes);
    const std::string found = png_header(3, 2, 8, 6) + png_chunk("bDAT", zlib_of(std::string(26, '\0'))) +
                              png_chunk("IDAT", "");
    EXPECT_EQ(png_error(dir, found), (dir / "in.png").string() + ": not a readable PNG: no IDAT chunk: the file holds no pixels");
    fs::remove_all(dir);
}

// What other programs write and cylcast does not (palettes, 1- to 16-bit samples,
// grey with alpha, Adam7, several IDATs: tests/fuzz/make_image_corpus.py), read as
// before the checks above, with the channels stb gives them.
TEST(PngFile, TheFuzzCorpusReads) {
    const fs::path corpus = fs::path(CYLCAST_SOURCE_DIR) / "tests" / "fuzz" / "image_corpus";
    const std::pair<const char *, unsigned> expected[] = {
        {"grey_alpha_5x3.png", 2},   {"rgb16_4x3.png", 3},       {"rgba16_2x2.png", 4},  {"palette1_9x4.png", 3},
        {"palette4_9x4.png", 3},     {"palette_trns_6x2.png", 4}, {"grey2_13x3.png", 1}, {"grey_trns_3x3.png", 2},
        {"filters_split_7x5.png", 3}, {"interlaced_10x9.png", 3},  {"alpha_31x7.png", 4}, {"depth_16x12.png", 1},
    };
    for (const auto &[name, channels] : expected) {
        const std::string file = name;
        const std::string size = file.substr(file.rfind('_') + 1, file.find('.') - file.rfind('_') - 1);
        const Image image = read_image(corpus / name);
        EXPECT_EQ(std::to_string(image.width) + "x" + std::to_string(image.height), size) << name;
        EXPECT_EQ(image.channels, channels) << name;
        EXPECT_TRUE(image.eight_bit) << name;
    }
}

// ---- interrupted writes ---------------------------------------------------------

// Noise: its PNG takes libdeflate long enough to be interrupted in the middle.
Image noise_image(unsigned width, unsigned height) {
    Image image{width, height, 3, true, {}};
    image.bytes.resize(std::size_t(width) * height * 3);
    std::mt19937 random(12);
    for (std::uint8_t &v : image.bytes) v = std::uint8_t(random() & 255);
    return image;
}

// write_image on a thread of the test, interrupted once its temporary exists. The
// folder is watched (inotify) from before the write begins, and the thread says when
// it is done (an eventfd), so the wait for the temporary ends on one or the other.
class InterruptedWrite {
public:
    InterruptedWrite(const fs::path &dir, Image image)
        : dir_(dir), watch_(inotify_init1(IN_CLOEXEC)), done_(eventfd(0, EFD_CLOEXEC)) {
        // IN_ATTRIB: the temporary's permission bits, set once write_image has made it
        // the one a signal handler would discard.
        EXPECT_GE(inotify_add_watch(watch_, dir.c_str(), IN_ATTRIB), 0);
        writer_ = std::thread([this, image = std::move(image)]() mutable {
            try {
                write_image(dir_ / "out.png", std::move(image), &cancel_);
            } catch (...) {
                failure_ = std::current_exception();
            }
            const std::uint64_t one = 1;
            EXPECT_EQ(::write(done_, &one, sizeof one), ssize_t(sizeof one));
        });
    }
    ~InterruptedWrite() {
        if (writer_.joinable()) writer_.join();
        ::close(watch_);
        ::close(done_);
    }

    // The temporary's name, once write_image has it pending; "" if the write ended first.
    std::string temporary() const {
        for (;;) {
            pollfd fds[2] = {{watch_, POLLIN, 0}, {done_, POLLIN, 0}};
            if (poll(fds, 2, -1) < 0 && errno == EINTR) continue;
            if (fds[0].revents == 0) return "";
            alignas(inotify_event) char buffer[4096];
            const ssize_t n = ::read(watch_, buffer, sizeof buffer);
            for (ssize_t at = 0; at < n;) {
                const auto *e = reinterpret_cast<const inotify_event *>(buffer + at);
                const std::string name = e->len > 0 ? e->name : "";
                if (name.starts_with(".out.png.")) return name;
                at += ssize_t(sizeof(inotify_event) + e->len);
            }
        }
    }

    // Whether write_image gave up with Cancelled once told to.
    bool cancel() {
        cancel_ = true;
        writer_.join();
        if (!failure_) return false;
        try {
            std::rethrow_exception(failure_);
        } catch (const Cancelled &) {
            return true;
        } catch (...) {
            return false;
        }
    }

private:
    fs::path dir_;
    int watch_;
    int done_;
    std::atomic<bool> cancel_{false};
    std::exception_ptr failure_;
    std::thread writer_;
};

// Set before the write, or during the encoding: nothing is written, no temporary is
// left, and the old file is as it was.
TEST(ImageFile, InterruptedWritesLeaveNothing) {
    fs::path dir = temp_dir();
    std::atomic<bool> cancelled{true};
    EXPECT_THROW(write_image(dir / "out.png", aov_image(two_pixel_frame(), Aov::color, true), &cancelled), Cancelled);
    EXPECT_EQ(names_in(dir), std::vector<std::string>{});
    std::ofstream(dir / "out.png") << "old";
    InterruptedWrite write(dir, noise_image(4096, 2048));
    EXPECT_NE(write.temporary(), "");
    EXPECT_TRUE(write.cancel());
    EXPECT_EQ(names_in(dir), std::vector<std::string>{"out.png"});
    std::ifstream in(dir / "out.png");
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "old");
    fs::remove_all(dir);
}

// What the signal handler calls before it ends the process on a second Ctrl-C: the
// temporary being written goes, and with no write under way nothing does.
TEST(ImageFile, PendingTemporaryCanBeDiscardedFromASignalHandler) {
    fs::path dir = temp_dir();
    std::ofstream(dir / "out.png") << "old";
    {
        InterruptedWrite write(dir, noise_image(4096, 2048));
        std::string temporary = write.temporary();
        ASSERT_NE(temporary, "");
        ASSERT_TRUE(fs::exists(dir / temporary));
        discard_pending_temporary();
        EXPECT_FALSE(fs::exists(dir / temporary));
        EXPECT_TRUE(write.cancel());
    }
    discard_pending_temporary();
    EXPECT_EQ(names_in(dir), std::vector<std::string>{"out.png"});
    fs::remove_all(dir);
}

// Past the 4 GiB an image file may be, refused before a byte is read (a sparse file),
// where reading it took tens of seconds and more memory than that: the process reads
// less than a mebibyte meanwhile (/proc/self/io itself, for one).
TEST(ImageFile, ImagesPastTheLimitAreRefusedUnread) {
    fs::path dir = temp_dir();
    std::ofstream(dir / "huge.pfm").close();
    fs::resize_file(dir / "huge.pfm", (std::uintmax_t(4) << 30) + 1);
    const std::uint64_t before = bytes_read();
    EXPECT_EQ(input_error([&] { read_image(dir / "huge.pfm"); }),
              (dir / "huge.pfm").string() +
                  ": is 4294967297 bytes, more than the 4 GiB an image file may be (a 16384x16384 RGB PFM, the "
                  "largest cylcast writes, is 3.2 GB)");
    EXPECT_LT(bytes_read() - before, std::uint64_t(1) << 20);
    fs::remove_all(dir);
}

TEST(Diff, CountsAndMaxDifference) {
    Image a{3, 1, 1, false, {1, 2, 3}};
    Image b{3, 1, 1, false, {1, 2.5f, 3}};
    DiffStats s = diff_values(a, b, 0.1);
    EXPECT_EQ(s.compared, 3u);
    EXPECT_EQ(s.identical, 2u);
    EXPECT_EQ(s.different, 1u);
    EXPECT_DOUBLE_EQ(s.max_difference, 0.5);
    EXPECT_EQ(s.beyond, 1u);
    EXPECT_EQ(diff_values(a, b, 0.5).beyond, 0u);
    std::vector<std::uint8_t> mask{1, 0, 1};
    EXPECT_EQ(diff_values(a, b, 0, false, mask).different, 0u);
    Image c{2, 1, 1, false, {1, 2}};
    EXPECT_THROW(diff_values(a, c, 0), InputError);
}

TEST(Diff, NegativeZeroAndInfinity) {
    float inf = std::numeric_limits<float>::infinity();
    Image a{2, 1, 1, false, {0.0f, inf}};
    Image b{2, 1, 1, false, {-0.0f, 5.0f}};
    DiffStats s = diff_values(a, b, 0);
    EXPECT_EQ(s.different, 2u);  // bit for bit, -0 is not 0
    EXPECT_TRUE(std::isinf(s.max_difference));
}

TEST(Diff, IdsOnAndOffSilhouettes) {
    // 4x4: cylinder 1 fills the left half, the background the right.
    std::vector<std::uint32_t> a{1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0};
    std::vector<std::uint32_t> b = a;
    b[2] = 1;  // the edge moved right by a pixel: a silhouette difference
    DiffStats edge = diff_ids(4, 4, a, b);
    EXPECT_EQ(edge.different, 1u);
    EXPECT_EQ(edge.off_silhouette, 0u);
    b[12] = 2;  // a cylinder that is nowhere near in the other image: off silhouette
    DiffStats speck = diff_ids(4, 4, a, b);
    EXPECT_EQ(speck.different, 2u);
    EXPECT_EQ(speck.off_silhouette, 1u);
    // A wrong id in the middle of a surface, as a loop cut short would leave.
    std::vector<std::uint32_t> plain(64, 1), holed = plain;
    holed[27] = 0;
    EXPECT_EQ(diff_ids(8, 8, plain, holed).off_silhouette, 1u);
}

TEST(Diff, HeatMapShowsEveryDifference) {
    Image a{3, 1, 1, false, {0, 0, 0}};
    Image b{3, 1, 1, false, {0, 1e-6f, 1}};
    Image h = heat_map(a, b);
    ASSERT_EQ(h.channels, 3u);
    EXPECT_EQ(h.bytes[0] + h.bytes[1] + h.bytes[2], 0);  // identical: black
    EXPECT_GT(h.bytes[3], 0);                                // a tiny difference still shows
    EXPECT_EQ(h.bytes[6], 255);                              // the largest is white
    EXPECT_EQ(h.bytes[8], 255);
}

// ---- FrameComparison: the cross-check of `cylcast check` --------------------------

// Rows [first, first + count) of a 4-wide image whose ids are 1 above `edge` and 0
// from it down.
Frame frame_with_edge(unsigned edge, RowRange rows) {
    Frame f;
    f.width = 4;
    f.height = rows.count;
    f.first_row = rows.first;
    for (unsigned y = rows.first; y < rows.first + rows.count; ++y) {
        for (unsigned x = 0; x < 4; ++x) {
            bool hit = y < edge;
            f.pixels.push_back({glm::vec3(hit ? 0.5f : 0.1f), hit ? 3.0f : std::numeric_limits<float>::infinity(),
                                glm::vec3(0, 0, hit ? 1.0f : 0.0f), hit ? 1u : 0u});
        }
    }
    return f;
}

FrameComparison compare_in_bands(unsigned edge_a, unsigned edge_b, unsigned band_rows, Tolerance tol) {
    FrameComparison c(tol);
    for (RowRange band : bands(4, 6, band_rows)) {
        RowRange rows = FrameComparison::rows_for(band, 6);
        c.add(frame_with_edge(edge_a, rows), frame_with_edge(edge_b, rows), band);
    }
    return c;
}

TEST(FrameComparison, ContextRowsKeepSilhouettesAcrossBandEdges) {
    EXPECT_EQ(FrameComparison::rows_for({3, 3}, 6).first, 2u);
    EXPECT_EQ(FrameComparison::rows_for({3, 3}, 6).count, 3u + 1u);
    EXPECT_EQ(FrameComparison::rows_for({0, 3}, 6).count, 4u);
    Tolerance gpu;
    gpu.exact = false;
    // The edge moves from row 3 to row 4: row 3 differs, the first row of the second
    // band, whose context row 2 shows that the silhouette merely moved.
    for (unsigned band_rows : {6u, 3u, 1u}) {
        FrameComparison c = compare_in_bands(3, 4, band_rows, gpu);
        AovComparison ids = c.results()[1];
        EXPECT_EQ(ids.aov, Aov::id);
        EXPECT_EQ(ids.stats.compared, 24u) << band_rows;
        EXPECT_EQ(ids.stats.different, 4u) << band_rows;
        EXPECT_EQ(ids.stats.off_silhouette, 0u) << band_rows;
    }
}

TEST(FrameComparison, ExactAndGpuTolerances) {
    Tolerance exact, gpu;
    gpu.exact = false;
    EXPECT_TRUE(compare_in_bands(3, 3, 2, exact).pass());
    EXPECT_FALSE(compare_in_bands(3, 4, 2, exact).pass());
    // A moved edge on 4 of 24 pixels is beyond the 0.1% that gpu allows.
    EXPECT_FALSE(compare_in_bands(3, 4, 2, gpu).pass());

    // A slight colour difference where the ids agree: fine for gpu, not for exact.
    Frame a = frame_with_edge(3, {0, 6}), b = a;
    b.pixels[5].color.r += 1.0f / 255.0f;
    FrameComparison slight(gpu), strict(exact);
    slight.add(a, b, {0, 6});
    strict.add(a, b, {0, 6});
    EXPECT_TRUE(slight.pass());
    EXPECT_FALSE(strict.pass());
    EXPECT_EQ(strict.results()[0].stats.different, 1u);
}

// The table-driven encoding gives the byte of the sRGB formula itself, for floats
// on both sides of every one of its 255 steps and a sweep of the whole range.
TEST(Image, SrgbEncodingIsTheFormulasByte) {
    auto formula = [](float linear) {
        double c = std::clamp(double(linear), 0.0, 1.0);
        double encoded = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
        return int(std::lround(encoded * 255.0));
    };
    for (std::uint32_t bits = 0; bits <= 0x3f800000u; bits += 997) {
        float c = std::bit_cast<float>(bits);
        ASSERT_EQ(int(srgb_encode(c)), formula(c)) << c;
        ASSERT_EQ(int(srgb_encode(std::nextafter(c, 2.0f))), formula(std::nextafter(c, 2.0f))) << c;
    }
    // Each step's first float, found by bisection, and the float just below it.
    for (int k = 1; k <= 255; ++k) {
        std::uint32_t lo = 0, hi = std::bit_cast<std::uint32_t>(1.0f);
        while (lo < hi) {
            const std::uint32_t mid = lo + (hi - lo) / 2;
            if (formula(std::bit_cast<float>(mid)) >= k) hi = mid; else lo = mid + 1;
        }
        ASSERT_EQ(int(srgb_encode(std::bit_cast<float>(lo))), k);
        ASSERT_EQ(int(srgb_encode(std::bit_cast<float>(lo - 1))), k - 1);
    }
    EXPECT_EQ(srgb_encode(-1.0f), 0);
    EXPECT_EQ(srgb_encode(-0.0f), 0);
    EXPECT_EQ(srgb_encode(std::numeric_limits<float>::denorm_min()), 0);
    EXPECT_EQ(srgb_encode(std::nextafter(1.0f, 0.0f)), 255);
    EXPECT_EQ(srgb_encode(7.0f), 255);
    EXPECT_EQ(srgb_encode(std::numeric_limits<float>::infinity()), 255);
}

// ---- previews: images for people to look at ----------------------------------

Frame depth_frame(unsigned width, unsigned height, const std::vector<float> &depths) {
    Frame f;
    f.width = width;
    f.height = height;
    for (float d : depths) f.pixels.push_back({glm::vec3(0), d, glm::vec3(0), 0});
    return f;
}

// The ramp spans the whole frame's finite depths, not a band's: the first band alone
// (2 and the background) would be mid grey and black.
TEST(Preview, DepthRampSpansTheWholeFrame) {
    const float inf = std::numeric_limits<float>::infinity();
    Image image;
    append_rows(image, aov_image(depth_frame(2, 1, {2, inf}), Aov::depth, true));
    append_rows(image, aov_image(depth_frame(2, 1, {4, 6}), Aov::depth, true));
    EXPECT_EQ(image.pending, Pending::depth_ramp);
    EXPECT_FALSE(image.eight_bit);
    Image done = finish_image(image);
    EXPECT_TRUE(done.eight_bit);
    EXPECT_EQ(done.pending, Pending::none);
    EXPECT_EQ(done.channels, 1u);
    EXPECT_EQ(done.height, 2u);
    // nearest white, background black, halfway 255 - 223 / 2 = 143.5, farthest 32
    EXPECT_EQ(std::vector<float>(done.bytes.begin(), done.bytes.end()), (std::vector<float>{255, 0, 144, 32}));
    EXPECT_EQ(finish_image(aov_image(depth_frame(2, 1, {2, inf}), Aov::depth, true)).bytes[0], 128);
}

TEST(Preview, ConstantDepthIsMidGreyAndEmptyFrameBlack) {
    const float inf = std::numeric_limits<float>::infinity();
    Image one = finish_image(aov_image(depth_frame(3, 1, {5, 5, inf}), Aov::depth, true));
    EXPECT_EQ(std::vector<float>(one.bytes.begin(), one.bytes.end()), (std::vector<float>{128, 128, 0}));
    Image none = finish_image(aov_image(depth_frame(2, 1, {inf, inf}), Aov::depth, true));
    EXPECT_EQ(std::vector<float>(none.bytes.begin(), none.bytes.end()), (std::vector<float>{0, 0}));
    EXPECT_EQ(depth_ramp_level(std::nanf(""), 1, 2), 0);
    EXPECT_EQ(depth_ramp_level(1, 1, 2), 255);
    EXPECT_EQ(depth_ramp_level(2, 1, 2), 32);
    // The float encoding for programs is unchanged.
    Image file = aov_image(depth_frame(2, 1, {5, inf}), Aov::depth, false);
    EXPECT_EQ(file.pending, Pending::none);
    EXPECT_EQ(file.samples[0], 5);
}

// A depth preview goes to a grey PNG, encoded by write_image; never to a PFM.
TEST(Preview, DepthPreviewIsWrittenAsAGreyPng) {
    fs::path dir = temp_dir();
    const float inf = std::numeric_limits<float>::infinity();
    Image image = aov_image(depth_frame(2, 2, {1, 3, inf, 2}), Aov::depth, true);
    write_image(dir / "d.png", image);
    Image back = read_image(dir / "d.png");
    EXPECT_TRUE(back.eight_bit);
    EXPECT_EQ(back.channels, 1u);
    EXPECT_EQ(std::vector<float>(back.bytes.begin(), back.bytes.end()), (std::vector<float>{255, 32, 0, 144}));
    EXPECT_EQ(input_error([&] { write_image(dir / "d.pfm", image); }),
              (dir / "d.pfm").string() + ": this image is 8-bit: write it as .png");
    fs::remove_all(dir);
}

// Ids 1..9, the ones a small scene has, get distinct bright colours; the background
// is black. The colours are pinned: a preview made today looks the same tomorrow.
TEST(Preview, IdsBecomeDistinctBrightColours) {
    EXPECT_EQ(id_preview_color(0), (std::array<std::uint8_t, 3>{0, 0, 0}));
    std::vector<std::array<std::uint8_t, 3>> seen;
    for (std::uint32_t id = 1; id <= 9; ++id) {
        std::array<std::uint8_t, 3> c = id_preview_color(id);
        EXPECT_EQ(*std::max_element(c.begin(), c.end()), 255) << id;
        EXPECT_GE(*std::min_element(c.begin(), c.end()), 25) << id;
        for (const auto &other : seen) {
            int distance = 0;
            for (int k = 0; k < 3; ++k) distance = std::max(distance, std::abs(int(c[k]) - int(other[k])));
            EXPECT_GE(distance, 48) << id;
        }
        seen.push_back(c);
    }
    Image ids = aov_image(two_pixel_frame(), Aov::id, true, true);
    EXPECT_TRUE(ids.eight_bit);
    ASSERT_EQ(ids.channels, 3u);
    std::array<std::uint8_t, 3> first = id_preview_color(1 + 2 * 256 + 3 * 65536);
    EXPECT_EQ(std::vector<float>(ids.bytes.begin(), ids.bytes.end()),
              (std::vector<float>{float(first[0]), float(first[1]), float(first[2]), 0, 0, 0}));
    EXPECT_EQ(id_preview_color(1), (std::array<std::uint8_t, 3>{54, 113, 255}));
    EXPECT_EQ(id_preview_color(2), (std::array<std::uint8_t, 3>{201, 255, 125}));
}

TEST(Preview, PreviewOfOtherAovsOrToFloatsIsRefused) {
    EXPECT_EQ(input_error([] { check_aov_encoding(Aov::color, true, true); }),
              "--preview is for --aov id and object (false colours) and depth (a grey ramp); the color AOV is viewable as it "
              "is: leave --preview out");
    EXPECT_EQ(input_error([] { check_aov_encoding(Aov::normal, false, true); }),
              "--preview is for --aov id and object (false colours) and depth (a grey ramp); the normal AOV is viewable as it "
              "is: leave --preview out");
    EXPECT_EQ(input_error([] { check_aov_encoding(Aov::id, false, true); }),
              "--preview writes an 8-bit image to look at: give -o a .png name");
    EXPECT_EQ(input_error([] { check_aov_encoding(Aov::depth, false, true); }),
              "--preview writes an 8-bit image to look at: give -o a .png name");
    check_aov_encoding(Aov::depth, true, true);  // a depth PNG is the preview anyway
    check_aov_encoding(Aov::depth, true);
    check_aov_encoding(Aov::depth, false);
}

// A folder as the output names itself as one, and a name without a known extension
// lists the known ones.
TEST(ImageFile, FoldersAndUnknownFormatsSayWhatToName) {
    fs::path dir = temp_dir();
    fs::create_directory(dir / "out");
    const std::string out = (dir / "out").string();
    const std::string said = out + ": is a folder; -o names the image file to write, such as " + out + "/image.png";
    EXPECT_EQ(input_error([&] { check_output_path(out); }), said);
    EXPECT_EQ(input_error([&] { check_output_path(out + "/"); }), said);
    EXPECT_EQ(input_error([&] { check_output_path(dir / "x"); }),
              (dir / "x").string() + ": no extension to tell the image format; the known ones are .png (8-bit) and "
                                     ".pfm (32-bit float)");
    EXPECT_EQ(input_error([&] { check_output_path(dir / "x.jpg"); }),
              (dir / "x.jpg").string() + ": unknown image format '.jpg'; the known ones are .png (8-bit) and .pfm "
                                         "(32-bit float)");
    EXPECT_EQ(input_error([&] { read_image(dir / "x.tiff"); }),
              (dir / "x.tiff").string() + ": unknown image format '.tiff'; the known ones are .png (8-bit) and .pfm "
                                          "(32-bit float)");
    EXPECT_EQ(names_in(dir), (std::vector<std::string>{"out"}));
    fs::remove_all(dir);
}

}  // namespace
