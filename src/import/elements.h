// Element colours for the molecule importer: Jmol's CPK scheme, given in sRGB as
// Jmol states it, turned into the linear albedo cylcast's colours are.
#pragma once

#include <cstdint>
#include <glm/vec3.hpp>

namespace cylcast {

struct Srgb8 {
    std::uint8_t r, g, b;
};

// Element numbers are atomic numbers, 1 (H) to 118 (Og), as gemmi's El counts them;
// 0 is an unknown element and 119 deuterium.
inline constexpr int kUnknownElement = 0;
inline constexpr int kDeuterium = 119;

// Jmol's colour of the element; kUnknownColor for 0, for Ds..Og (Jmol gives none) and
// for any number outside 0..119.
Srgb8 element_srgb(int element);
inline constexpr Srgb8 kUnknownColor{0xFF, 0x14, 0x93};  // deep pink, unlike any element's

// The sRGB transfer function undone, exactly (IEC 61966-2-1): c = v / 255, then
// c / 12.92 when c <= 0.04045, else ((c + 0.055) / 1.055)^2.4, in double, rounded to float.
glm::vec3 srgb_to_linear(Srgb8 color);

// element_srgb(element) as linear albedo, from a table computed once.
glm::vec3 element_color(int element);

}  // namespace cylcast
