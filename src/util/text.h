// Counts in messages, in the grammar a reader expects: "1 light", "2 lights".
#pragma once

#include <cstdint>
#include <string>

namespace cylcast {

inline std::string count_of(std::uint64_t n, const std::string &one, const std::string &many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
}
inline std::string count_of(std::uint64_t n, const std::string &one) { return count_of(n, one, one + "s"); }

}  // namespace cylcast
