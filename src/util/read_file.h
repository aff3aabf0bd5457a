// Whole files read into memory, up to a limit. A file whose size is known (a regular
// file) is refused before a byte is read; one whose size is not (a pipe, a device such
// as /dev/zero, a file in /proc) as soon as it passes the limit, or when memory runs
// out before that: neither hangs, nor grows until the process dies.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace cylcast {

struct ReadLimit {
    std::size_t bytes;        // the most a file may hold
    const char *description;  // for the messages: "the 4 GiB a scene may be"
};

// The file's bytes, then `padding` zero bytes, counted in the size: a parser that reads
// past the end of its text (simdjson) reads bytes the string holds. Throws
// InputError naming the path: "<path>: cannot open: <reason>", "<path>: cannot read:
// <reason>", "<path>: is N bytes, more than <limit>", or, for a file whose size is
// not known, "<path>: holds more than <limit> ..." and "<path>: memory ran out ...".
// "-" reads standard input to its end (a closed or empty one is an InputError).
std::string read_whole_file(const std::filesystem::path &path, ReadLimit limit, std::size_t padding = 0);
inline const std::filesystem::path kStandardInput = "-";

}  // namespace cylcast
