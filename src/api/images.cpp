#include <algorithm>
#include <string>

#include "api/guard.h"
#include "cylcast/image.h"
#include "image/image.h"
#include "image/image_file.h"
#include "session/conversions.h"
#include "session/images.h"

namespace cylcast::api {
namespace {

constexpr std::array<Aov, kAovCount> kAll = [] {
    std::array<Aov, kAovCount> all{};
    for (std::size_t i = 0; i < kAovCount; ++i) all[i] = session::external(kAovs[i].aov);
    return all;
}();

}  // namespace

Aov aov_from_name(std::string_view name) {
    const std::optional<cylcast::Aov> aov = parse_aov(name);
    if (!aov) throw InputError("aov must be " + aov_choices() + ", got \"" + std::string(name) + "\"");
    return session::external(*aov);
}

const char *name_of(Aov aov) {
    return aov_name(session::internal(aov));
}

std::span<const Aov> all_aovs() {
    return kAll;
}

void check_output(const std::filesystem::path &path, Aov aov, bool preview, bool transparent) {
    guarded([&] {
        const bool eight_bit = check_output_path(path) == FileFormat::png;
        check_aov_encoding(session::internal(aov), eight_bit, preview, transparent);
    });
}

void save(const Image &image, const std::filesystem::path &path, bool preview, const std::atomic<bool> *cancel) {
    guarded([&] {
        const bool eight_bit = check_output_path(path) == FileFormat::png;
        check_aov_encoding(session::internal(image.aov), eight_bit, preview);
        write_image(path, session::file_image(image, eight_bit, preview), cancel);
    });
}

}  // namespace cylcast::api
