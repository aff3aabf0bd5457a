// The bytes of a binary import, read at an offset: from memory (the fuzzer, the tests)
// or from a file, a piece at a time, so that a reader of large files (tck.h, trk.h)
// is one text for both and never holds the whole file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace cylcast {

class ByteSource {
public:
    virtual ~ByteSource() = default;
    virtual std::uint64_t size() const = 0;
    // Copies the `n` bytes at `offset` to `out`; the range lies within size().
    // Throws InputError when the file cannot be read.
    virtual void read(std::uint64_t offset, std::size_t n, char *out) const = 0;
};

// Views `bytes`, which must outlive it.
std::unique_ptr<ByteSource> memory_source(std::string_view bytes);

// A regular file, opened now: InputError "<path>: cannot open: <reason>", or
// "<path>: is not a regular file" for a pipe or a device, whose size is not known.
std::unique_ptr<ByteSource> file_source(const std::filesystem::path &path);

// Reads a source from `offset` on, in order, a piece of at least 1 MiB at a time, so
// that many small records cost few reads.
class SequentialReader {
public:
    SequentialReader(const ByteSource &bytes, std::uint64_t offset) : bytes_(bytes), at_(offset) {}
    std::uint64_t position() const { return at_; }
    std::uint64_t left() const { return bytes_.size() - at_; }
    // The next `n` bytes, n <= left(), valid until the next call.
    const char *take(std::size_t n);

private:
    const ByteSource &bytes_;
    std::uint64_t at_;
    std::vector<char> buffer_;
    std::uint64_t buffer_at_ = 0;  // the file offset of buffer_[0]
};

}  // namespace cylcast
