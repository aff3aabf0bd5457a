#include "frame/frame.h"

#include <algorithm>

namespace cylcast {

std::vector<RowRange> bands(unsigned width, unsigned height, unsigned rows, std::size_t budget) {
    if (rows == 0) rows = unsigned(std::max<std::size_t>(1, budget / (std::size_t(width) * kPixelRecordBytes)));
    std::vector<RowRange> out;
    for (unsigned first = 0; first < height; first += rows) out.push_back({first, std::min(rows, height - first)});
    return out;
}

}  // namespace cylcast
