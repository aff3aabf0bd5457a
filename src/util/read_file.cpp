#include "util/read_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <new>

#include "util/error.h"
#include "util/huge_pages.h"

namespace cylcast {
namespace {

// A stream of unknown size is read in buffers that double from this size.
constexpr std::size_t kFirstBuffer = std::size_t(64) << 10;

InputError failure(const std::filesystem::path &path, const char *what) {
    return InputError(path.string() + ": cannot " + what + ": " + std::strerror(errno));
}

std::string mebibytes(std::size_t bytes) {
    return std::to_string(bytes >> 20) + " MiB";
}

class Descriptor {
public:
    explicit Descriptor(int fd) : fd_(fd) {}
    ~Descriptor() {
        if (fd_ >= 0) ::close(fd_);
    }
    Descriptor(const Descriptor &) = delete;
    Descriptor &operator=(const Descriptor &) = delete;
    int get() const { return fd_; }

private:
    int fd_;
};

// Room for `size` bytes and `spare` more (the padding), or false when memory runs out: a file too
// big for this process is refused as the input's fault, like a render past the memory
// limits, rather than ending as std::bad_alloc (exit 3).
bool grow(std::string &text, std::size_t size, std::size_t spare) {
    try {
        // Not text.reserve(): it would copy the old bytes before the new block could
        // be hinted, and faulting gigabytes in 4 KiB pages took 22 s for /dev/zero.
        std::string bigger;
        bigger.reserve(size + spare);
        prefer_huge_pages(bigger.data(), bigger.capacity());
        bigger.assign(text);
        bigger.resize(size);
        text.swap(bigger);
        return true;
    } catch (const std::bad_alloc &) {
        return false;
    }
}

// Reads to the end of the file, or until it is past the limit.
std::size_t read_all(int fd, std::string &text, std::size_t spare, const std::filesystem::path &path,
                     ReadLimit limit) {
    std::size_t size = 0;
    for (;;) {
        if (size == text.size()) {
            if (size > limit.bytes) {
                throw InputError(path.string() + ": holds more than " + limit.description +
                                 " (its size was not known: read up to the limit)");
            }
            if (!grow(text, std::min(std::max(2 * size, kFirstBuffer), limit.bytes + 1), spare)) {
                throw InputError(path.string() + ": memory ran out after reading " + mebibytes(size) +
                                 " of it, short of " + limit.description);
            }
        }
        ssize_t n = ::read(fd, text.data() + size, text.size() - size);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw failure(path, "read");
        if (n == 0) return size;
        size += std::size_t(n);
    }
}

// "-" is standard input, a copy of it, so that reading it leaves it open. A closed one
// (as a job started with no standard input has) is said to be, not "bad file descriptor".
int open_input(const std::filesystem::path &path) {
    if (path != kStandardInput) return ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    const int fd = ::fcntl(STDIN_FILENO, F_DUPFD_CLOEXEC, 0);
    if (fd < 0 && errno == EBADF) {
        throw InputError("-: standard input is closed: give a file, or pipe one in (cylcast render - -o out.png "
                         "< scene.json)");
    }
    return fd;
}

}  // namespace

std::string read_whole_file(const std::filesystem::path &path, ReadLimit limit, std::size_t padding) {
    Descriptor fd(open_input(path));
    if (fd.get() < 0) throw failure(path, "open");
    struct stat info {};
    // /proc reports its regular files as empty: their size, like a pipe's, is known
    // only once they are read.
    const bool size_known = fstat(fd.get(), &info) == 0 && S_ISREG(info.st_mode) && info.st_size > 0;
    if (size_known && std::uint64_t(info.st_size) > limit.bytes) {
        throw InputError(path.string() + ": is " + std::to_string(info.st_size) + " bytes, more than " +
                         limit.description);
    }
    std::string text;
    // One byte more than the size, so that the first read meets the end of the file;
    // a directory opens fine on Linux, and it is the first read that fails (EISDIR).
    if (size_known && !grow(text, std::size_t(info.st_size) + 1, padding)) {
        throw InputError(path.string() + ": is " + std::to_string(info.st_size) +
                         " bytes, more than this process has the memory to hold");
    }
    text.resize(read_all(fd.get(), text, padding, path, limit));
    if (text.empty() && path == kStandardInput) {
        throw InputError("-: standard input is empty: pipe the input in (cylcast render - -o out.png < scene.json)");
    }
    // Within the capacity that grow() left: no byte moves.
    text.append(padding, '\0');
    return text;
}

}  // namespace cylcast
