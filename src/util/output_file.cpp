#include "util/output_file.h"

#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <random>

#include "util/error.h"

namespace cylcast {
namespace {

// Linux's own limit on the links one path resolution follows (MAXSYMLINKS).
constexpr int kMaxLinks = 40;

// The temporaries a signal handler may have to unlink, in static slots because a
// handler may not allocate: one a file being written, on any thread. A slot is taken
// (free -> filling), filled, then published (-> pending); the handler reads only
// published ones. Writes past the slots go unrecorded: their temporaries could be
// left behind by a signal, nothing worse.
constexpr int kSlots = 64;
enum Slot : int { kFree, kFilling, kPending };
char pending_path[kSlots][PATH_MAX];
std::atomic<int> pending_state[kSlots];
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler reads it");

int remember_pending(const std::string &path) {
    // open() refuses a longer path (ENAMETOOLONG), so none was created.
    if (path.size() >= PATH_MAX) return -1;
    for (int slot = 0; slot < kSlots; ++slot) {
        int expected = kFree;
        if (!pending_state[slot].compare_exchange_strong(expected, kFilling)) continue;
        std::memcpy(pending_path[slot], path.c_str(), path.size() + 1);
        pending_state[slot].store(kPending);
        return slot;
    }
    return -1;
}

void forget_pending(int slot) {
    if (slot >= 0) pending_state[slot].store(kFree);
}

// A fresh name beside the target, ".NAME.XXXXXX" with six random letters, created
// with O_EXCL. Not mkstemp: it creates with mode 0600, and fixing the mode after
// would need the umask, which can only be read by changing it, for every thread of
// the process at once. open() applies the umask (and a default ACL) itself.
int create_unique(std::string &path, mode_t mode) {
    static constexpr char kLetters[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
    thread_local std::mt19937_64 random{std::random_device{}()};
    const std::size_t suffix = path.size() - 6;
    for (int attempt = 0; attempt < 100; ++attempt) {
        for (std::size_t i = suffix; i < path.size(); ++i) path[i] = kLetters[random() % (sizeof kLetters - 1)];
        const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, mode);
        if (fd >= 0 || errno != EEXIST) return fd;
    }
    return -1;
}

std::string system_error(const std::string &name, const char *what) {
    return name + ": " + what + ": " + std::strerror(errno);
}

std::filesystem::path follow_links(const std::filesystem::path &given) {
    std::filesystem::path file = given;
    for (int links = 0; links <= kMaxLinks; ++links) {
        std::error_code ec;
        if (!std::filesystem::is_symlink(file, ec)) return file;  // or missing: created, or refused, later
        std::filesystem::path next = std::filesystem::read_symlink(file, ec);
        if (ec) throw InputError(given.string() + ": cannot read the symbolic link " + file.string() + ": " + ec.message());
        file = next.is_absolute() ? next : file.parent_path() / next;
    }
    errno = ELOOP;
    throw InputError(system_error(given.string(), "cannot follow the symbolic links"));
}

// The old file's permission bits, so that replacing a private file keeps it private,
// without its set-id and sticky bits; none for a new file, which gets those a plain
// create gives.
std::optional<mode_t> old_mode(const std::filesystem::path &file) {
    struct stat info {};
    if (::stat(file.c_str(), &info) == 0) return info.st_mode & 0777;
    return std::nullopt;
}

std::filesystem::path folder_of(const std::filesystem::path &file) {
    return file.parent_path().empty() ? "." : file.parent_path();
}

// Only the disk failing is the render's failure; anything else means the folder
// refuses the file, which is the output path's fault.
bool storage_failure(int error) {
    return error == EIO || error == ENOSPC || error == EDQUOT;
}

}  // namespace

OutputTarget::OutputTarget(const std::filesystem::path &path) : given(path), file(follow_links(path)) {
    struct stat info {};
    if (::stat(file.c_str(), &info) != 0 || S_ISREG(info.st_mode)) return;
    throw InputError(name() + (S_ISDIR(info.st_mode) ? ": is a directory, not an image file"
                                                     : ": exists and is not a regular file"));
}

std::string OutputTarget::name() const {
    return file == given ? given.string() : given.string() + " -> " + file.string();
}

TemporaryFile::TemporaryFile(const OutputTarget &target) : target_(target) {
    std::string name = ".";  // appended, not "." + name: GCC 12 warns falsely of overlap (-Wrestrict) there
    name += target.file.filename().string();
    name += ".XXXXXX";
    path_ = (folder_of(target.file) / name).string();
    const std::optional<mode_t> mode = old_mode(target.file);
    fd_ = create_unique(path_, 0666);
    if (fd_ < 0) throw InputError(system_error(target.name(), "cannot create the output file"));
    slot_ = remember_pending(path_);
    // Best effort: a file system without permission bits (vfat) refuses, and the file
    // is no less written for that.
    if (mode) (void)fchmod(fd_, *mode);
}

TemporaryFile::~TemporaryFile() {
    if (fd_ >= 0) ::close(fd_);
    if (replaced_) return;
    ::unlink(path_.c_str());
    forget_pending(slot_);
}

void TemporaryFile::replace_target(const std::atomic<bool> *cancel) {
    if (cancel != nullptr && cancel->load()) throw Cancelled();
    if (std::rename(path_.c_str(), target_.file.c_str()) != 0) {
        std::string message = system_error(target_.name(), "cannot replace the output file");
        if (storage_failure(errno)) throw RenderError(message);
        throw InputError(message);
    }
    replaced_ = true;
    forget_pending(slot_);
    // A folder this process may write but not read cannot be opened to be synced;
    // the file is in place all the same.
    int folder = ::open(folder_of(target_.file).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (folder < 0) return;
    bool synced = ::fsync(folder) == 0 || errno == EINVAL;  // EINVAL: a file system that has no such thing
    std::string message = synced ? "" : system_error(target_.name(), "replaced, but its folder cannot be synced");
    ::close(folder);
    if (!synced) throw RenderError(message);
}

std::string frame_file_path(const std::string &pattern, unsigned frame) {
    int conversions = 0;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] != '%') continue;
        if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        if (j < pattern.size() && pattern[j] == '0') ++j;
        std::size_t digits = 0;
        while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j])) && digits < 2) ++j, ++digits;
        if (j >= pattern.size() || pattern[j] != 'd') conversions = -100;
        ++conversions;
        i = j;
    }
    if (conversions != 1) {
        throw InputError("-o must hold one frame number such as %04d when --frames is given (%% for a percent sign), got " +
                         pattern);
    }
    char path[4096];
    const int n = std::snprintf(path, sizeof path, pattern.c_str(), frame);
    if (n < 0 || std::size_t(n) >= sizeof path) throw InputError("-o is too long, got " + pattern);
    return path;
}

void discard_pending_temporary() noexcept {
    for (int slot = 0; slot < kSlots; ++slot)
        if (pending_state[slot].load() == kPending) ::unlink(pending_path[slot]);
}

namespace {

RenderError write_failure(const std::string &name) {
    return RenderError(name + ": cannot write the output file: " + std::strerror(errno));
}

}  // namespace

void write_all(int fd, const void *data, std::size_t size, const std::string &name) {
    const char *bytes = static_cast<const char *>(data);
    std::size_t done = 0;
    while (done < size) {
        ssize_t n = ::write(fd, bytes + done, size - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) throw write_failure(name);
        done += std::size_t(n);
    }
}

void sync_file(int fd, const std::string &name) {
    if (::fsync(fd) != 0 && errno != EINVAL) throw write_failure(name);  // EINVAL: a file that cannot be synced
}

void close_file(int fd, const std::string &name) {
    if (::close(fd) != 0) throw write_failure(name);
}

void write_file_replacing(const std::filesystem::path &path, std::string_view bytes, const std::atomic<bool> *cancel) {
    const OutputTarget target(path);
    TemporaryFile temp(target);
    write_all(temp.descriptor(), bytes.data(), bytes.size(), target.name());
    sync_file(temp.descriptor(), target.name());
    const int fd = temp.descriptor();
    temp.release_descriptor();
    close_file(fd, target.name());
    temp.replace_target(cancel);
}

}  // namespace cylcast
