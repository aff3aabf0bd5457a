#include "import/tck.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <vector>

#include "import/byte_source.h"
#include "import/fields.h"
#include "util/error.h"

// The header is read in pieces until its END line; the points then in pieces of
// kChunk bytes (a whole number of triplets of either width), decoded straight into
// the streamlines, so the reader holds one piece of the file at a time.

namespace cylcast {
namespace {

constexpr std::size_t kHeaderPiece = std::size_t(64) << 10;
constexpr std::size_t kChunk = std::size_t(3) << 19;  // 1.5 MiB: 2^16 triplets of Float64

struct Datatype {
    std::size_t bytes;  // of one coordinate: 4 or 8
    bool big_endian;
};

struct TckHeader {
    Datatype type{};
    std::uint64_t offset = 0;
    std::optional<std::uint64_t> count;
};

[[noreturn]] void fail(const std::string &source, const std::string &problem) {
    throw InputError(source + ": " + problem);
}

std::string lower(std::string_view s) {
    std::string out(s);
    for (char &c : out) c = char(c >= 'A' && c <= 'Z' ? c + 32 : c);
    return out;
}

std::string_view trimmed(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

// The header's text, to its END line and that line's newline: read in pieces.
std::string header_text(const ByteSource &bytes, const std::string &source) {
    std::string text;
    const std::uint64_t limit = std::min<std::uint64_t>(bytes.size(), kMaxTckHeaderBytes);
    while (text.size() < limit) {
        const std::size_t before = text.size(), n = std::size_t(std::min<std::uint64_t>(kHeaderPiece, limit - before));
        text.resize(before + n);
        bytes.read(before, n, text.data());
        const std::size_t from = before < 4 ? 0 : before - 4;
        const std::size_t end = text.find("\nEND\n", from);
        if (end != std::string::npos) return text.substr(0, end + 5);
    }
    if (text.size() >= 4 && text.compare(text.size() - 4, 4, "\nEND") == 0)
        fail(source, "the header's END line is the end of the file: there are no points after it");
    if (bytes.size() > kMaxTckHeaderBytes)
        fail(source, "no END line in the header's first " + std::to_string(kMaxTckHeaderBytes >> 20) + " MiB");
    fail(source, "the header has no END line: it runs to the end of the file");
}

Datatype datatype_of(std::string_view value, const std::string &source) {
    const std::string v = lower(value);
    if (v == "float32le") return {4, false};
    if (v == "float32be") return {4, true};
    if (v == "float64le") return {8, false};
    if (v == "float64be") return {8, true};
    fail(source, "datatype must be Float32LE, Float32BE, Float64LE or Float64BE, got " + fields::show(value));
}

std::uint64_t number_of(std::string_view value, const std::string &source, std::size_t line, const char *key) {
    std::uint64_t n = 0;
    if (value.empty() || value.size() > 18 || !std::all_of(value.begin(), value.end(), [](char c) {
            return c >= '0' && c <= '9';
        })) {
        fail(source, "line " + std::to_string(line) + ": " + key + " must be a whole number, got " +
                         fields::show(value));
    }
    for (const char c : value) n = n * 10 + std::uint64_t(c - '0');
    return n;
}

// "file: . 1234": the points are in this file, from byte 1234.
std::uint64_t data_offset(std::string_view value, const std::string &source, std::size_t line) {
    if (value.size() < 2 || value[0] != '.' || (value[1] != ' ' && value[1] != '\t')) {
        fail(source, "line " + std::to_string(line) + ": file must be \". OFFSET\" (the points in this file; a "
                     "separate data file is not read), got " + fields::show(value));
    }
    return number_of(trimmed(value.substr(1)), source, line, "file's offset");
}

TckHeader parse_header(std::string_view text, const std::string &source) {
    TckHeader header;
    bool has_type = false, has_file = false;
    std::size_t line = 0, at = 0;
    while (at < text.size()) {
        const std::size_t eol = text.find('\n', at);
        const std::string_view row = trimmed(text.substr(at, eol - at));
        at = eol + 1;
        ++line;
        if (line == 1) {
            if (row != "mrtrix tracks")
                fail(source, "not a .tck file: its first line must be \"mrtrix tracks\", got " + fields::show(row));
            continue;
        }
        if (row == "END") break;
        const std::size_t colon = row.find(':');
        if (colon == std::string_view::npos)
            fail(source, "line " + std::to_string(line) + ": a header line is \"key: value\", got " + fields::show(row));
        const std::string key = lower(trimmed(row.substr(0, colon)));
        const std::string_view value = trimmed(row.substr(colon + 1));
        if (key == "datatype") {
            header.type = datatype_of(value, source);
            has_type = true;
        } else if (key == "file") {
            header.offset = data_offset(value, source, line);
            has_file = true;
        } else if (key == "count") {
            header.count = number_of(value, source, line, "count");
        }
    }
    if (!has_type) fail(source, "the header has no datatype line (such as \"datatype: Float32LE\")");
    if (!has_file) fail(source, "the header has no file line (such as \"file: . 1024\")");
    if (header.offset < text.size()) {
        fail(source, "file: the points' offset " + std::to_string(header.offset) + " lies inside the header, which ends at byte " +
                         std::to_string(text.size()));
    }
    return header;
}

template <class Word>
Word swapped(Word w) {
    if constexpr (sizeof(Word) == 4) return __builtin_bswap32(w);
    else return __builtin_bswap64(w);
}

template <class Float, class Word>
double coordinate(const char *p, bool swap) {
    Word w;
    std::memcpy(&w, p, sizeof w);
    if (swap) w = swapped(w);
    return double(std::bit_cast<Float>(w));
}

// Decodes the points a piece at a time, giving them to a sink streamline by streamline.
class PointReader {
public:
    PointReader(const TckHeader &header, const std::string &source, PointSink &sink)
        : header_(header), source_(source), sink_(sink),
          swap_(header.type.big_endian != (std::endian::native == std::endian::big)) {}

    // False once the end-of-file triplet is read.
    bool take(const char *p, std::size_t n, std::uint64_t at) {
        const std::size_t triplet = 3 * header_.type.bytes;
        for (std::size_t i = 0; i + triplet <= n; i += triplet) {
            if (!take_one(header_.type.bytes == 4 ? read<float, std::uint32_t>(p + i)
                                                  : read<double, std::uint64_t>(p + i),
                          at + i))
                return false;
        }
        return true;
    }

    // A last streamline without its NaN triplet is a streamline too.
    void finish() {
        if (points_in_line_ > 0) end_line();
    }

    std::uint64_t points() const { return points_; }
    std::uint64_t lines() const { return lines_; }

private:
    template <class Float, class Word>
    glm::dvec3 read(const char *p) const {
        return {coordinate<Float, Word>(p, swap_), coordinate<Float, Word>(p + sizeof(Word), swap_),
                coordinate<Float, Word>(p + 2 * sizeof(Word), swap_)};
    }

    std::string place(std::uint64_t at) const {
        return source_ + ": streamline " + std::to_string(lines_ + 1) + ", point " +
               std::to_string(points_in_line_ + 1) + " (byte " + std::to_string(at) + ")";
    }

    void count_one(std::uint64_t at) {
        if (points_ + lines_ < kMaxTractogramPoints) return;
        fail(place(at), "the file holds more than " + std::to_string(kMaxTractogramPoints) +
                            " points and streamlines, the most a tractogram may");
    }

    void end_line() {
        sink_.end_line();
        ++lines_;
        points_in_line_ = 0;
    }

    bool take_one(const glm::dvec3 &p, std::uint64_t at) {
        const int nans = std::isnan(p.x) + std::isnan(p.y) + std::isnan(p.z);
        const int infs = std::isinf(p.x) + std::isinf(p.y) + std::isinf(p.z);
        if (nans == 3) {
            count_one(at);
            end_line();
            return true;
        }
        if (infs == 3) return false;
        if (nans > 0 || infs > 0) {
            throw InputError(place(at) + ": three NaNs end a streamline and three infinities the file; one "
                             "alone is not a coordinate, got " + show(p));
        }
        if (!point_in_range(p)) fail_point(p, place(at));
        count_one(at);
        sink_.point(glm::vec3(p));
        ++points_;
        ++points_in_line_;
        return true;
    }

    static std::string show(const glm::dvec3 &p) {
        char text[96];
        std::snprintf(text, sizeof text, "%.9g, %.9g, %.9g", p.x, p.y, p.z);
        return text;
    }

    const TckHeader &header_;
    const std::string &source_;
    PointSink &sink_;
    bool swap_;
    std::uint64_t points_ = 0, lines_ = 0, points_in_line_ = 0;
};

void read_points(const ByteSource &bytes, const TckHeader &header, const std::string &source, PointSink &sink) {
    if (header.offset > bytes.size()) {
        fail(source, "file: the points' offset " + std::to_string(header.offset) + " lies beyond the file's " +
                         std::to_string(bytes.size()) + " bytes");
    }
    PointReader reader(header, source, sink);
    std::vector<char> piece(kChunk);
    for (std::uint64_t at = header.offset; at < bytes.size(); at += kChunk) {
        const std::size_t n = std::size_t(std::min<std::uint64_t>(kChunk, bytes.size() - at));
        bytes.read(at, n, piece.data());
        if (reader.take(piece.data(), n, at)) continue;
        reader.finish();
        if (header.count && *header.count != reader.lines()) {
            fail(source, "count: the header says " + std::to_string(*header.count) + " streamlines, the file holds " +
                             std::to_string(reader.lines()));
        }
        return;
    }
    const std::size_t triplet = 3 * header.type.bytes;
    const std::uint64_t data = bytes.size() - header.offset;
    if (data % triplet != 0) {
        fail(source, "truncated: the points end in the middle of a triplet (" + std::to_string(data) +
                         " bytes of points are not a whole number of " + std::to_string(triplet) + "-byte triplets)");
    }
    fail(source, "truncated: the points end after " + std::to_string(reader.points()) +
                     " points without the end-of-file triplet (three infinities)");
}

void scan(const ByteSource &bytes, const std::string &source, PointSink &sink) {
    read_points(bytes, parse_header(header_text(bytes, source), source), source, sink);
}

Streamlines parse(const ByteSource &bytes, const std::string &source) {
    // At most one point a 12 bytes of the file: reserved once, so the points are never copied.
    HoldingSink sink(std::size_t(std::min<std::uint64_t>(bytes.size() / 12, kMaxTractogramPoints)));
    scan(bytes, source, sink);
    return std::move(sink.lines);
}

}  // namespace

Streamlines parse_tck(std::string_view bytes, const std::string &source) {
    return parse(*memory_source(bytes), source);
}

Streamlines load_tck(const std::filesystem::path &path) {
    return parse(*file_source(path), path.string());
}

PointScan tck_scan(const std::filesystem::path &path) {
    return [path](PointSink &sink) { scan(*file_source(path), path.string(), sink); };
}

}  // namespace cylcast
