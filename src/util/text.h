// Counts and numbers in messages: "1 light", "2 lights"; a float as short as it reads.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>

namespace cylcast {

inline std::string count_of(std::uint64_t n, const std::string &one, const std::string &many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
}
inline std::string count_of(std::uint64_t n, const std::string &one) { return count_of(n, one, one + "s"); }

// The shortest text that reads back as x.
inline std::string shortest_text(float x) {
    char text[32];
    return std::string(text, std::to_chars(text, text + sizeof text, x).ptr);
}

}  // namespace cylcast
