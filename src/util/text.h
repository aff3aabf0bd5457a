// Counts and numbers in messages: "1 light", "2 lights"; a float as short as it reads.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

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

// The edits (a letter added, removed, changed, or two neighbours swapped) that make
// `a` into `b`, ASCII case ignored: the optimal string alignment distance.
inline std::size_t edit_distance(std::string_view a, std::string_view b) {
    auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? char(c - 'A' + 'a') : c; };
    const std::size_t n = b.size() + 1;
    std::vector<std::size_t> before(n), last(n), row(n);  // rows i - 2, i - 1 and i
    for (std::size_t j = 0; j < n; ++j) last[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        row[0] = i;
        for (std::size_t j = 1; j < n; ++j) {
            const bool same = lower(a[i - 1]) == lower(b[j - 1]);
            row[j] = std::min({last[j] + 1, row[j - 1] + 1, last[j - 1] + (same ? 0 : 1)});
            if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
                row[j] = std::min(row[j], before[j - 2] + 1);
        }
        before.swap(last);
        last.swap(row);
    }
    return last[b.size()];
}

}  // namespace cylcast
