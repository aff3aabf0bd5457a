#include "import/hdf5.h"

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "scene/cylinder_rules.h"
#include "scene/hdf5_table.h"
#include "util/error.h"

namespace cylcast {
namespace {

using namespace hdf5;

// Rows read at a time: 2^14 rows of base, top, radius and color as doubles are 1.25 MiB,
// small beside a share of 10^5 cylinders (4.4 MB), and no slower than 2^16 (10^6 rows
// of float32 in 0.05 to 0.09 s on the 2-core build machine, against 0.13 s).
constexpr hsize_t kBlockRows = hsize_t(1) << 14;

// HDF5's signature, at the start of the file or after a user block of 512 bytes times a
// power of two.
constexpr std::string_view kSignature = "\x89HDF\r\n\x1a\n";

[[noreturn]] void fail(const std::string &file, const std::string &what) {
    throw InputError(file + ": " + what);
}

// The bytes [offset, offset + count) of the file, or none where it is shorter.
std::string bytes_at(std::ifstream &in, std::uint64_t offset, std::size_t count) {
    std::string bytes(count, '\0');
    in.clear();
    if (!in.seekg(std::streamoff(offset)) || !in.read(bytes.data(), std::streamsize(count))) return {};
    return bytes;
}

std::uint64_t little_endian(std::string_view bytes, std::size_t at) {
    std::uint64_t value = 0;
    for (std::size_t k = 8; k-- > 0;) value = value << 8 | static_cast<unsigned char>(bytes[at + k]);
    return value;
}

// Whether `address` (relative to the superblock's base) holds `magic` within the file.
bool holds(std::ifstream &in, std::uint64_t size, std::uint64_t base, std::uint64_t address, std::string_view magic) {
    return address <= size && base <= size - address && bytes_at(in, base + address, magic.size()) == magic;
}

// libhdf5 1.10.8 crashes (a null memcpy in H5F__accum_read, under H5Lexists) looking a
// name up in a root group whose local heap is damaged: tests/fuzz/hdf5_crashes/ holds
// what hdf5_fuzz found, which h5py crashes on too. For superblocks of versions 0 and 1
// with 8-byte addresses, as h5py and cylcast write them, the root group's symbol table,
// which the superblock caches, is checked first: its B-tree ("TREE") and its local heap
// ("HEAP", with its data) where the superblock says, within the file.
// libhdf5 1.10.8 also trusts a dataset's messages where hdf5_fuzz found it failing: it
// overruns a buffer (in H5T_copy, under H5Dopen2) on an enumeration datatype whose size
// is not its base type's (h5py's booleans, the caps), and reads from a null buffer (in
// H5D__select_read, under H5Dread) where a compact layout holds fewer bytes than the
// dataspace and datatype need. So each object the root group names is read as far as
// those messages (version 1 object headers, as h5py and cylcast write them), and such a
// file is refused. Whatever does not read as that layout is left to libhdf5.
struct Reader {
    std::ifstream &in;
    std::uint64_t size, base;
    int budget = 4096;  // reads, so that no damaged file loops

    std::string at(std::uint64_t address, std::size_t count) {
        if (--budget < 0 || address > size || base > size - address) return {};
        return bytes_at(in, base + address, count);
    }
};

std::uint32_t little_endian32(std::string_view bytes, std::size_t at) {
    return std::uint32_t(little_endian(std::string(bytes.substr(at, 4)) + std::string(4, '\0'), 0));
}

// What a dataset's header says of its data, over all of its blocks.
struct DataFacts {
    bool bad_enum = false;
    std::uint64_t element = 0;             // the datatype's size
    std::optional<double> elements;        // the dataspace's, as a product of its dimensions
    std::optional<std::uint64_t> compact;  // a compact layout's bytes

    void read(unsigned type, std::string_view m) {
        if (type == 3 && m.size() >= 8) {
            element = little_endian32(m, 4);
            if ((m[0] & 0x0f) == 8 && m.size() >= 16)  // an enumeration over a base type
                bad_enum = (m[8] & 0x0f) != 0 || little_endian32(m, 12) != element;
        }
        const unsigned version = m.empty() ? 0 : static_cast<unsigned char>(m[0]);
        if (type == 1 && m.size() >= 2 && (version == 1 || version == 2)) {
            const std::size_t rank = static_cast<unsigned char>(m[1]), first = version == 1 ? 8 : 4;
            if (m.size() < first + 8 * rank) return;
            double product = 1;
            for (std::size_t d = 0; d < rank; ++d) product *= double(little_endian(std::string(m.substr(first + 8 * d, 8)), 0));
            elements = product;
        }
        if (type == 8 && m.size() >= 4 && version == 3 && m[1] == 0)
            compact = std::uint64_t(static_cast<unsigned char>(m[2])) | std::uint64_t(static_cast<unsigned char>(m[3])) << 8;
    }
    const char *damage() const {
        if (bad_enum) return "an enumeration's size is not its base type's (libhdf5 would overrun a buffer on it)";
        if (compact && elements && double(*compact) < *elements * double(element))
            return "a compact dataset holds fewer bytes than its shape and type need (libhdf5 would read past them)";
        return nullptr;
    }
};

// Object header messages from `address`, `length` bytes of them; continuations followed.
void read_messages(Reader &r, std::uint64_t address, std::uint64_t length, int depth, DataFacts &facts) {
    const std::string block = r.at(address, std::size_t(std::min<std::uint64_t>(length, 1 << 16)));
    for (std::size_t at = 0; depth < 8 && at + 8 <= block.size();) {
        const unsigned type = unsigned(static_cast<unsigned char>(block[at])) | unsigned(static_cast<unsigned char>(block[at + 1])) << 8;
        const std::size_t body = at + 8, bytes = little_endian32(block, at + 2) & 0xffffu;
        if (body + bytes > block.size()) return;
        facts.read(type, std::string_view(block.data() + body, bytes));
        if (type == 0x10 && bytes >= 16)
            read_messages(r, little_endian(block, body), little_endian(block, body + 8), depth + 1, facts);
        at = body + bytes;
    }
}

const char *damaged_object(Reader &r, std::uint64_t address) {
    const std::string header = r.at(address, 16);
    if (header.size() < 16 || header[0] != 1) return nullptr;  // not a version 1 object header
    DataFacts facts;
    read_messages(r, address + 16, little_endian32(header, 8), 0, facts);
    return facts.damage();
}

// The objects of a group's B-tree (version 1, of symbol table nodes), `level` deep.
const char *damaged_group(Reader &r, std::uint64_t tree, int level) {
    const std::string node = r.at(tree, 24);
    if (node.size() < 24 || node.compare(0, 4, "TREE") != 0 || node[4] != 0 || node[5] != level || level > 8) return nullptr;
    const unsigned entries = unsigned(static_cast<unsigned char>(node[6])) | unsigned(static_cast<unsigned char>(node[7])) << 8;
    const std::string keys = r.at(tree + 24, std::size_t(entries) * 16 + 8);
    for (unsigned e = 0; keys.size() == std::size_t(entries) * 16 + 8 && e < entries; ++e) {
        const std::uint64_t child = little_endian(keys, 8 + 16 * e);
        if (level > 0) {
            if (const char *damage = damaged_group(r, child, level - 1)) return damage;
            continue;
        }
        const std::string table = r.at(child, 8);
        if (table.size() < 8 || table.compare(0, 4, "SNOD") != 0) continue;
        const unsigned symbols = unsigned(static_cast<unsigned char>(table[6])) | unsigned(static_cast<unsigned char>(table[7])) << 8;
        const std::string entries_of = r.at(child + 8, std::size_t(symbols) * 40);
        for (unsigned k = 0; entries_of.size() == std::size_t(symbols) * 40 && k < symbols; ++k)
            if (const char *damage = damaged_object(r, little_endian(entries_of, 40 * k + 8))) return damage;
    }
    return nullptr;
}

void check_root_group(std::ifstream &in, const std::string &file, std::uint64_t size, std::uint64_t base) {
    const std::string super = bytes_at(in, base, 96 + 4);
    const auto byte = [&](std::size_t at) { return static_cast<unsigned char>(super[at]); };
    if (super.empty() || byte(8) > 1 || byte(13) != 8 || byte(14) != 8) return;  // version, sizes of addresses
    const std::size_t entry = byte(8) == 0 ? 56 : 60;  // after the four addresses
    if (byte(entry + 16) != 1) return;  // no symbol table cached
    const std::uint64_t tree = little_endian(super, entry + 24), heap = little_endian(super, entry + 32);
    const std::string header = holds(in, size, base, heap, "HEAP") ? bytes_at(in, base + heap, 32) : "";
    const std::uint64_t data_size = header.empty() ? 0 : little_endian(header, 8);
    const std::uint64_t data = header.empty() ? 0 : little_endian(header, 24);
    if (!holds(in, size, base, tree, "TREE") || header.empty() || data > size || data_size > size - data ||
        base > size - data - data_size)
        fail(file, "is a damaged HDF5 file: its root group is not where its superblock says (libhdf5 would crash "
                   "on it)");
    Reader reader{in, size, base};
    const std::string root = reader.at(tree, 6);
    if (root.size() < 6) return;
    if (const char *damage = damaged_group(reader, tree, static_cast<unsigned char>(root[5])))
        fail(file, std::string("is a damaged HDF5 file: ") + damage);
}

// What protects libhdf5 from files that are not HDF5 at all: it opens only a regular
// file that holds the signature where HDF5 looks for it, with a root group that is
// whole (check_root_group). Returns the file's size.
std::uint64_t check_file(const std::filesystem::path &path) {
    const std::string file = path.string();
    struct stat info {};
    if (::stat(file.c_str(), &info) != 0) fail(file, std::string("cannot open: ") + std::strerror(errno));
    if (!S_ISREG(info.st_mode)) fail(file, "is not a regular file (an HDF5 table is read in place)");
    std::ifstream in(path, std::ios::binary);
    const auto size = std::uint64_t(info.st_size);
    for (std::uint64_t offset = 0; offset + kSignature.size() <= size; offset = std::max<std::uint64_t>(512, 2 * offset)) {
        if (bytes_at(in, offset, kSignature.size()) != kSignature) continue;
        check_root_group(in, file, size, offset);
        return size;
    }
    fail(file, "is not an HDF5 file (no HDF5 signature)");
}

std::string type_name(hid_t type) {
    const std::string bytes = " of " + std::to_string(H5Tget_size(type)) + " bytes";
    switch (H5Tget_class(type)) {
    case H5T_INTEGER: return "integers" + bytes;
    case H5T_FLOAT: return "floats" + bytes;
    case H5T_STRING: return "strings";
    case H5T_ENUM: return "an enumeration";
    case H5T_COMPOUND: return "compound values";
    default: return "another type";
    }
}

// The shortest text that reads back as the value, as float32 when the file holds floats.
std::string shown(double value, bool single) {
    if (std::isnan(value)) return "nan";
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
    char text[32];
    const auto end = single && std::abs(value) <= FLT_MAX ? std::to_chars(text, text + sizeof text, float(value)).ptr
                                                          : std::to_chars(text, text + sizeof text, value).ptr;
    return std::string(text, end);
}

// One dataset of the table: its shape and type checked, its rows read by block.
class Column {
public:
    enum class Kind { numbers, flags };

    // An absent optional dataset gives a Column that is not present().
    Column(hid_t file, const char *name, std::size_t columns, Kind kind, bool required, const std::string &source)
        : name_(name), columns_(columns), source_(source) {
        H5L_info_t link{};
        const htri_t exists = H5Lexists(file, name, H5P_DEFAULT);
        if (exists < 0) fail("could not be looked up (HDF5 refused the file's root group: the file is damaged)");
        if (exists == 0) {
            if (required) fail("is missing (a table holds base, top and radius, and optionally color and caps)");
            return;
        }
        if (H5Lget_info(file, name, &link, H5P_DEFAULT) < 0 || link.type != H5L_TYPE_HARD)
            fail("must be a dataset of the file itself, not a link");
        set_ = Dataset(H5Dopen2(file, name, H5P_DEFAULT));
        if (!set_.valid()) fail("is not a dataset");
        check_shape();
        check_type(kind);
    }

    bool present() const { return set_.valid(); }
    hsize_t rows() const { return rows_; }
    const std::string &name() const { return name_; }

    [[noreturn]] void fail(const std::string &problem) const { fail("", problem); }
    // `where` follows the name: "[3]" for "radius[3] must be > 0".
    [[noreturn]] void fail(const std::string &where, const std::string &problem) const {
        cylcast::fail(source_, name_ + where + " " + problem);
    }

    // Rows [start, start + count) as doubles, `columns_` a row.
    void read(hsize_t start, hsize_t count, std::vector<double> &out) const {
        out.resize(count * columns_);
        read_into(start, count, H5T_NATIVE_DOUBLE, out.data());
    }

    // Rows [start, start + count) of flags, true where the value stored is not zero.
    // Read in the file's own type, unconverted: libhdf5 converts an enumeration's values
    // by their names, and leaves what it cannot map as whatever its conversion buffer
    // held, which differs with the rows read (a share of a damaged file then read
    // other flags than the whole, as hdf5_fuzz found).
    void read_flags(hsize_t start, hsize_t count, std::vector<bool> &out) const {
        const Datatype file_type(H5Dget_type(set_.get()));
        if (!file_type.valid()) fail("could not be read");
        const std::size_t size = H5Tget_size(file_type.get());
        std::vector<unsigned char> bytes(count * size);
        read_into(start, count, file_type.get(), bytes.data());
        out.assign(count, false);
        for (std::size_t i = 0; i < count; ++i)
            out[i] = std::any_of(&bytes[i * size], &bytes[i * size] + size, [](unsigned char b) { return b != 0; });
    }

    // The checks of api/cylinder_arrays.cpp's Column, for the rows of a file.
    float number(double x, hsize_t row, std::size_t column) const {
        obey(rules::finite(x), row, column, x);
        obey(rules::float_range(x), row, column, x);
        return static_cast<float>(x);
    }
    float coordinate(double x, hsize_t row, std::size_t column) const {
        const float f = number(x, row, column);
        obey(rules::coordinate(f), row, column, x);
        return f;
    }
    // Shows the value as given, not its rounding: 1e-50 is positive but rounds to zero.
    float radius(double x, hsize_t row) const {
        const float f = coordinate(x, row, 0);
        obey(rules::positive(f), row, 0, x);
        return f;
    }
    float color_component(double x, hsize_t row, std::size_t column) const {
        const float f = number(x, row, column);
        obey(rules::color_component(f), row, column, x);
        return f;
    }
    std::string point(const glm::vec3 &p) const {
        std::string text = "[";
        text += shown(p.x, true) + ", " + shown(p.y, true) + ", " + shown(p.z, true);
        return text += "]";
    }

    static std::string row_index(hsize_t row) {
        std::string text = "[";  // appended, not "[" + ...: gcc 12 warns of an overlap there that is none
        text += std::to_string(row);
        return text += "]";
    }

private:
    void check_shape() {
        const Dataspace space(H5Dget_space(set_.get()));
        if (!space.valid()) fail("could not be read");
        const std::string shape = columns_ == 1 ? "N" : "N x " + std::to_string(columns_);
        if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE) fail("must be an array (" + shape + "), got a scalar");
        const int rank = H5Sget_simple_extent_ndims(space.get());
        std::array<hsize_t, H5S_MAX_RANK> dims{};
        if (rank < 0 || H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) != rank) fail("could not be read");
        const int expected = columns_ == 1 ? 1 : 2;
        if (rank != expected || (rank == 2 && dims[1] != columns_)) {
            std::string got;
            for (int k = 0; k < rank; ++k) got += (k == 0 ? "" : " x ") + std::to_string(dims[k]);
            fail("must be " + shape + ", got " + (rank == 0 ? "no dimensions" : got));
        }
        rows_ = dims[0];
    }

    void check_type(Kind kind) {
        const Datatype type(H5Dget_type(set_.get()));
        if (!type.valid()) fail("could not be read");
        const H5T_class_t type_class = H5Tget_class(type.get());
        const std::size_t size = H5Tget_size(type.get());
        if (kind == Kind::numbers && !(type_class == H5T_FLOAT && (size == 4 || size == 8)))
            fail("must hold float32 or float64, got " + type_name(type.get()));
        // h5py writes booleans as an enumeration of 8-bit integers.
        if (kind == Kind::flags && !((type_class == H5T_INTEGER || type_class == H5T_ENUM) && size <= 8))
            fail("must hold integers or booleans, got " + type_name(type.get()));
        single_ = size == 4;
    }

    void read_into(hsize_t start, hsize_t count, hid_t memory_type, void *out) const {
        if (count == 0) return;
        const Dataspace file_space(H5Dget_space(set_.get()));
        const hsize_t offset[2] = {start, 0}, extent[2] = {count, columns_};
        const int rank = columns_ == 1 ? 1 : 2;
        const Dataspace memory_space(H5Screate_simple(rank, extent, nullptr));
        if (!file_space.valid() || !memory_space.valid() ||
            H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, offset, nullptr, extent, nullptr) < 0 ||
            H5Dread(set_.get(), memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, out) < 0)
            fail("could not be read (rows " + std::to_string(start) + " to " + std::to_string(start + count - 1) + ")");
    }

    void obey(const char *problem, hsize_t row, std::size_t column, double x) const {
        if (problem == nullptr) return;
        const std::string where = row_index(row) + (columns_ == 1 ? "" : row_index(column));
        fail(where, problem + (", got " + shown(x, single_)));
    }

    std::string name_;
    std::size_t columns_;
    const std::string &source_;
    Dataset set_;
    hsize_t rows_ = 0;
    bool single_ = true;
};

// The table's datasets, checked against each other.
struct Table {
    Column base, top, radius, color, caps;

    Table(hid_t file, const std::string &source)
        : base(file, kBase, 3, Column::Kind::numbers, true, source),
          top(file, kTop, 3, Column::Kind::numbers, true, source),
          radius(file, kRadius, 1, Column::Kind::numbers, true, source),
          color(file, kColor, 3, Column::Kind::numbers, false, source),
          caps(file, kCaps, 1, Column::Kind::flags, false, source) {
        if (base.rows() > kMaxCylinders)
            base.fail("has " + std::to_string(base.rows()) + " rows, more than the " + std::to_string(kMaxCylinders) +
                      " cylinders a scene may hold");
        for (const Column *c : {&top, &radius, &color, &caps})
            if (c->present() && c->rows() != base.rows())
                c->fail("must have a row for each of the " + std::to_string(base.rows()) + " rows of base, got " +
                        std::to_string(c->rows()));
    }
};

// One block of rows, checked, appended to the scene.
struct Block {
    std::vector<double> base, top, radius, color;
    std::vector<bool> caps;

    void read(const Table &t, hsize_t start, hsize_t count) {
        t.base.read(start, count, base);
        t.top.read(start, count, top);
        t.radius.read(start, count, radius);
        if (t.color.present()) t.color.read(start, count, color);
        if (t.caps.present()) t.caps.read_flags(start, count, caps);
    }

    void append(const Table &t, hsize_t start, hsize_t count, LargeVector<CylinderDesc> &out) const {
        for (hsize_t i = 0; i < count; ++i) {
            const hsize_t row = start + i;
            CylinderDesc c;
            for (std::size_t k = 0; k < 3; ++k) {
                c.base[int(k)] = t.base.coordinate(base[3 * i + k], row, k);
                c.top[int(k)] = t.top.coordinate(top[3 * i + k], row, k);
            }
            c.radius = t.radius.radius(radius[i], row);
            if (t.color.present())
                for (std::size_t k = 0; k < 3; ++k) c.color[int(k)] = t.color.color_component(color[3 * i + k], row, k);
            if (t.caps.present()) c.ends = caps[i] ? kCapped : kOpen;
            if (const char *problem = rules::distinct_ends(c.base, c.top))
                t.top.fail(Column::row_index(row), problem + Column::row_index(row) + ", got " + t.top.point(c.top));
            out.push_back(c);
        }
    }
};

}  // namespace

Scene load_hdf5(const std::filesystem::path &path, Share share) {
    const std::string source = path.string();
    const std::uint64_t size = check_file(path);
    silence_errors();
    const File file(H5Fopen(source.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
    if (!file.valid()) fail(source, "could not be opened as an HDF5 file");
    const Table table(file.get(), source);
    const hsize_t first = share.first(table.base.rows()), end = share.end(table.base.rows());
    Scene scene;
    // At most a row a byte of the file: a small file that claims many rows reserves little.
    scene.cylinders.reserve(std::min<std::uint64_t>(end - first, size));
    Block block;
    for (hsize_t start = first; start < end; start += kBlockRows) {
        const hsize_t count = std::min(kBlockRows, end - start);
        block.read(table, start, count);
        block.append(table, start, count, scene.cylinders);
    }
    if (!share.whole())
        for (hsize_t row = first; row < end; ++row) scene.indices.push_back(std::uint32_t(row));
    return scene;
}

}  // namespace cylcast
