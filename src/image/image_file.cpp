#include "image/image_file.h"

#include <libdeflate.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <future>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "util/output_file.h"
#include "util/error.h"
#include "util/huge_pages.h"
#include "util/read_file.h"

// stb_image_write writes the PNG's chunks; libdeflate compresses them. stb's own
// deflate took 0.3 s for a 1080p frame of 10^6 cylinders at level 2, libdeflate at
// level 1 45 ms, to a smaller file (3.65 against 5.16 MB). libspng, the other PNG
// library in Debian, compresses with zlib: 170 ms. stb's implementation is compiled
// here, static, with the hooks stb documents for its compressor and its CRC (stb's
// own, a byte at a time, took 10 ms of the 90 a 1080p frame's PNG takes), and
// allocates through the huge-page hint (a first touch of 4 KiB pages costs more than
// the compression).
namespace {
unsigned char *deflate_for_png(unsigned char *data, int size, int *out_size, int quality);
void *png_malloc(std::size_t size);
}  // namespace
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#define STBIW_ZLIB_COMPRESS deflate_for_png
#define STBIW_CRC32(buffer, len) unsigned(libdeflate_crc32(0, buffer, std::size_t(len)))
#define STBIW_MALLOC(size) png_malloc(size)
#define STBIW_REALLOC(p, size) std::realloc(p, size)
#define STBIW_FREE(p) std::free(p)
#include <stb_image_write.h>
// stb's PNG decoder is compiled here too, static and alone: the shared libstb that
// Debian ships decodes a dozen formats by sniffing (a TGA has no signature, so many
// a corrupt file "decodes" as one), and is neither fuzzed with cylcast nor seen by the
// sanitizers. A PNG's chunks are checked against the file's length before stb sees
// them (check_png_layout below).
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_NO_STDIO
#define STBI_NO_LINEAR
#define STBI_MAX_DIMENSIONS 65536
// Static, stb declares decoders it then leaves out (GIF, with STBI_ONLY_PNG).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include <stb_image.h>
#pragma GCC diagnostic pop

namespace cylcast {
namespace {

static_assert(std::endian::native == std::endian::little, "PFM files are written little-endian");

std::string lowercase_extension(const std::filesystem::path &path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

using Bytes = LargeVector<char>;

Bytes encode_png(const Image &image) {
    Bytes out;
    auto append = [](void *context, void *data, int size) {
        auto *bytes = static_cast<const char *>(data);
        static_cast<Bytes *>(context)->assign(bytes, bytes + size);  // stb writes the file in one call
    };
    // No filter: on rendered frames it gave the smallest files at level 1, and stb's
    // choice of filter per row costs as much again as the compression. Set once: a
    // writer given up on by an interrupt may still be encoding when the next starts.
    static std::once_flag no_filter;
    std::call_once(no_filter, [] { stbi_write_force_png_filter = 0; });
    int ok = stbi_write_png_to_func(append, &out, int(image.width), int(image.height), int(image.channels),
                                    image.bytes.data(), int(image.width * image.channels));
    if (!ok) throw RenderError("the PNG encoder failed (out of memory, or libdeflate refused)");
    return out;
}

// PFM: "PF" (RGB) or "Pf" (grey), width height, a negative scale for little-endian,
// then rows from the bottom up.
Bytes encode_pfm(const Image &image) {
    std::string header = std::string(image.channels == 1 ? "Pf" : "PF") + "\n" + std::to_string(image.width) + " " +
                         std::to_string(image.height) + "\n-1.0\n";
    std::size_t row_bytes = std::size_t(image.width) * image.channels * sizeof(float);
    Bytes out;
    out.reserve(header.size() + row_bytes * image.height);
    out.assign(header.begin(), header.end());
    for (unsigned y = image.height; y-- > 0;) {
        auto row = reinterpret_cast<const char *>(image.samples.data() + std::size_t(y) * image.width * image.channels);
        out.insert(out.end(), row, row + row_bytes);
    }
    return out;
}

void check_writable_as(const Image &image, FileFormat format, const std::filesystem::path &path) {
    const bool eight_bit = image.eight_bit || image.pending != Pending::none;  // a pending encoding is 8-bit
    if (format == FileFormat::png && !eight_bit) {
        throw InputError(path.string() + ": this image holds floats: write it as .pfm");
    }
    if (format == FileFormat::pfm && image.channels == 4) {
        throw InputError(path.string() + ": a transparent background needs an image with alpha, and PFM has none: "
                                         "write it as .png");
    }
    if (format == FileFormat::pfm && (eight_bit || (image.channels != 1 && image.channels != 3))) {
        throw InputError(path.string() + ": this image is 8-bit: write it as .png");
    }
}

// Encodes, writes, syncs and closes `fd`, whatever fails. The data reaches the disk
// before the rename, or a crash could leave an empty file in the old one's place; a
// delayed write error (NFS, quotas) may show only at close, and is a write failure.
void write_encoded(int fd, Image image, FileFormat format, const std::string &name) {
    try {
        image = finish_image(std::move(image));  // here, on the writer's thread, Ctrl-C still answered
        const Bytes bytes = format == FileFormat::png ? encode_png(image) : encode_pfm(image);
        image = Image{};  // the encoding is all there is left to hold
        write_all(fd, bytes.data(), bytes.size(), name);
        sync_file(fd, name);
    } catch (...) {
        ::close(fd);
        throw;
    }
    close_file(fd, name);
}

// On a thread of its own, which owns all it touches (the image, the descriptor):
// libdeflate compresses a 16384x16384 PNG for seconds and cannot be stopped part way,
// so an interrupted caller gives up on the thread, which goes on writing into a file
// already unlinked until the process ends.
std::future<void> start_writer(Image image, FileFormat format, int fd, std::string name) {
    std::promise<void> promise;
    std::future<void> written = promise.get_future();
    std::thread([image = std::move(image), format, fd, name = std::move(name), promise = std::move(promise)]() mutable {
        try {
            write_encoded(fd, std::move(image), format, name);
            promise.set_value();
        } catch (...) {
            promise.set_exception(std::current_exception());
        }
    }).detach();
    return written;
}

bool is_set(const std::atomic<bool> *cancel) {
    return cancel != nullptr && cancel->load();
}

// Ctrl-C is answered within 20 ms however long the writer takes; the writer's own
// failure is rethrown, unless an interrupt came first.
void wait_for_writer(std::future<void> &written, const std::atomic<bool> *cancel) {
    while (written.wait_for(std::chrono::milliseconds(20)) != std::future_status::ready) {
        if (is_set(cancel)) throw Cancelled();
    }
    if (is_set(cancel)) throw Cancelled();
    written.get();
}

// 4 GiB holds the largest file cylcast writes, a 16384x16384 RGB PFM (3.2 GB), with
// room to spare; a device or a pipe named as an image is refused there.
std::string read_file(const std::filesystem::path &path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw InputError(path.string() + ": is a directory, not an image");
    return read_whole_file(path, {std::size_t(4) << 30,
                                  "the 4 GiB an image file may be (a 16384x16384 RGB PFM, the largest cylcast "
                                  "writes, is 3.2 GB)"});
}

std::uint32_t big_endian32(const std::string &bytes, std::size_t at) {
    auto byte = [&](std::size_t k) { return std::uint32_t(static_cast<unsigned char>(bytes[at + k])); };
    return byte(0) << 24 | byte(1) << 16 | byte(2) << 8 | byte(3);
}

// What a PNG's chunks say of it, read before any pixel is decoded: stb sizes its
// buffers from the header and from each chunk's length before it reads the bytes
// behind them, so a file of a hundred bytes could make it allocate gigabytes.
// Every chunk must lie within the file, and the image data must be able to hold
// the rows the header promises: DEFLATE packs at most 1032 bytes into one. Returns
// where the empty IDAT chunks are: stb copies one into a buffer it may not have
// allocated yet (memcpy from null, undefined), and they hold nothing.
std::vector<std::size_t> check_png_layout(const std::string &bytes, const std::filesystem::path &path) {
    auto bad = [&](const std::string &why) { return InputError(path.string() + ": not a readable PNG: " + why); };
    static constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
    if (bytes.size() < 8 || bytes.compare(0, 8, kSignature, 8) != 0) throw bad("no PNG signature");
    std::uint64_t width = 0, height = 0, bits_per_pixel = 0, image_data = 0;
    bool headed = false, ended = false;
    std::vector<std::size_t> empty_image_data;
    for (std::size_t at = 8; at < bytes.size();) {
        if (bytes.size() - at < 12) throw bad("the file ends within the chunk at byte " + std::to_string(at));
        const std::uint32_t length = big_endian32(bytes, at);
        const std::string type = bytes.substr(at + 4, 4);
        if (length > bytes.size() - at - 12) {
            throw bad("chunk " + type + " at byte " + std::to_string(at) + " says it holds " + std::to_string(length) +
                      " bytes, more than the " + std::to_string(bytes.size() - at - 12) + " left in the file");
        }
        if (at == 8) {
            if (type != "IHDR" || length != 13) throw bad("the first chunk is not a 13-byte IHDR");
            width = big_endian32(bytes, at + 8);
            height = big_endian32(bytes, at + 12);
            const unsigned depth = static_cast<unsigned char>(bytes[at + 16]);
            const unsigned color = static_cast<unsigned char>(bytes[at + 17]);
            const unsigned samples = color == 0 ? 1 : color == 2 ? 3 : color == 3 ? 1 : color == 4 ? 2 : color == 6 ? 4 : 0;
            if (samples == 0) throw bad("IHDR colour type " + std::to_string(color));
            if (width == 0 || height == 0 || width > STBI_MAX_DIMENSIONS || height > STBI_MAX_DIMENSIONS) {
                throw bad("IHDR size " + std::to_string(width) + "x" + std::to_string(height) + " (at most " +
                          std::to_string(STBI_MAX_DIMENSIONS) + " on a side)");
            }
            bits_per_pixel = std::uint64_t(samples) * depth;
            headed = true;
        }
        if (type == "IDAT") image_data += length;
        if (type == "IDAT" && length == 0) empty_image_data.push_back(at);
        if (type == "IEND") {
            ended = true;
            break;
        }
        at += 12 + std::size_t(length);
    }
    if (!headed) throw bad("the file ends after its signature");
    if (image_data == 0) throw bad("no IDAT chunk: the file holds no pixels");
    if (!ended) throw bad("the file ends before its IEND chunk");
    // Each row: a filter byte, then its pixels; an interlaced image needs a little
    // more, which the bound's slack covers.
    const std::uint64_t rows = height * (1 + (width * bits_per_pixel + 7) / 8);
    if (rows > 1032 * image_data + 1024) {
        throw bad("IHDR size " + std::to_string(width) + "x" + std::to_string(height) + " needs " + std::to_string(rows) +
                  " bytes of rows, more than its " + std::to_string(image_data) + " bytes of IDAT can hold");
    }
    return empty_image_data;
}

// The file without the 12-byte chunks at `chunks`.
std::string without_chunks(const std::string &bytes, const std::vector<std::size_t> &chunks) {
    std::string out;
    std::size_t from = 0;
    for (std::size_t at : chunks) {
        out.append(bytes, from, at - from);
        from = at + 12;
    }
    return out.append(bytes, from);
}

Image decode_png(const std::string &bytes, const std::filesystem::path &path) {
    // stb takes the length as an int; a 16384x16384 PNG is at most 0.8 GB.
    if (bytes.size() > std::size_t(std::numeric_limits<int>::max())) {
        throw InputError(path.string() + ": not a readable PNG: " + std::to_string(bytes.size()) +
                         " bytes, more than the 2 GiB the PNG decoder reads");
    }
    const std::vector<std::size_t> empty = check_png_layout(bytes, path);
    const std::string cleaned = empty.empty() ? std::string() : without_chunks(bytes, empty);
    const std::string &png = empty.empty() ? bytes : cleaned;
    int w = 0, h = 0, channels = 0;
    stbi__g_failure_reason = nullptr;  // stb fails on some truncated files without one, leaving the last in place
    std::unique_ptr<stbi_uc, void (*)(void *)> data(
        stbi_load_from_memory(reinterpret_cast<const stbi_uc *>(png.data()), int(png.size()), &w, &h, &channels, 0),
        stbi_image_free);
    if (!data) {
        const char *why = stbi_failure_reason();
        throw InputError(path.string() + ": not a readable PNG: " + (why != nullptr && *why != 0 ? why : "corrupt data"));
    }
    Image image{unsigned(w), unsigned(h), unsigned(channels), true, {}};
    image.bytes.assign(data.get(), data.get() + std::size_t(w) * h * channels);
    return image;
}

Image decode_pfm(const std::string &bytes, const std::filesystem::path &path) {
    std::istringstream in(bytes);
    std::string magic;
    long long w = 0, h = 0;
    double scale = 0;
    in >> magic >> w >> h >> scale;
    auto bad = [&](const std::string &why) { return InputError(path.string() + ": not a valid PFM: " + why); };
    if (!in || (magic != "PF" && magic != "Pf")) throw bad("the header must start with PF or Pf");
    if (w < 1 || h < 1 || w > 65536 || h > 65536) throw bad("size " + std::to_string(w) + "x" + std::to_string(h));
    if (scale >= 0) throw bad("big-endian data (positive scale) is not supported");
    // The single whitespace character after the header; a file that ends before it
    // has no pixels at all.
    if (in.get() == std::char_traits<char>::eof() || in.tellg() < 0) throw bad("the file ends in its header");
    unsigned channels = magic == "PF" ? 3 : 1;
    std::size_t count = std::size_t(w) * std::size_t(h) * channels;
    std::size_t offset = std::size_t(in.tellg());
    if (bytes.size() - offset != count * sizeof(float)) {
        throw bad("expected " + std::to_string(count * sizeof(float)) + " bytes of pixels, got " +
                  std::to_string(bytes.size() - offset));
    }
    Image image{unsigned(w), unsigned(h), channels, false, LargeVector<float>(count)};
    std::size_t row = std::size_t(w) * channels;
    for (long long y = 0; y < h; ++y) {
        std::memcpy(image.samples.data() + std::size_t(h - 1 - y) * row, bytes.data() + offset + y * row * sizeof(float),
                    row * sizeof(float));
    }
    return image;
}

}  // namespace
}  // namespace cylcast

namespace {

void *png_malloc(std::size_t size) {
    void *p = std::malloc(size);
    if (p != nullptr) cylcast::prefer_huge_pages(p, size);
    return p;
}

// A zlib stream, in memory stb frees with STBIW_FREE.
unsigned char *deflate_for_png(unsigned char *data, int size, int *out_size, int) {
    libdeflate_compressor *compressor = libdeflate_alloc_compressor(1);
    if (compressor == nullptr) return nullptr;
    std::size_t bound = libdeflate_zlib_compress_bound(compressor, std::size_t(size));
    auto *out = static_cast<unsigned char *>(png_malloc(bound));
    std::size_t written = out ? libdeflate_zlib_compress(compressor, data, std::size_t(size), out, bound) : 0;
    libdeflate_free_compressor(compressor);
    if (written == 0) {
        std::free(out);
        return nullptr;
    }
    *out_size = int(written);
    return out;
}

}  // namespace

namespace cylcast {

FileFormat file_format(const std::filesystem::path &path) {
    std::string ext = lowercase_extension(path);
    if (ext == ".png") return FileFormat::png;
    if (ext == ".pfm") return FileFormat::pfm;
    const char *known = "the known ones are .png (8-bit) and .pfm (32-bit float)";
    if (ext.empty()) throw InputError(path.string() + ": no extension to tell the image format; " + known);
    throw InputError(path.string() + ": unknown image format '" + ext + "'; " + known);
}

FileFormat check_output_path(const std::filesystem::path &path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec) && lowercase_extension(path) != ".png" &&
        lowercase_extension(path) != ".pfm") {
        // A folder named like an image is refused by OutputTarget, naming its links.
        std::string folder = path.string();
        while (folder.size() > 1 && folder.back() == '/') folder.pop_back();
        throw InputError(folder + ": is a folder; -o names the image file to write, such as " +
                         (std::filesystem::path(folder) / "image.png").string());
    }
    FileFormat format = file_format(path);
    // Creating a file is the only test that holds for root too, who passes every
    // permission bit but still cannot create files in /proc or /sys.
    TemporaryFile probe{OutputTarget(path)};
    return format;
}

void write_image(const std::filesystem::path &path, Image image, const std::atomic<bool> *cancel) {
    FileFormat format = file_format(path);
    check_writable_as(image, format, path);
    if (is_set(cancel)) throw Cancelled();
    const OutputTarget target(path);
    TemporaryFile temp(target);
    std::future<void> written = start_writer(std::move(image), format, temp.descriptor(), target.name());
    temp.release_descriptor();
    wait_for_writer(written, cancel);
    temp.replace_target(cancel);
}

Image decode_image(const std::string &bytes, FileFormat format, const std::filesystem::path &path) {
    return format == FileFormat::png ? decode_png(bytes, path) : decode_pfm(bytes, path);
}

Image read_image(const std::filesystem::path &path) {
    FileFormat format = file_format(path);
    return decode_image(read_file(path), format, path);
}

}  // namespace cylcast
