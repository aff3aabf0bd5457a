#include "scene/hdf5_table.h"

#include <cstdint>
#include <string>
#include <vector>

#include "util/error.h"
#include "util/output_file.h"

namespace cylcast::hdf5 {
namespace {

// The file is made in memory (HDF5's core driver) and its image written as any output
// file is: HDF5 writes to a name, and util/output_file.h's temporary has none to give.
class Writer {
public:
    explicit Writer(const std::filesystem::path &path) : name_(path.string()) {
        silence_errors();
        const Properties access(H5Pcreate(H5P_FILE_ACCESS));
        check(access.valid() && H5Pset_fapl_core(access.get(), std::size_t(1) << 20, false) >= 0, "set up");
        file_ = File(H5Fcreate(name_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()));
        check(file_.valid(), "create");
    }

    template <class T>
    void dataset(const char *name, hid_t file_type, hid_t memory_type, const std::vector<T> &values,
                 std::size_t columns) {
        const hsize_t dims[2] = {values.size() / columns, columns};
        const Dataspace space(H5Screate_simple(columns == 1 ? 1 : 2, dims, nullptr));
        check(space.valid(), "describe " + std::string(name));
        const Dataset set(H5Dcreate2(file_.get(), name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
        check(set.valid(), "create " + std::string(name));
        if (values.empty()) return;  // HDF5 takes no buffer for no rows
        check(H5Dwrite(set.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0,
              "write " + std::string(name));
    }

    std::string image() {
        check(H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) >= 0, "flush");
        const ssize_t size = H5Fget_file_image(file_.get(), nullptr, 0);
        check(size > 0, "take the image of");
        std::string bytes(std::size_t(size), '\0');
        check(H5Fget_file_image(file_.get(), bytes.data(), bytes.size()) == size, "take the image of");
        return bytes;
    }

private:
    void check(bool ok, const std::string &what) const {
        if (!ok) throw RenderError(name_ + ": HDF5 could not " + what + " the table");
    }

    std::string name_;
    File file_;
};

// The columns of the table, as written.
struct Columns {
    std::vector<float> base, top, radius, color;
    std::vector<std::uint8_t> caps;
};

void append(std::vector<float> &out, const glm::vec3 &v) {
    out.insert(out.end(), {v.x, v.y, v.z});
}

Columns columns_of(const std::filesystem::path &path, const LargeVector<CylinderDesc> &cylinders) {
    Columns c;
    for (std::size_t i = 0; i < cylinders.size(); ++i) {
        const CylinderDesc &cylinder = cylinders[i];
        // A table has no column for it: dropping it would change the picture.
        if (cylinder.specular >= 0)
            throw InputError(path.string() + ": a cylinder table holds no specular weight, and cylinders[" +
                             std::to_string(i) + "] has one (write the scene as .json)");
        if (!cylinder.plain() || cylinder.object != kOwnObject)
            throw InputError(path.string() + ": a cylinder table holds cylinders of one radius with flat or open "
                             "ends, and cylinders[" + std::to_string(i) + "] is a cone, has a round end or is part "
                             "of a tube (write the scene as .json)");
        append(c.base, cylinder.base);
        append(c.top, cylinder.top);
        c.radius.push_back(cylinder.radius);
        append(c.color, cylinder.color);
        c.caps.push_back(cylinder.ends == kCapped ? 1 : 0);
    }
    return c;
}

}  // namespace

void write_table(const std::filesystem::path &path, const LargeVector<CylinderDesc> &cylinders,
                 const std::atomic<bool> *cancel) {
    const Columns c = columns_of(path, cylinders);
    Writer writer(path);
    writer.dataset(kBase, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, c.base, 3);
    writer.dataset(kTop, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, c.top, 3);
    writer.dataset(kRadius, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, c.radius, 1);
    writer.dataset(kColor, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, c.color, 3);
    writer.dataset(kCaps, H5T_STD_U8LE, H5T_NATIVE_UINT8, c.caps, 1);
    write_file_replacing(path, writer.image(), cancel);
}

}  // namespace cylcast::hdf5
