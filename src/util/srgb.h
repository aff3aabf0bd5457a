// The sRGB transfer function undone (IEC 61966-2-1), for colours given as display
// values: the element table's 8-bit colours and a streamline's direction. In double,
// rounded to float once, so every caller gets the same bits for the same value.
#pragma once

#include <cmath>

namespace cylcast {

// `encoded` in [0, 1]: c / 12.92 for c <= 0.04045, else ((c + 0.055) / 1.055)^2.4.
inline float srgb_to_linear(double encoded) {
    return float(encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4));
}

}  // namespace cylcast
