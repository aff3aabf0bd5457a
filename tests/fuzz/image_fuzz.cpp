// libFuzzer's entry point for the image readers that `cylcast diff` reads outside
// files with: the bytes are decoded as a PNG and as a PFM (decode_image, what
// read_image does once the file is read). An InputError naming the file is the right
// answer to bad bytes; any other exception escapes and, like a crash, a sanitizer
// report, an allocation past -rss_limit_mb or a timeout, is a finding. So is an
// image that is not what the reader promises: as many samples as its size says, 8-bit
// PNG samples, one or three PFM channels. Built by scripts/fuzz.sh (-DCYLCAST_FUZZ=ON).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "image/image_file.h"
#include "util/error.h"

namespace {

void decode(const std::string &bytes, cylcast::FileFormat format, const std::string &name) {
    cylcast::Image image;
    try {
        image = cylcast::decode_image(bytes, format, name);
    } catch (const cylcast::InputError &error) {
        if (!std::string(error.what()).starts_with(name + ": ")) std::abort();
        return;
    }
    if (image.width == 0 || image.height == 0) std::abort();
    const std::size_t samples = std::size_t(image.width) * image.height * image.channels;
    if (format == cylcast::FileFormat::png) {
        // 8-bit: every sample a byte, and no floats beside them.
        if (!image.eight_bit || image.channels < 1 || image.channels > 4) std::abort();
        if (image.bytes.size() != samples || !image.samples.empty()) std::abort();
    } else if (image.eight_bit || (image.channels != 1 && image.channels != 3) || image.samples.size() != samples ||
               !image.bytes.empty()) {
        std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const std::string bytes(reinterpret_cast<const char *>(data), size);
    decode(bytes, cylcast::FileFormat::png, "fuzz.png");
    decode(bytes, cylcast::FileFormat::pfm, "fuzz.pfm");
    return 0;
}
