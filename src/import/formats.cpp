#include "import/formats.h"

#include <algorithm>
#include <cctype>

namespace cylcast {
namespace {

std::string lower(std::string text) {
    std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return text;
}

std::size_t molecule_count() {
    return std::count_if(kExtensions.begin(), kExtensions.end(), [](const Extension &e) { return e.gzip; });
}

}  // namespace

std::string lower_extension(const std::filesystem::path &path) {
    return lower(path.filename().extension().string());
}

std::optional<NamedFormat> format_of(const std::filesystem::path &path) {
    const std::filesystem::path name = path.filename();
    std::string extension = lower_extension(name);
    const bool gzipped = extension == ".gz";
    if (gzipped) extension = lower_extension(name.stem());
    for (const Extension &e : kExtensions)
        if (e.spelling == extension && (e.gzip || !gzipped)) return NamedFormat{e.format, gzipped};
    return std::nullopt;
}

std::string molecule_extensions() {
    const std::size_t count = molecule_count();
    std::string text;
    std::size_t k = 0;
    for (const Extension &e : kExtensions) {
        if (!e.gzip) continue;
        text += (k == 0 ? "" : k + 1 == count ? " or " : ", ") + std::string(e.spelling);
        ++k;
    }
    return text;
}

// The molecules' .gz is said once, after the last of them.
std::string known_extensions() {
    std::string text;
    std::size_t molecules_left = molecule_count();
    for (const Extension &e : kExtensions) {
        if (e.spelling.empty()) continue;
        text += (text.empty() ? "" : ", ") + std::string(e.spelling);
        if (e.gzip && --molecules_left == 0) text += ", each of the molecules also .gz";
    }
    return text;
}

}  // namespace cylcast
