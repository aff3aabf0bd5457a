// Where an image file is written: the file its path names once symbolic links are
// followed, a temporary file beside that file, and the rename that puts the one in
// the other's place. A run that fails or is interrupted before the rename leaves no
// partial file, no temporary, and the old file as it was.
#pragma once

#include <atomic>
#include <filesystem>
#include <string>
#include <string_view>

namespace cylcast {

// The path as given, and the file it names. Links are written through, as cp, sed -i
// and editors do: the link stays a link and the file it names is replaced. A relative
// link target is resolved against the link's folder, a chain is followed to its end,
// and a dangling link names the file to create. Throws InputError for a loop of links
// and for a target that exists but is not a regular file (a directory, a FIFO).
struct OutputTarget {
    explicit OutputTarget(const std::filesystem::path &path);
    std::string name() const;  // for messages: "out.png", or "link.png -> real.png"

    std::filesystem::path given;
    std::filesystem::path file;
};

// A fresh file in the target's folder, with the old target's permission bits, or,
// for a new target, those a plain create would give. Removed on destruction unless
// it replaced the target. Throws InputError naming the target when it cannot be made.
class TemporaryFile {
public:
    explicit TemporaryFile(const OutputTarget &target);
    ~TemporaryFile();
    TemporaryFile(const TemporaryFile &) = delete;
    TemporaryFile &operator=(const TemporaryFile &) = delete;

    int descriptor() const { return fd_; }
    void release_descriptor() { fd_ = -1; }  // the writer closes it now

    // One last look at `cancel` (Cancelled if set), then the rename over the target,
    // then the folder synced so that the rename survives a crash. Failures of the disk
    // are RenderErrors, a folder that refuses the rename is an InputError.
    void replace_target(const std::atomic<bool> *cancel);

private:
    OutputTarget target_;
    std::string path_;
    int fd_ = -1;
    int slot_ = -1;  // among the temporaries a signal handler removes
    bool replaced_ = false;
};

// The pieces of a writer, each a RenderError naming `name` when the disk fails: all
// of `data` written, then the data synced to the disk before the rename (or a crash
// could leave an empty file in the old one's place), then the descriptor closed (a
// delayed write error, on NFS or past a quota, may show only there).
void write_all(int fd, const void *data, std::size_t size, const std::string &name);
void sync_file(int fd, const std::string &name);
void close_file(int fd, const std::string &name);

// `bytes` as the whole new content of `path`, in the way above.
void write_file_replacing(const std::filesystem::path &path, std::string_view bytes, const std::atomic<bool> *cancel);

// The file of frame `frame` of a turntable: `pattern` holds one printf-style integer
// conversion, %d or %0Nd (N of one or two digits); %% is a percent sign. Anything
// else is an InputError, so the pattern is safe to hand to snprintf.
std::string frame_file_path(const std::string &pattern, unsigned frame);

// Unlinks the temporary files being written, on any thread. Async-signal-safe: for a
// signal handler that ends the process, which would leave them behind.
void discard_pending_temporary() noexcept;

}  // namespace cylcast
