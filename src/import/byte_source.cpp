#include "import/byte_source.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "util/error.h"

namespace cylcast {
namespace {

class MemorySource final : public ByteSource {
public:
    explicit MemorySource(std::string_view bytes) : bytes_(bytes) {}
    std::uint64_t size() const override { return bytes_.size(); }
    void read(std::uint64_t offset, std::size_t n, char *out) const override {
        std::memcpy(out, bytes_.data() + offset, n);
    }

private:
    std::string_view bytes_;
};

class FileSource final : public ByteSource {
public:
    explicit FileSource(const std::filesystem::path &path) : name_(path.string()) {
        fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd_ < 0) throw InputError(name_ + ": cannot open: " + std::strerror(errno));
        struct stat st {};
        if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
            ::close(fd_);
            throw InputError(name_ + ": is not a regular file (a tractogram is read at offsets)");
        }
        size_ = std::uint64_t(st.st_size);
    }
    ~FileSource() override { ::close(fd_); }
    FileSource(const FileSource &) = delete;
    FileSource &operator=(const FileSource &) = delete;

    std::uint64_t size() const override { return size_; }
    void read(std::uint64_t offset, std::size_t n, char *out) const override {
        while (n > 0) {
            const ssize_t got = ::pread(fd_, out, n, off_t(offset));
            if (got < 0 && errno == EINTR) continue;
            if (got < 0) throw InputError(name_ + ": cannot read: " + std::strerror(errno));
            if (got == 0) throw InputError(name_ + ": changed while it was read: it ends before byte " +
                                           std::to_string(offset));
            out += got;
            offset += std::uint64_t(got);
            n -= std::size_t(got);
        }
    }

private:
    std::string name_;
    int fd_ = -1;
    std::uint64_t size_ = 0;
};

}  // namespace

const char *SequentialReader::take(std::size_t n) {
    constexpr std::size_t kPiece = std::size_t(1) << 20;
    const std::uint64_t end = buffer_at_ + buffer_.size();
    if (at_ < buffer_at_ || at_ + n > end) {
        buffer_.resize(std::size_t(std::min<std::uint64_t>(std::max(n, kPiece), left())));
        bytes_.read(at_, buffer_.size(), buffer_.data());
        buffer_at_ = at_;
    }
    const char *p = buffer_.data() + (at_ - buffer_at_);
    at_ += n;
    return p;
}

std::unique_ptr<ByteSource> memory_source(std::string_view bytes) {
    return std::make_unique<MemorySource>(bytes);
}

std::unique_ptr<ByteSource> file_source(const std::filesystem::path &path) {
    return std::make_unique<FileSource>(path);
}

}  // namespace cylcast
