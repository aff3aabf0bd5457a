// The command line (src/cli), run as a user would: exit codes, messages, output
// files, and `cylcast check` on every scene in scenes/ under lavapipe with the
// validation layer on (CYLCAST_VALIDATE=1 comes from ctest).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <spawn.h>
#include <sys/inotify.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "image/image.h"
#include "image/image_file.h"

extern char **environ;

namespace {

namespace fs = std::filesystem;

struct Outcome {
    int code;
    std::string out;
    std::string err;
};

// Where CMake built cylcast, and the source tree with scenes/.
const std::string kBinary = CYLCAST_BINARY;
const fs::path kSource = CYLCAST_SOURCE_DIR;

std::string slurp(const fs::path &path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Waits until `fd` can be read, or the process `pid` has ended: true if there is
// something to read (what is left to read comes before the end), false if it ended.
bool wait_readable(int fd, pid_t pid) {
    const int ended = int(syscall(SYS_pidfd_open, pid, 0));  // readable once the process ends
    pollfd fds[2] = {{fd, POLLIN, 0}, {ended, POLLIN, 0}};
    while (poll(fds, 2, -1) < 0 && errno == EINTR) {
    }
    if (ended >= 0) ::close(ended);
    return fds[0].revents != 0;
}

// Reads `fd` (a pipe, or a terminal's master side) into `read` until `text` is in it;
// false once the process `pid` has ended, or the other side closed, without it.
bool read_until(int fd, pid_t pid, const std::string &text, std::string &read) {
    while (read.find(text) == std::string::npos) {
        char buffer[4096];
        const ssize_t n = wait_readable(fd, pid) ? ::read(fd, buffer, sizeof buffer) : 0;
        if (n <= 0) return false;  // the end of a pipe; EIO on a terminal no one holds
        read.append(buffer, std::size_t(n));
    }
    return true;
}

// What inotify reports of one folder, in the order it happened; watched from before
// the child starts, so that nothing it does there is missed.
class FolderWatch {
public:
    FolderWatch(const fs::path &folder, std::uint32_t events) : fd_(inotify_init1(IN_CLOEXEC)) {
        EXPECT_GE(inotify_add_watch(fd_, folder.c_str(), events), 0) << folder;
    }
    ~FolderWatch() { ::close(fd_); }
    FolderWatch(const FolderWatch &) = delete;
    FolderWatch &operator=(const FolderWatch &) = delete;

    struct Event {
        std::uint32_t mask;
        std::string name;
    };

    // The next event; none once `pid` has ended with no event left unread (a process
    // has made all its events by the time it ends).
    std::optional<Event> next(pid_t pid) {
        if (queued_.empty() && wait_readable(fd_, pid)) {
            alignas(inotify_event) char buffer[8192];
            const ssize_t n = ::read(fd_, buffer, sizeof buffer);
            for (ssize_t at = 0; at < n;) {
                const auto *e = reinterpret_cast<const inotify_event *>(buffer + at);
                queued_.push_back({e->mask, e->len > 0 ? std::string(e->name) : ""});
                at += ssize_t(sizeof(inotify_event) + e->len);
            }
        }
        if (queued_.empty()) return std::nullopt;
        Event e = queued_.front();
        queued_.pop_front();
        return e;
    }

    // The name of the next of `events` (IN_CREATE, IN_MOVED_TO, ...) to a file whose
    // name starts with `prefix`; "" if `pid` ends first.
    std::string next_named(pid_t pid, const std::string &prefix, std::uint32_t events) {
        while (std::optional<Event> e = next(pid)) {
            if ((e->mask & events) != 0 && e->name.starts_with(prefix)) return e->name;
        }
        return "";
    }

private:
    int fd_;
    std::deque<Event> queued_;
};

class Cli : public ::testing::Test {
protected:
    void SetUp() override {
        // The process id keeps test runs of two build trees on one machine apart.
        dir_ = fs::temp_directory_path() /
               ("cylcast_cli_" + std::to_string(getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    // `env`: variable assignments for this run only, "VK_DRIVER_FILES=/x.json".
    Outcome run(const std::string &args, const std::string &env = "") { return run_shell(env + " " + kBinary + " " + args); }

    // A whole shell command line, its output captured like run()'s.
    Outcome run_shell(const std::string &command_line) {
        std::string command = command_line + " >" + (dir_ / "stdout").string() + " 2>" + (dir_ / "stderr").string() +
                              " </dev/null";
        int status = std::system(command.c_str());
        return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir_ / "stdout"), slurp(dir_ / "stderr")};
    }

    // cylcast started in the background, its output going where run() puts it, or its
    // stderr to `err_fd` (a pipe, a terminal) if one is given.
    pid_t start(const std::vector<std::string> &args, int err_fd = -1) {
        const std::string out = path("stdout"), err = path("stderr");
        posix_spawn_file_actions_t files;
        posix_spawn_file_actions_init(&files);
        posix_spawn_file_actions_addopen(&files, 0, "/dev/null", O_RDONLY, 0);
        posix_spawn_file_actions_addopen(&files, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (err_fd >= 0) posix_spawn_file_actions_adddup2(&files, err_fd, 2);
        else posix_spawn_file_actions_addopen(&files, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        std::vector<std::string> words{kBinary};
        words.insert(words.end(), args.begin(), args.end());
        std::vector<char *> argv;
        for (std::string &w : words) argv.push_back(w.data());
        argv.push_back(nullptr);
        pid_t pid = -1;
        if (posix_spawn(&pid, kBinary.c_str(), &files, nullptr, argv.data(), environ) != 0) pid = -1;
        posix_spawn_file_actions_destroy(&files);
        return pid;
    }

    Outcome finish(pid_t pid) {
        int status = 0;
        waitpid(pid, &status, 0);
        return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir_ / "stdout"), slurp(dir_ / "stderr")};
    }

    // cylcast started with its stderr on a pipe, which `err` reads.
    pid_t start_piped(const std::vector<std::string> &args, int &err) {
        int ends[2] = {-1, -1};
        if (pipe2(ends, O_CLOEXEC) != 0) return -1;
        pid_t pid = start(args, ends[1]);
        ::close(ends[1]);
        err = ends[0];
        return pid;
    }

    // finish() for start_piped: the rest of the pipe is the stderr.
    Outcome finish_piped(pid_t pid, int err, std::string read) {
        read_until(err, pid, std::string(1, '\0'), read);  // a NUL that never comes: all of it
        ::close(err);
        Outcome r = finish(pid);
        r.err = read;
        return r;
    }

    // The names in the test's folder that start with `prefix`: ".out.png." for the
    // temporaries of out.png.
    std::vector<std::string> names_starting(const std::string &prefix) const {
        std::vector<std::string> names;
        for (const fs::directory_entry &e : fs::directory_iterator(dir_)) {
            std::string name = e.path().filename().string();
            if (name.starts_with(prefix)) names.push_back(name);
        }
        return names;
    }

    // The temporary that the image is written into, named `prefix`...: the one created
    // after the probe that `render` makes and removes before it renders (at the start,
    // to refuse an unwritable -o before the work); "" if the process ends first.
    static std::string written_temporary(FolderWatch &watch, pid_t pid, const std::string &prefix) {
        bool probed = false;
        while (std::optional<FolderWatch::Event> e = watch.next(pid)) {
            if (!e->name.starts_with(prefix)) continue;
            if ((e->mask & IN_DELETE) != 0) probed = true;
            if ((e->mask & IN_CREATE) != 0 && probed) return e->name;
        }
        return "";
    }

    // cylcast under gdb, stopped at its first system call `call` whose arguments pass
    // `condition` (gdb's, on the registers below; "" for any), and sent SIGINT there: an
    // interrupt at that very moment, however fast the machine, found by what the
    // process asks of the kernel rather than by any function of its own. On a
    // terminal, the run's output is gdb's, stderr included. The code is the one gdb
    // reports (in octal); LeakSanitizer does not run under ptrace.
    Outcome run_interrupted_at(const std::string &call, const std::string &condition, const std::string &args,
                               bool on_a_terminal = false) {
        std::string commands = "set pagination off\nhandle SIGINT pass nostop noprint\ncatch syscall " + call + "\n";
        if (!condition.empty()) commands += "condition 1 " + condition + "\n";
        write("interrupt.gdb", commands + "run\ndelete\nsignal SIGINT\n");
        const std::string gdb = "gdb -nx -batch -x " + path("interrupt.gdb") + " --args " + kBinary + " " + args;
        Outcome r = run_shell("ASAN_OPTIONS=\"${ASAN_OPTIONS:-}:detect_leaks=0\" " +
                              (on_a_terminal ? "script -qec '" + gdb + "' /dev/null" : gdb));
        const std::string coded = "exited with code ";
        std::size_t at = r.out.find(coded);
        if (at != std::string::npos) r.code = std::stoi(r.out.substr(at + coded.size(), 4), nullptr, 8);
        else r.code = r.out.find("exited normally") != std::string::npos ? 0 : -1;
        return r;
    }

    fs::path write(const std::string &name, const std::string &content) {
        std::ofstream(dir_ / name) << content;
        return dir_ / name;
    }

    std::string path(const std::string &name) const { return (dir_ / name).string(); }

    fs::path dir_;
};

// A system call's first two arguments, as gdb names the registers that hold them.
#if defined(__x86_64__)
const std::string kFirstArgument = "$rdi", kSecondArgument = "$rsi";
#elif defined(__aarch64__)
const std::string kFirstArgument = "$x0", kSecondArgument = "$x1";
#else
#error "name the registers of the first two system call arguments for gdb"
#endif

const char *kSmallScene = R"({"camera": {"eye": [0, 0, 6], "target": [0, 0, 0]},
  "image": {"width": 32, "height": 24},
  "lights": [{"direction": [-1, -1, -1]}],
  "cylinders": [{"base": [0, -1, 0], "top": [0, 1, 0], "radius": 0.8}]})";

TEST_F(Cli, RendersEveryAovOnBothBackends) {
    fs::path scene = write("s.json", kSmallScene);
    for (const char *backend : {"vulkan", "cpu"}) {
        for (const char *file : {"color.png", "color.pfm", "id.png", "depth.pfm", "normal.png", "normal.pfm"}) {
            std::string name = file;
            std::string aov = name.substr(0, name.find('.'));
            std::string out = path(std::string(backend) + "_" + file);
            Outcome r = run("render " + scene.string() + " -o " + out + " --aov " + aov + " --backend " + backend);
            EXPECT_EQ(r.code, 0) << r.err;
            EXPECT_TRUE(fs::exists(out)) << out;
            EXPECT_EQ(r.err.find("validation"), std::string::npos) << r.err;
        }
    }
    // The two backends' files are byte-identical.
    EXPECT_EQ(slurp(path("vulkan_depth.pfm")), slurp(path("cpu_depth.pfm")));
    EXPECT_EQ(slurp(path("vulkan_id.png")), slurp(path("cpu_id.png")));
}

TEST_F(Cli, OverridesChangeTheImageSize) {
    fs::path scene = write("s.json", kSmallScene);
    Outcome r = run("render " + scene.string() + " -o " + path("o.pfm") + " --aov depth --width 10 --height 3 --backend cpu");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(slurp(path("o.pfm")).substr(0, 8), "Pf\n10 3\n");
    Outcome bad = run("render " + scene.string() + " -o " + path("o.png") + " --width 0");
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("--width"), std::string::npos) << bad.err;
}

TEST_F(Cli, BadSceneNamesFileFieldAndValueAndWritesNothing) {
    fs::path scene = write("bad.json", R"({"camera": {"eye": [0, 0, 6], "target": [0, 0, 0]},
      "cylinders": [{"base": [0, 0, 0], "top": [0, 1, 0], "radius": 0.5},
                    {"base": [0, 0, 0], "top": [0, 1, 0], "radius": -1}]})");
    Outcome r = run("render " + scene.string() + " -o " + path("out.png"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("cylinders[1].radius"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("-1"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("out.png")));
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 3);  // bad.json, stdout, stderr
}

TEST_F(Cli, FailedRunKeepsTheOldOutput) {
    write("out.png", "previous contents");
    fs::path scene = write("broken.json", "{\"camera\": ");
    Outcome r = run("render " + scene.string() + " -o " + path("out.png"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("broken.json"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(path("out.png")), "previous contents");
}

TEST_F(Cli, BadArgumentsAndPaths) {
    fs::path scene = write("s.json", kSmallScene);
    EXPECT_EQ(run("").code, 2);
    EXPECT_EQ(run("render").code, 2);
    EXPECT_EQ(run("render " + scene.string()).code, 2);  // no -o
    EXPECT_EQ(run("render " + scene.string() + " -o " + path("x.png") + " --backend metal").code, 2);
    Outcome missing = run("render " + path("none.json") + " -o " + path("x.png"));
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.err.find("none.json"), std::string::npos);
    EXPECT_EQ(run("render " + dir_.string() + " -o " + path("x.png")).code, 2);
    Outcome format = run("render " + scene.string() + " -o " + path("x.jpg"));
    EXPECT_EQ(format.code, 2);
    EXPECT_NE(format.err.find("x.jpg"), std::string::npos);
    EXPECT_EQ(run("render " + scene.string() + " -o " + path("i.pfm") + " --aov id").code, 2);
    Outcome folder = run("render " + scene.string() + " -o " + path("no/such/dir/x.png") + " --backend cpu");
    EXPECT_EQ(folder.code, 2);
    EXPECT_NE(folder.err.find("no/such/dir/x.png"), std::string::npos) << folder.err;
    EXPECT_EQ(run("render " + scene.string() + " -o " + path("x.png") + " --device 42").code, 2);
    EXPECT_EQ(run("--help").code, 0);
    EXPECT_EQ(run("--version").code, 0);
}

// A submission that outlives --timeout is reported and the run ends, never hangs.
TEST_F(Cli, FenceTimeoutIsAFailureWithoutOutput) {
    Outcome r = run("render " + (kSource / "scenes" / "random_1000.json").string() + " -o " + path("t.png") +
                    " --backend vulkan --timeout 0.001");
    EXPECT_EQ(r.code, 3);
    EXPECT_NE(r.err.find("vkWaitForFences: VK_TIMEOUT"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("0.001 s"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("t.png")));
    // What the stuck submission uses stays alive: the validation layer sees no buffer
    // destroyed under it.
    EXPECT_EQ(r.err.find("VUID"), std::string::npos) << r.err;
}

// No driver: auto renders on the CPU after one line of warning; an explicit Vulkan
// backend, check (which needs both) and devices fail with exit 3 and say why.
TEST_F(Cli, NoVulkanDeviceFallsBackOnlyUnderAuto) {
    const std::string no_driver = "VK_DRIVER_FILES=/nonexistent.json";
    fs::path scene = write("s.json", kSmallScene);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("cpu.png") + " --backend cpu").code, 0);
    Outcome fallback = run("render " + scene.string() + " -o " + path("auto.png"), no_driver);
    EXPECT_EQ(fallback.code, 0) << fallback.err;
    EXPECT_EQ(fallback.err,
              "cylcast: warning: no Vulkan device (vkCreateInstance: VK_ERROR_INCOMPATIBLE_DRIVER: no Vulkan driver "
              "found, install mesa-vulkan-drivers; VK_LOADER_DEBUG=error,warn explains); rendering on the CPU\n");
    EXPECT_NE(fallback.out.find("cpu, "), std::string::npos) << fallback.out;
    EXPECT_EQ(slurp(path("auto.png")), slurp(path("cpu.png")));

    Outcome vulkan = run("render " + scene.string() + " -o " + path("vk.png") + " --backend vulkan", no_driver);
    EXPECT_EQ(vulkan.code, 3);
    EXPECT_NE(vulkan.err.find("cylcast: error: vkCreateInstance: VK_ERROR_INCOMPATIBLE_DRIVER"), std::string::npos)
        << vulkan.err;
    EXPECT_FALSE(fs::exists(path("vk.png")));
    Outcome check = run("check " + scene.string(), no_driver);
    EXPECT_EQ(check.code, 3);
    EXPECT_NE(check.err.find("check needs a Vulkan device: vkCreateInstance"), std::string::npos) << check.err;
    Outcome devices = run("devices", no_driver);
    EXPECT_EQ(devices.code, 3);
    EXPECT_NE(devices.err.find("no Vulkan driver found"), std::string::npos) << devices.err;
}

// cylcast does not link libvulkan, so it starts without it. As root, a private mount
// namespace hides the loader from this one run.
TEST_F(Cli, NoVulkanLoaderFallsBackUnderAuto) {
    if (std::system("unshare -m true 2>/dev/null") != 0) GTEST_SKIP() << "needs root for unshare -m";
    fs::path scene = write("s.json", kSmallScene);
    fs::path script = write("hide.sh", "for f in $(ldconfig -p | awk '/libvulkan[.]so[.]1 /{print $NF}'); do\n"
                                       "  mount --bind /dev/null \"$(readlink -f \"$f\")\" || exit 99\n"
                                       "done\n"
                                       "exec \"$@\"\n");
    std::string command = "unshare -m sh " + script.string() + " " + kBinary + " render " + scene.string() + " -o " +
                          path("o.png") + " 2>" + path("err");
    ASSERT_EQ(std::system(command.c_str()), 0) << slurp(path("err"));
    EXPECT_EQ(slurp(path("err")),
              "cylcast: warning: no Vulkan device (the Vulkan loader libvulkan.so.1 cannot be opened "
              "(Debian package libvulkan1)); rendering on the CPU\n");
    EXPECT_TRUE(fs::exists(path("o.png")));
}

// Scenes that cannot be read, each refused with exit 2 and a message naming it. Tests
// run as root, who reads through any mode bits: a directory, a dangling symlink and
// /proc/self/mem (address 0 is never mapped: EIO) fail to read for root too.
TEST_F(Cli, UnreadableScenesAreBadInput) {
    fs::create_symlink(path("gone.json"), path("dangling.json"));
    const std::pair<std::string, std::string> cases[] = {
        {dir_.string(), dir_.string() + ": cannot read: Is a directory"},
        {path("dangling.json"), path("dangling.json") + ": cannot open: No such file or directory"},
        {"/proc/self/mem", "/proc/self/mem: cannot read: Input/output error"},
        {path("none.json"), path("none.json") + ": cannot open: No such file or directory"},
    };
    for (const auto &[scene, message] : cases) {
        Outcome r = run("render " + scene + " -o " + path("o.png"));
        EXPECT_EQ(r.code, 2) << scene;
        EXPECT_EQ(r.err, "cylcast: " + message + "\n");
        EXPECT_FALSE(fs::exists(path("o.png")));
    }
}

// Output paths that cannot be written are refused before the render, not after it:
// nothing is rendered (no summary line) and nothing is left behind. As root, /proc
// and /sys, and a folder that is a regular file, still refuse to create files.
TEST_F(Cli, UnwritableOutputsAreRefusedBeforeTheRender) {
    fs::path scene = write("s.json", kSmallScene);
    write("plain", "a file, not a folder");
    const std::pair<std::string, std::string> cases[] = {
        {path("no/such/dir/x.png"), "cannot create the output file: No such file or directory"},
        {path("plain/x.png"), "cannot create the output file: Not a directory"},
        {"/sys/x.png", "cannot create the output file: Permission denied"},
        {"/proc/x.png", "cannot create the output file: No such file or directory"},
        {path("x.jpg"), "unknown image format '.jpg'; the known ones are .png (8-bit) and .pfm (32-bit float)"},
        {path("x"), "no extension to tell the image format; the known ones are .png (8-bit) and .pfm (32-bit float)"},
    };
    for (const auto &[output, message] : cases) {
        Outcome r = run("render " + scene.string() + " -o " + output);
        EXPECT_EQ(r.code, 2) << output;
        EXPECT_EQ(r.err, "cylcast: " + output + ": " + message + "\n");
        EXPECT_EQ(r.out, "");
    }
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 4);  // s.json, plain, stdout, stderr
}

// The old file is replaced by a rename: a hard link to it still holds the old bytes,
// and no temporary file is left in the folder.
TEST_F(Cli, SuccessReplacesTheOldOutputAtomically) {
    fs::path scene = write("s.json", kSmallScene);
    write("out.png", "previous contents");
    fs::create_hard_link(path("out.png"), path("link.png"));
    Outcome r = run("render " + scene.string() + " -o " + path("out.png") + " --backend cpu");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(slurp(path("out.png")).substr(1, 3), "PNG");
    EXPECT_EQ(slurp(path("link.png")), "previous contents");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 5);
}

// A full disk while the image is written is a failed render (exit 3), not bad input,
// and leaves the old file and no temporary. As root, a private mount namespace holds
// a 64 KiB tmpfs for this one run; the image is 256 KiB.
TEST_F(Cli, FullDiskIsAFailedWriteThatKeepsTheOldOutput) {
    if (std::system("unshare -m true 2>/dev/null") != 0) GTEST_SKIP() << "needs root for unshare -m";
    fs::path scene = write("s.json", kSmallScene);
    fs::create_directory(path("small"));
    const std::string out = path("small/out.pfm");
    Outcome r = run_shell("unshare -m sh -c 'mount -t tmpfs -o size=64k none " + path("small") + " && echo old >" +
                          out + " && " + kBinary + " render " + scene.string() + " -o " + out +
                          " --aov depth --width 256 --height 256 --backend cpu; code=$?; cat " + out + "; ls -A " +
                          path("small") + "; exit $code'");
    EXPECT_EQ(r.code, 3) << r.err;
    EXPECT_EQ(r.err, "cylcast: error: " + out + ": cannot write the output file: No space left on device\n");
    EXPECT_EQ(r.out, "old\nout.pfm\n");
}

// Failures at each step leave the old output as it was: a render failure (a
// timeout), a limit hit, a bad scene.
TEST_F(Cli, EveryFailureKeepsTheOldOutput) {
    fs::path scene = write("s.json", kSmallScene);
    fs::path bad = write("bad.json", R"({"cylinders": [{"radius": 0}]})");
    const std::string old = "previous contents";
    const std::pair<std::string, int> cases[] = {
        {(kSource / "scenes" / "random_1000.json").string() + " --backend vulkan --timeout 0.001", 3},
        {scene.string() + " --width 16384 --height 16384 --spp 65", 2},
        {bad.string(), 2},
    };
    for (const auto &[args, code] : cases) {
        write("out.png", old);
        Outcome r = run("render " + args + " -o " + path("out.png"));
        EXPECT_EQ(r.code, code) << args << "\n" << r.err;
        EXPECT_EQ(slurp(path("out.png")), old) << args;
        EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 5) << args;
    }
}

// The limits of render/resource_limits.h are applied to the flags too.
TEST_F(Cli, TooManySamplesAreRefusedUpFront) {
    fs::path scene = write("s.json", kSmallScene);
    Outcome r = run("render " + scene.string() + " -o " + path("o.png") + " --width 16384 --height 16384 --spp 100");
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(r.err, "cylcast: " + scene.string() +
                         ": 16384x16384 at 100 spp is 26843545600 samples, more than the limit of 17179869184; "
                         "at most --spp 64 fits this image\n");
}

// The same scene gives the same bytes on every run, for any --threads and
// --band-rows, on either backend, and the two backends agree on lavapipe.
TEST_F(Cli, OutputIsTheSameBytesWhateverTheThreadsBandsAndBackend) {
    const std::string scene = (kSource / "scenes" / "demo.json").string() + " --width 96 --height 72";
    const std::string reference = path("reference.pfm");
    ASSERT_EQ(run("render " + scene + " -o " + reference + " --backend cpu --threads 1").code, 0);
    const std::string expected = slurp(reference);
    ASSERT_GT(expected.size(), 96u * 72 * 12);
    std::vector<std::string> variants;
    for (const char *rows : {"1", "7", "72"}) {
        for (const char *threads : {"1", "2", "3"}) variants.push_back(std::string("--backend cpu --threads ") + threads + " --band-rows " + rows);
        variants.push_back(std::string("--backend vulkan --band-rows ") + rows);
    }
    variants.push_back("--backend vulkan");  // default bands, twice
    variants.push_back("--backend vulkan");
    for (const std::string &options : variants) {
        Outcome r = run("render " + scene + " -o " + path("o.pfm") + " " + options);
        ASSERT_EQ(r.code, 0) << options << "\n" << r.err;
        EXPECT_TRUE(slurp(path("o.pfm")) == expected) << options;
    }
}

TEST_F(Cli, DiffExitCodesAndHeatMap) {
    fs::path scene = write("s.json", kSmallScene);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("a.png") + " --backend cpu").code, 0);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("b.png") + " --backend cpu --width 31").code, 0);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("c.png") + " --backend cpu --spp 4").code, 0);
    // The same scene on the other backend: another file, the same pixels.
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("v.png") + " --backend vulkan --band-rows 5").code, 0);
    Outcome same = run("diff " + path("a.png") + " " + path("v.png"));
    EXPECT_EQ(same.code, 0);
    EXPECT_NE(same.out.find("768 identical"), std::string::npos) << same.out;
    Outcome differ = run("diff " + path("a.png") + " " + path("c.png") + " -o " + path("heat.png"));
    EXPECT_EQ(differ.code, 1);
    EXPECT_TRUE(fs::exists(path("heat.png")));
    EXPECT_EQ(run("diff " + path("a.png") + " " + path("c.png") + " --tolerance 255").code, 0);
    EXPECT_EQ(run("diff " + path("a.png") + " " + path("b.png")).code, 2);  // sizes differ
    EXPECT_EQ(run("diff " + path("a.png") + " " + path("none.png")).code, 2);
}

TEST_F(Cli, DiffOfIdImagesCountsSilhouettes) {
    fs::path scene = write("s.json", kSmallScene);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("a.png") + " --aov id --backend cpu").code, 0);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("v.png") + " --aov id --backend vulkan").code, 0);
    Outcome r = run("diff --id " + path("a.png") + " " + path("v.png"));
    EXPECT_EQ(r.code, 0);
    EXPECT_EQ(r.out, "compared 768 pixels: 768 identical, 0 with another id (0 on silhouettes, 0 off them)\nagree\n");
    // The cylinder moved to the right: some of its silhouette's pixels change.
    fs::path moved_scene = write("moved.json", R"({"camera": {"eye": [0, 0, 6], "target": [0, 0, 0]},
      "image": {"width": 32, "height": 24}, "lights": [{"direction": [-1, -1, -1]}],
      "cylinders": [{"base": [0.3, -1, 0], "top": [0.3, 1, 0], "radius": 0.8}]})");
    ASSERT_EQ(run("render " + moved_scene.string() + " -o " + path("w.png") + " --aov id --backend cpu").code, 0);
    Outcome moved = run("diff --id " + path("a.png") + " " + path("w.png"));
    EXPECT_EQ(moved.code, 1) << moved.out << moved.err;
}

TEST_F(Cli, DevicesMarksTheDefault) {
    Outcome r = run("devices");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("* 0: llvmpipe"), std::string::npos) << r.out;
}

// The promise of the cross-check: on lavapipe, every scene in scenes/ renders to the
// same bits on both backends, and the validation layer says nothing.
TEST_F(Cli, CheckAgreesOnEveryShippedScene) {
    int scenes = 0;
    for (const fs::directory_entry &entry : fs::directory_iterator(kSource / "scenes")) {
        if (entry.path().extension() != ".json") continue;
        ++scenes;
        Outcome r = run("check " + entry.path().string() + " --tolerance exact");
        EXPECT_EQ(r.code, 0) << entry.path() << "\n" << r.out << r.err;
        EXPECT_NE(r.out.find("agree"), std::string::npos) << r.out;
        EXPECT_EQ(r.err.find("validation"), std::string::npos) << r.err;
    }
    EXPECT_GE(scenes, 10);
}

// Big images are rendered and compared a band of rows at a time; the bands must
// join seamlessly, silhouettes across a band's edge included.
TEST_F(Cli, BandsGiveTheSameResult) {
    fs::path scene = kSource / "scenes" / "abutting_crossing.json";
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("whole.png")).code, 0);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("bands.png") + " --band-rows 7").code, 0);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("bands_cpu.png") + " --band-rows 1 --backend cpu").code, 0);
    EXPECT_EQ(slurp(path("whole.png")), slurp(path("bands.png")));
    EXPECT_EQ(slurp(path("whole.png")), slurp(path("bands_cpu.png")));
    Outcome whole = run("check " + scene.string());
    Outcome banded = run("check " + scene.string() + " --band-rows 3");
    EXPECT_EQ(banded.code, 0) << banded.out << banded.err;
    auto table = [](const std::string &out) { return out.substr(out.find("aov")); };
    EXPECT_EQ(table(whole.out), table(banded.out));
    EXPECT_NE(banded.out.find("tolerance exact"), std::string::npos) << banded.out;  // auto, on lavapipe
}

TEST_F(Cli, CheckOfABadSceneIsExitTwo) {
    fs::path scene = write("bad.json", R"({"camera": {"eye": [0, 0, 6], "target": [0, 0, 6]}, "cylinders": []})");
    Outcome r = run("check " + scene.string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("bad.json"), std::string::npos);
}

// A scene that keeps cylcast busy for minutes: identical cylinders defeat the BVH,
// so every pixel that meets them walks all of them, in rows short enough that
// progress, and so the estimate, comes within a second or two of the render's start,
// even under the sanitizers. The estimate comes after the sampled profile of the
// frame's work (render/work_profile.h), a 256th of the render, so a test waits for it
// in proportion to the cylinders: under ASan the estimate test took 345 s with 40000.
// 10000 keep one thread busy for 8 min here; 20000, for a render on every core of a
// machine, 16 min on one thread and 13 min on lavapipe's two.
std::string endless_scene(int cylinder_count) {
    std::string cylinders;
    for (int i = 0; i < cylinder_count; ++i) {
        cylinders += std::string(i ? "," : "") + R"({"base": [-1, -1, 0], "top": [1, 1, 0], "radius": 1.5})";
    }
    return R"({"camera": {"eye": [0, 0, 10], "target": [0, 0, 0], "fov": 20}, "image": {"width": 320, "height": 3840},
      "lights": [{"direction": [0.3, -1, -0.5]}], "cylinders": [)" + cylinders + "]}";
}

// Ctrl-C (SIGINT) stops a render on either backend, under way (it has told its
// estimate), with exit 130, and leaves the file that was there untouched. A render
// that did not stop would run for minutes, past ctest's TIMEOUT.
TEST_F(Cli, InterruptStopsCleanlyAndWritesNothing) {
    fs::path scene = write("endless.json", endless_scene(20000));
    for (const char *backend : {"vulkan", "cpu"}) {
        write("out.png", "the previous image");
        int err = -1;
        pid_t pid = start_piped({"render", scene.string(), "-o", path("out.png"), "--backend", backend}, err);
        ASSERT_GT(pid, 0);
        std::string said;
        EXPECT_TRUE(read_until(err, pid, "cylcast: this render will take about ", said)) << backend << "\n" << said;
        kill(pid, SIGINT);
        Outcome r = finish_piped(pid, err, said);
        EXPECT_EQ(r.code, 130) << backend << "\n" << r.err;
        EXPECT_NE(r.err.find("cylcast: interrupted; no file written\n"), std::string::npos) << r.err;
        EXPECT_EQ(slurp(path("out.png")), "the previous image") << backend;
    }
}

// Ctrl-C while a large image is encoded: the encoding (0.7-1.3 s here, after 2-4 s of
// render) is given up at once, the old file stays as it was, and no temporary is
// left. The temporary appears as the write begins: the signal is sent then, while the
// encoder has the whole image ahead of it.
TEST_F(Cli, InterruptWhileTheImageIsEncodedWritesNothing) {
    fs::path scene = write("s.json", R"({"camera": {"eye": [0, 0, 6], "target": [0, 0, 0]}, "lights": [],
      "cylinders": [{"base": [0, -1, 0], "top": [0, 1, 0], "radius": 0.8}]})");
    write("out.png", "the previous image");
    // --quiet: under the sanitizers the render may last long enough to print its estimate.
    // There a quarter of the pixels still takes seconds to encode, and renders 4x sooner.
#ifdef __SANITIZE_ADDRESS__
    const std::string side = "4096";
#else
    const std::string side = "8192";
#endif
    FolderWatch watch(dir_, IN_CREATE | IN_DELETE);
    pid_t pid = start({"render", scene.string(), "-o", path("out.png"), "--backend", "cpu", "--width", side,
                       "--height", side, "--aov", "normal", "--quiet"});
    ASSERT_GT(pid, 0);
    const std::string temporary = written_temporary(watch, pid, ".out.png.");
    // Held open, the temporary shows what was written into it after cylcast unlinks it.
    const int held = temporary.empty() ? -1 : ::open(path(temporary).c_str(), O_RDONLY | O_CLOEXEC);
    kill(pid, SIGINT);
    Outcome r = finish(pid);
    EXPECT_NE(temporary, "") << "the render ended before a temporary file was seen";
    EXPECT_GE(held, 0) << temporary;
    EXPECT_EQ(r.code, 130) << r.err;
    EXPECT_EQ(r.err, "cylcast: interrupted; no file written\n");
    EXPECT_EQ(slurp(path("out.png")).substr(0, 32), "the previous image");  // a PNG in its place, cut short
    EXPECT_EQ(names_starting(".out.png."), std::vector<std::string>{});
    struct stat written {};
    ASSERT_EQ(fstat(held, &written), 0);
    ::close(held);
#ifndef __SANITIZE_ADDRESS__
    // The encoder writes the file in one piece once it is done: an empty temporary
    // means the process ended first, without waiting for it. (Under ASan the exit
    // itself takes seconds, LeakSanitizer scanning the gigabyte the abandoned encoder
    // holds, and the encoder may finish meanwhile.)
    EXPECT_EQ(written.st_size, 0);
#endif
}

// Interrupts at the last moments, where no renderer looks at the flag any more: on
// the writer thread, as the encoded PNG is synced to the disk (its first fsync), and
// in `check`, once the last band is compared, as the progress bar is erased from the
// terminal (the write to stderr of "\r" and spaces). Each is exit 130 and writes
// nothing.
TEST_F(Cli, InterruptAfterTheLastBandIsHonoured) {
    if (std::system("gdb --version >/dev/null 2>&1") != 0) GTEST_SKIP() << "needs gdb (scripts/setup-debian.sh)";
    fs::path scene = write("s.json", kSmallScene);
    write("out.png", "the previous image");
    Outcome encoding = run_interrupted_at("fsync", "", "render " + scene.string() + " -o " + path("out.png") +
                                                           " --backend cpu");
    EXPECT_EQ(encoding.code, 130) << encoding.out << encoding.err;
    EXPECT_NE(encoding.err.find("cylcast: interrupted; no file written"), std::string::npos) << encoding.err;
    EXPECT_EQ(slurp(path("out.png")), "the previous image");
    EXPECT_EQ(names_starting(".out.png."), std::vector<std::string>{});

    const std::string erasing = kFirstArgument + " == 2 && *(unsigned char *)" + kSecondArgument +
                                " == 13 && *(unsigned char *)(" + kSecondArgument + " + 1) == 32";
    Outcome comparing = run_interrupted_at("write", erasing, "check " + scene.string(), true);
    EXPECT_EQ(comparing.code, 130) << comparing.out;
    EXPECT_NE(comparing.out.find("cylcast: interrupted; no file written"), std::string::npos) << comparing.out;
    EXPECT_EQ(comparing.out.find("agree"), std::string::npos) << comparing.out;
}

// A scene or an image that never ends, or a scene file past the limit, is refused
// at once with exit 2 and the limit named, even with little memory: /dev/zero as a
// scene and as an image, and a sparse 5 GiB scene file; a 3 GiB one, within the
// limit but not the memory, is refused as well.
TEST_F(Cli, EndlessOrHugeInputsAreRefusedAtTheirLimit) {
#ifdef __SANITIZE_ADDRESS__
    GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space: it cannot start under ulimit -v";
#endif
    fs::create_symlink("/dev/zero", path("zero.pfm"));
    std::ofstream(path("huge.json")).close();
    fs::resize_file(path("huge.json"), std::uintmax_t(5) << 30);
    std::ofstream(path("large.json")).close();
    fs::resize_file(path("large.json"), std::uintmax_t(3) << 30);
    const std::string cases[][3] = {
        {"render /dev/zero -o " + path("o.png"), "cylcast: /dev/zero: ", "the 4 GiB a scene may be"},
        {"render " + path("huge.json") + " -o " + path("o.png"),
         "cylcast: " + path("huge.json") + ": is 5368709120 bytes, more than ", "the 4 GiB a scene may be\n"},
        {"render " + path("large.json") + " -o " + path("o.png"),
         "cylcast: " + path("large.json") + ": is 3221225472 bytes, ", "more than this process has the memory to hold\n"},
        {"diff " + path("zero.pfm") + " " + path("zero.pfm"), "cylcast: " + path("zero.pfm") + ": ",
         "the 4 GiB an image file may be (a 16384x16384 RGB PFM, the largest cylcast writes, is 3.2 GB)\n"},
    };
    for (const auto &[args, start, limit] : cases) {
        Outcome r = run_shell("ulimit -v 1500000; " + kBinary + " " + args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
        EXPECT_TRUE(r.err.starts_with(start)) << r.err;
        EXPECT_NE(r.err.find(limit), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(path("o.png")));
    }
}

// -o through a symbolic link replaces the file the link names, with that file's
// permission bits, and the link stays a link. (Chains and dangling links:
// tests/image_test.cpp.)
TEST_F(Cli, RenderWritesThroughASymbolicLink) {
    fs::path scene = write("s.json", kSmallScene);
    write("real.png", "previous contents");
    fs::permissions(path("real.png"), fs::perms::owner_read | fs::perms::owner_write);
    fs::create_symlink("real.png", path("link.png"));
    Outcome r = run("render " + scene.string() + " -o " + path("link.png") + " --backend cpu");
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_TRUE(fs::is_symlink(path("link.png")));
    EXPECT_EQ(fs::read_symlink(path("link.png")), "real.png");
    EXPECT_EQ(slurp(path("real.png")).substr(1, 3), "PNG");
    struct stat info {};
    ASSERT_EQ(stat(path("real.png").c_str(), &info), 0);
    EXPECT_EQ(info.st_mode & 07777, 0600u);
    EXPECT_EQ(names_starting(".real.png."), std::vector<std::string>{});
    EXPECT_EQ(names_starting(".link.png."), std::vector<std::string>{});
}

// On a terminal the render shows a progress bar on stderr; with --quiet, or when
// stderr is a file, nothing.
TEST_F(Cli, ProgressBarOnlyOnATerminal) {
    fs::path scene = kSource / "scenes" / "demo.json";
    std::string render = kBinary + " render " + scene.string() + " --width 200 --height 150 -o " + path("p.png");
    Outcome tty = run_shell("script -qec '" + render + "' /dev/null");
    EXPECT_EQ(tty.code, 0) << tty.out;
    EXPECT_NE(tty.out.find("rendering ["), std::string::npos) << tty.out;
    Outcome quiet = run_shell("script -qec '" + render + " --quiet' /dev/null");
    EXPECT_EQ(quiet.out.find("rendering ["), std::string::npos) << quiet.out;
    Outcome file = run("render " + scene.string() + " --width 200 --height 150 -o " + path("p.png"));
    EXPECT_EQ(file.err, "");
    // A longer render shows the time left once half a second has gone by; it is
    // stopped once the bar says so.
    fs::path endless = write("endless.json", endless_scene(10000));
    const int master = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
    ASSERT_GE(master, 0);
    ASSERT_EQ(grantpt(master), 0);
    ASSERT_EQ(unlockpt(master), 0);
    const int terminal = ::open(ptsname(master), O_RDWR | O_NOCTTY | O_CLOEXEC);
    ASSERT_GE(terminal, 0);
    pid_t pid = start({"render", endless.string(), "--backend", "cpu", "-o", path("e.png")}, terminal);
    ::close(terminal);
    ASSERT_GT(pid, 0);
    std::string shown;
    EXPECT_TRUE(read_until(master, pid, " left ", shown)) << shown;
    kill(pid, SIGINT);
    Outcome slow = finish_piped(pid, master, shown);
    EXPECT_EQ(slow.code, 130) << slow.err;
    EXPECT_NE(slow.err.find("rendering ["), std::string::npos) << slow.err;
}

TEST_F(Cli, StatsSplitTheTime) {
    Outcome r = run("render " + write("small.json", kSmallScene).string() + " -o " + path("s.png") + " --stats");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("stats: load "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(" build "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(" MB"), std::string::npos) << r.err;
}

// ---- imports, framing, views, turntables -----------------------------------------

// Every input the source tree ships, imported ones at a small size: `check` finds the
// backends in exact agreement, from the framed view and from another, orthographic one.
TEST_F(Cli, CheckAgreesOnEveryImportedScene) {
    std::vector<fs::path> inputs{kSource / "tests" / "data" / "ethanol.cif", "/usr/share/pymol/data/demo/1tii.pdb"};
    for (const fs::directory_entry &entry : fs::directory_iterator(kSource / "scenes")) {
        const std::string extension = entry.path().extension().string();
        if (extension != ".json" && extension != ".md") inputs.push_back(entry.path());
    }
    EXPECT_GE(inputs.size(), 5u);
    std::vector<std::string> checked;
    for (const fs::path &input : inputs) checked.push_back(input.string());
    // The other molecule styles, and a C-alpha trace: balls, capsules, flat sticks.
    const std::string ethanol = (kSource / "tests" / "data" / "ethanol.cif").string();
    checked.push_back(ethanol + " --style ball-and-stick");
    checked.push_back(ethanol + " --style sticks");
    write("trace.pdb", "ATOM      1  CA  ALA A   1       0.000   0.000   0.000  1.00  0.00           C\n"
                       "ATOM      2  CA  ALA A   2       3.800   0.000   0.000  1.00  0.00           C\n"
                       "ATOM      3  CA  ALA A   3       3.800   3.800   0.000  1.00  0.00           C\nEND\n");
    checked.push_back(path("trace.pdb"));
    for (const std::string &input : checked) {
        for (const char *view : {"", " --view 35,20 --orthographic"}) {
            Outcome r = run("check " + input + " --width 96 --height 72 --spp 2 --tolerance exact" + view);
            EXPECT_EQ(r.code, 0) << input << view << "\n" << r.out << r.err;
            EXPECT_NE(r.out.find("agree"), std::string::npos) << r.out;
        }
    }
}

// A tractogram renders, its options reach the reader, and a broken one or a bad option
// writes nothing and says what is wrong.
TEST_F(Cli, TractogramsRenderAndBrokenOnesWriteNothing) {
    const std::string tck = (kSource / "scenes" / "bundles.tck").string();
    Outcome r = run("render " + tck + " --width 64 --height 48 --spp 1 --every 3 --max-streamlines 100 "
                    "--streamline-radius 0.8 --color 0.2,0.4,0.6 --backend cpu -o " + path("t.png"));
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find(", 1300 cylinders,"), std::string::npos) << r.out;  // 100 of 13: points 0, 3, ..., 39
    write("broken.tck", "mrtrix tracks\ndatatype: Float32LE\nfile: . 999\nEND\n");
    Outcome broken = run("render " + path("broken.tck") + " -o " + path("b.png"));
    EXPECT_EQ(broken.code, 2);
    EXPECT_EQ(broken.err, "cylcast: " + path("broken.tck") + ": file: the points' offset 999 lies beyond the file's 50 bytes\n");
    EXPECT_FALSE(fs::exists(path("b.png")));
    Outcome every = run("render " + tck + " --every 0 -o " + path("e.png"));
    EXPECT_EQ(every.code, 2);
    EXPECT_NE(every.err.find("--every"), std::string::npos) << every.err;
    EXPECT_FALSE(fs::exists(path("e.png")));
}

// convert writes the scene an input renders as: rendering that file gives the very
// bytes of rendering the input, framed, viewed and projected alike.
TEST_F(Cli, ConvertThenRenderIsTheSameImage) {
    write("unframed.json", R"({"image": {"width": 40, "height": 30}, "lights": [{"direction": [-1, -2, -1]}],
      "cylinders": [{"base": [0, -1, 0], "top": [0.5, 1, 0.2], "radius": 0.3},
                    {"base": [2, 0, 1], "top": [2, 0, -1], "radius": 0.7, "caps": false}]})");
    const std::string inputs[] = {path("unframed.json"), (kSource / "scenes" / "neuron.swc").string(),
                                  (kSource / "scenes" / "pipes.csv").string(),
                                  (kSource / "scenes" / "ethanol.pdb").string(),
                                  (kSource / "tests" / "data" / "ethanol.cif").string()};
    for (const std::string &input : inputs) {
        for (const char *flags : {" --width 64 --height 48", " --width 48 --height 64 --view -60,40 --orthographic"}) {
            Outcome c = run("convert " + input + " -o " + path("c.json") + flags);
            ASSERT_EQ(c.code, 0) << input << flags << "\n" << c.err;
            Outcome direct = run("render " + input + " -o " + path("direct.png") + flags);
            Outcome via = run("render " + path("c.json") + " -o " + path("via.png"));
            ASSERT_EQ(direct.code, 0) << direct.err;
            ASSERT_EQ(via.code, 0) << via.err;
            EXPECT_EQ(slurp(path("direct.png")), slurp(path("via.png"))) << input << flags;
        }
    }
}

// A scene's tubes are written as their pieces, which render every AOV and outline as
// the tubes do; the object AOV gives the whole helix one value.
TEST_F(Cli, TubesConvertToPiecesThatRenderTheSameBytes) {
    const std::string tubes = (kSource / "scenes" / "tubes.json").string() + " --width 96 --height 72";
    Outcome c = run("convert " + tubes + " -o " + path("pieces.json"));
    ASSERT_EQ(c.code, 0) << c.err;
    EXPECT_EQ(slurp(path("pieces.json")).find("\"tubes\""), std::string::npos);
    for (const char *flags : {"", " --aov object", " --aov id", " --outline 1.5"}) {
        Outcome direct = run("render " + tubes + " -o " + path("direct.png") + flags);
        Outcome via = run("render " + path("pieces.json") + " -o " + path("via.png") + flags);
        ASSERT_EQ(direct.code, 0) << direct.err;
        ASSERT_EQ(via.code, 0) << via.err;
        EXPECT_EQ(slurp(path("direct.png")), slurp(path("via.png"))) << flags;
    }
    EXPECT_NE(slurp(path("direct.png")), "");
}

TEST_F(Cli, SceneDefaultsReplaceTheImportSettings) {
    const std::string swc = (kSource / "scenes" / "neuron.swc").string();
    write("defaults.json", R"({"image": {"width": 50, "height": 20, "spp": 1}, "background": [0, 0, 0]})");
    Outcome r = run("render " + swc + " -o " + path("n.pfm") + " --scene-defaults " + path("defaults.json"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("50x20"), std::string::npos) << r.out;
    ASSERT_EQ(run("render " + swc + " -o " + path("white.pfm") + " --width 50 --height 20").code, 0);
    // A corner: the defaults' black background, where an import's own is white.
    const auto corner = [](const std::string &pfm) {
        float rgb[3]{};
        std::memcpy(rgb, pfm.data() + pfm.size() - sizeof rgb, sizeof rgb);  // the top right pixel
        return rgb[0] + rgb[1] + rgb[2];
    };
    EXPECT_EQ(corner(slurp(path("n.pfm"))), 0.0f);
    EXPECT_EQ(corner(slurp(path("white.pfm"))), 3.0f);
    write("geometry.json", R"({"cylinders": []})");
    Outcome bad = run("render " + swc + " -o " + path("x.png") + " --scene-defaults " + path("geometry.json"));
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("geometry.json: cylinders must not be in a defaults file"), std::string::npos) << bad.err;
    Outcome json = run("render " + path("geometry.json") + " -o " + path("x.png") + " --scene-defaults " +
                       path("defaults.json"));
    EXPECT_EQ(json.code, 2);
    EXPECT_NE(json.err.find("--scene-defaults is for imported files"), std::string::npos) << json.err;
    EXPECT_FALSE(fs::exists(path("x.png")));
}

// --style picks the molecule's model; a file of atoms without bonds is drawn and says so.
TEST_F(Cli, MoleculeStylesAndAtomsWithoutBonds) {
    const std::string ethanol = (kSource / "scenes" / "ethanol.pdb").string();
    const auto cylinders_in = [&](const std::string &json) {
        const std::string text = slurp(json);
        std::size_t n = 0;
        for (std::size_t at = text.find("\"base\""); at != std::string::npos; at = text.find("\"base\"", at + 1)) ++n;
        return n;
    };
    for (const auto &[style, count] : {std::pair{"licorice", 16u}, {"sticks", 16u}, {"ball-and-stick", 25u}}) {
        Outcome r = run("convert " + ethanol + " --style " + style + " -o " + path("e.json"));
        ASSERT_EQ(r.code, 0) << style << r.err;
        EXPECT_EQ(r.err, "") << style;
        EXPECT_EQ(cylinders_in(path("e.json")), count) << style;
    }
    Outcome bad = run("convert " + ethanol + " --style spacefill -o " + path("e.json"));
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("--style"), std::string::npos) << bad.err;
    write("ions.pdb", "HETATM    1 NA    NA A   1       0.000   0.000   0.000  1.00  0.00          NA\n"
                      "HETATM    2 NA    NA A   2       5.000   0.000   0.000  1.00  0.00          NA\n"
                      "HETATM    3 CL   CL  A   3      10.000   0.000   0.000  1.00  0.00          CL\nEND\n");
    Outcome ions = run("convert " + path("ions.pdb") + " -o " + path("ions.json"));
    ASSERT_EQ(ions.code, 0) << ions.err;
    EXPECT_EQ(ions.err, "cylcast: warning: " + path("ions.pdb") + ": 3 atoms and no bonds: drawn as spheres\n");
    EXPECT_EQ(cylinders_in(path("ions.json")), 3u);
}

// A crystal (coreCIF) is drawn ball-and-stick unless --style says otherwise; --cells
// repeats its cell, and is checked.
TEST_F(Cli, CrystalsAndTheirCells) {
    const std::string cif = (kSource / "tests" / "data" / "monoclinic.cif").string();
    const auto cylinders_of = [&](const std::string &flags) {
        const Outcome r = run("convert " + cif + " " + flags + " -o " + path("c.json"));
        EXPECT_EQ(r.code, 0) << flags << r.err;
        EXPECT_EQ(r.err, "") << flags;
        const std::string text = slurp(path("c.json"));
        std::size_t n = 0;
        for (std::size_t at = text.find("\"base\""); at != std::string::npos; at = text.find("\"base\"", at + 1)) ++n;
        return n;
    };
    const std::size_t balls = cylinders_of(""), sticks = cylinders_of("--style sticks");
    EXPECT_EQ(balls, sticks + 16);  // a ball at each of the 16 atoms drawn (tests/data/monoclinic.cif)
    EXPECT_EQ(cylinders_of("--style ball-and-stick"), balls);
    EXPECT_GT(cylinders_of("--cells 2,2,2"), 4 * balls);
    const Outcome zero = run("convert " + cif + " --cells 0,1,1 -o " + path("x.json"));
    EXPECT_EQ(zero.code, 2);
    EXPECT_EQ(zero.err, "cylcast: --cells must be A,B,C, three whole numbers from 1 to 100, got 0,1,1\n");
    const Outcome two = run("convert " + cif + " --cells 1,1 -o " + path("x.json"));
    EXPECT_EQ(two.code, 2);
    EXPECT_NE(two.err.find("--cells"), std::string::npos) << two.err;
    EXPECT_FALSE(fs::exists(path("x.json")));
}

// The object AOV of each style: licorice's molecule is one surface, sticks' bonds and
// ball-and-stick's balls each their own; an SWC tree is one.
TEST_F(Cli, ImportedObjectsAreTheStylesSurfaces) {
    const auto objects_of = [&](const std::string &input) {
        const std::string out = path("object.png");
        const Outcome r = run("render " + input + " --aov object --width 160 --height 120 -o " + out);
        EXPECT_EQ(r.code, 0) << input << r.err;
        std::set<std::uint32_t> seen;
        for (std::uint32_t id : cylcast::decode_ids(cylcast::read_image(out)))
            if (id != 0) seen.insert(id);
        return seen;
    };
    const std::string ethanol = (kSource / "scenes" / "ethanol.pdb").string();
    EXPECT_EQ(objects_of(ethanol), std::set<std::uint32_t>{1});  // the first half's id + 1: one surface
    const std::set<std::uint32_t> sticks = objects_of(ethanol + " --style sticks");
    EXPECT_GT(sticks.size(), 4u);
    for (std::uint32_t id : sticks) EXPECT_EQ(id % 2, 1u) << id;  // each bond the id of its first half
    EXPECT_GT(objects_of(ethanol + " --style ball-and-stick").size(), 5u);
    EXPECT_EQ(objects_of((kSource / "scenes" / "neuron.swc").string()), std::set<std::uint32_t>{1});
}

TEST_F(Cli, UnknownKindsOfFileAreRefused) {
    write("molecule.xyz", "3\n");
    Outcome r = run("render " + path("molecule.xyz") + " -o " + path("x.png"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("molecule.xyz: unknown kind of file '.xyz' (known: .json"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("x.png")));
}

// --margin out of [0, 0.5) is refused by name and value, before anything is written.
TEST_F(Cli, MarginOutOfRangeIsRefused) {
    const std::string csv = (kSource / "scenes" / "pipes.csv").string();
    Outcome r = run("render " + csv + " -o " + path("m.png") + " --margin 0.5 --width 8 --height 8");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--margin must be at least 0 and less than 0.5 (a share of the image on each side), got 0.5"),
              std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("m.png")));
    EXPECT_EQ(run("render " + csv + " -o " + path("m.png") + " --margin 0 --width 8 --height 8").code, 0);
}

// `-` reads standard input: a scene file, or the --format given, to the same bytes as
// the file, for render, check and convert. Nothing piped in (the tests' /dev/null), a
// closed standard input and a --format that cannot be are each said so.
TEST_F(Cli, StandardInputIsRead) {
    const std::string json = (kSource / "scenes" / "demo.json").string(), csv = (kSource / "scenes" / "pipes.csv").string();
    const std::string size = " --width 32 --height 24 --spp 1";
    auto piped = [&](const std::string &args, const std::string &file) {
        return run_shell("(" + kBinary + " " + args + " < " + file + ")");
    };
    ASSERT_EQ(run("render " + json + " -o " + path("file.png") + size).code, 0);
    Outcome r = piped("render - -o " + path("in.png") + size, json);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(slurp(path("in.png")), slurp(path("file.png")));
    ASSERT_EQ(run("render " + csv + " -o " + path("csv.png") + size).code, 0);
    r = piped("render - --format csv -o " + path("csv_in.png") + size, csv);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(slurp(path("csv_in.png")), slurp(path("csv.png")));
    EXPECT_EQ(piped("check -" + size, json).code, 0);
    EXPECT_EQ(piped("convert - --format csv -o " + path("s.json"), csv).code, 0);

    const std::pair<std::string, std::string> refusals[] = {
        {kBinary + " render - -o " + path("x.png"),
         "cylcast: -: standard input is empty: pipe the input in (cylcast render - -o out.png < scene.json)\n"},
        {"(" + kBinary + " render - -o " + path("x.png") + " <&-)",
         "cylcast: -: standard input is closed: give a file, or pipe one in (cylcast render - -o out.png < "
         "scene.json)\n"},
        {"(" + kBinary + " render - --format pdb -o " + path("x.png") + " < " + json + ")",
         "cylcast: --format must be json, csv or swc, the formats standard input is read in (a molecule or an HDF5 "
         "table is read from its file), got pdb\n"},
        {kBinary + " render " + csv + " --format csv -o " + path("x.png"),
         "cylcast: --format is for standard input (-): " + csv + " is read as its extension says\n"},
    };
    for (const auto &[command, message] : refusals) {
        r = run_shell(command);
        EXPECT_EQ(r.code, 2) << command;
        EXPECT_EQ(r.err, message) << command;
    }
    EXPECT_FALSE(fs::exists(path("x.png")));
}

// `check` takes every option the README's synopsis lists for it, and refuses those it
// says are render's alone.
TEST_F(Cli, CheckTakesTheOptionsTheReadmeLists) {
    const std::string readme = slurp(kSource / "README.md");
    const std::size_t from = readme.find("cylcast check INPUT"), to = readme.find("cylcast convert", from);
    ASSERT_NE(from, std::string::npos);
    const std::string synopsis = readme.substr(from, to - from);
    const std::size_t refused_from = synopsis.find("(it compares");
    ASSERT_NE(refused_from, std::string::npos) << synopsis;
    auto options_in = [](const std::string &text) {
        std::vector<std::string> out;
        for (std::size_t at = text.find("-"); at != std::string::npos; at = text.find("-", at + 1)) {
            if (at > 0 && std::isalnum(static_cast<unsigned char>(text[at - 1]))) continue;  // a hyphen in a word
            std::size_t end = at;
            while (end < text.size() && (std::isalnum(static_cast<unsigned char>(text[end])) || text[end] == '-')) ++end;
            if (end - at > 1) out.push_back(text.substr(at, end - at));
            at = end;
        }
        return out;
    };
    fs::copy_file(kSource / "scenes" / "demo.json", path("demo.json"));
    std::ofstream(path("defaults.json")) << "{\"ambient\": 0.3}";
    const std::map<std::string, std::string> values{
        {"--tolerance", "exact"}, {"--width", "8"}, {"--height", "6"}, {"--spp", "1"}, {"--view", "10,5"},
        {"--margin", "0.1"}, {"--scene-defaults", path("defaults.json")}, {"--threads", "2"}, {"--device", "0"},
        {"--band-rows", "3"}, {"--timeout", "60"}, {"--style", "sticks"}, {"--bond-radius", "0.2"}, {"--model", "1"},
        {"-o", path("x.png")}, {"--aov", "depth"}, {"--backend", "cpu"}, {"--frames", "2"}, {"--frame-range", "0:1"},
        {"--orbit", "90"}, {"--outline", "1"}};
    auto value = [&](const std::string &option) {
        const auto at = values.find(option);
        return at == values.end() ? std::string() : " " + at->second;
    };
    const std::string molecule = (kSource / "scenes" / "ethanol.pdb").string();
    const std::vector<std::string> accepted = options_in(synopsis.substr(0, refused_from));
    EXPECT_GE(accepted.size(), 16u) << synopsis;
    for (const std::string &option : accepted) {
        if (option == "--format") {
            const Outcome r = run_shell("(" + kBinary + " check - --format json --width 8 --height 6 < " +
                                        path("demo.json") + ")");
            EXPECT_EQ(r.code, 0) << option << ": " << r.err;
            continue;
        }
        const std::string input = option == "--scene-defaults" || option == "--style" || option == "--bond-radius" ||
                                          option == "--model" || option == "--no-hydrogens" || option == "--no-waters"
                                      ? molecule
                                      : path("demo.json");
        std::string small;  // a small image, but for the option tried
        for (const char *size : {"--width", "--height", "--spp"})
            if (option != size) small += std::string(" ") + size + value(size);
        const Outcome r = run("check " + input + " " + option + value(option) + small);
        EXPECT_EQ(r.code, 0) << option << ": " << r.err;
    }
    for (const std::string &option : options_in(synopsis.substr(refused_from))) {
        const Outcome r = run("check " + path("demo.json") + " " + option + value(option));
        EXPECT_EQ(r.code, 2) << option;
        EXPECT_NE(r.err.find("not expected"), std::string::npos) << option << ": " << r.err;
    }
}

// A turntable: N distinct frames named by the pattern. Of a scene with its own camera,
// frame 0 is the image `render` gives and frame k the plain render of --view k * orbit / N.
// Of a framed scene, one fit holds for every frame: each frame is the one --frame-range
// renders alone, and the subject, as it turns, never touches the image's border.
TEST_F(Cli, TurntableFramesAreTheViewsAroundTheTarget) {
    const std::string demo = (kSource / "scenes" / "demo.json").string();
    const std::string size = " --width 48 --height 36 --spp 1";
    Outcome r = run("render " + demo + " -o " + path("turn_%03d.png") + " --frames 4 --orbit 180 --view 10,15" + size);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("4 frames"), std::string::npos) << r.out;
    std::vector<std::string> frames;
    for (int k = 0; k < 4; ++k) frames.push_back(slurp(path("turn_00" + std::to_string(k) + ".png")));
    EXPECT_FALSE(fs::exists(path("turn_004.png")));
    for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) EXPECT_NE(frames[a], frames[b]) << a << " " << b;
    for (int k = 0; k < 4; ++k) {
        const std::string view = " --view " + std::to_string(10 + 45 * k) + ",15";
        ASSERT_EQ(run("render " + demo + " -o " + path("single.png") + view + size).code, 0);
        EXPECT_EQ(slurp(path("single.png")), frames[k]) << "frame " << k;
    }
    const std::string csv = (kSource / "scenes" / "pipes.csv").string();
    const std::string turn = " --frames 6 --view 0,25 --aov id" + size;
    ASSERT_EQ(run("render " + csv + " -o " + path("framed_%d.png") + turn).code, 0);
    for (int k = 0; k < 6; ++k) {
        const std::string frame = path("framed_" + std::to_string(k) + ".png");
        ASSERT_EQ(run("render " + csv + " -o " + path("alone_%d.png") + turn + " --frame-range " + std::to_string(k) + ":" +
                      std::to_string(k)).code, 0);
        EXPECT_EQ(slurp(path("alone_" + std::to_string(k) + ".png")), slurp(frame)) << "frame " << k;
        const std::vector<std::uint32_t> ids = cylcast::decode_ids(cylcast::read_image(frame));
        std::size_t hits = 0;
        for (std::size_t i = 0; i < ids.size(); ++i) {
            const std::size_t x = i % 48, y = i / 48;
            if (ids[i] == 0) continue;
            ++hits;
            EXPECT_TRUE(x > 0 && x < 47 && y > 0 && y < 35) << "frame " << k << " touches the border at " << x << "," << y;
        }
        EXPECT_GT(hits, 20u) << "frame " << k;  // the pipes are there
    }
    ASSERT_EQ(run("render " + csv + " -o " + path("one_%d.png") + " --frames 1" + size).code, 0);
    EXPECT_TRUE(fs::exists(path("one_0.png")));
}

TEST_F(Cli, TurntablePatternsAreChecked) {
    const std::string csv = (kSource / "scenes" / "pipes.csv").string();
    for (const char *pattern : {"turn.png", "turn_%s.png", "turn_%d_%d.png", "turn_%123d.png", "turn_%.png"}) {
        Outcome r = run("render " + csv + " -o " + path(pattern) + " --frames 3 --width 8 --height 8");
        EXPECT_EQ(r.code, 2) << pattern;
        EXPECT_NE(r.err.find("-o must hold one frame number such as %04d"), std::string::npos) << r.err;
    }
    EXPECT_EQ(run("render " + csv + " -o " + path("100%%_%02d.png") + " --frames 2 --width 8 --height 8").code, 0);
    EXPECT_TRUE(fs::exists(path("100%_01.png")));
    Outcome pole = run("render " + csv + " -o " + path("x.png") + " --view 0,90 --width 8 --height 8");
    EXPECT_EQ(pole.code, 2);
    EXPECT_NE(pole.err.find("--view elevation must keep the eye off the up axis"), std::string::npos) << pole.err;
}

// Ctrl-C during a turntable leaves the frames already written, whole, and no part of
// the one under way.
TEST_F(Cli, InterruptedTurntableKeepsTheFinishedFrames) {
    write("slow.json", R"({"image": {"width": 160, "height": 120, "spp": 16}, "lights": [{"direction": [0, -1, -1]}],
      "cylinders": [)" + [] {
        std::string c;
        for (int i = 0; i < 400; ++i)
            c += std::string(i ? "," : "") + "{\"base\": [" + std::to_string(i % 20) + ", " + std::to_string(i / 20) +
                 ", 0], \"top\": [" + std::to_string(i % 20) + ".5, " + std::to_string(i / 20) + ", 1], \"radius\": 0.4}";
        return c;
    }() + "]}");
    FolderWatch watch(dir_, IN_MOVED_TO);  // a frame is renamed into place once whole
    pid_t pid = start({"render", path("slow.json"), "-o", path("f_%03d.png"), "--frames", "500", "--backend", "cpu",
                       "--threads", "1"});
    ASSERT_GT(pid, 0);
    EXPECT_EQ(watch.next_named(pid, "f_000.png", IN_MOVED_TO), "f_000.png");
    EXPECT_EQ(watch.next_named(pid, "f_001.png", IN_MOVED_TO), "f_001.png");
    kill(pid, SIGINT);
    Outcome r = finish(pid);
    EXPECT_EQ(r.code, 130) << r.err;
    EXPECT_NE(r.err.find("frames written, " + path("f_000.png") + " to "), std::string::npos) << r.err;
    std::vector<std::string> names = names_starting("f_");
    EXPECT_GE(names.size(), 2u);
    EXPECT_LT(names.size(), 500u);
    EXPECT_TRUE(names_starting(".f_").empty());  // no temporary left
    for (const std::string &name : names) {
        const cylcast::Image frame = cylcast::read_image(path(name));  // each decodes: a whole PNG
        EXPECT_EQ(frame.width * frame.height * frame.channels, 160u * 120 * 3) << name;
    }
}

// The real files of Debian's pymol-data (and the SWC neuron of the source tree), with
// no flag at all: the picture is framed, nothing touches the image's edge, and the
// molecule fills much of its height.
TEST_F(Cli, RealFilesAreFramedWithNoFlags) {
    const std::string pymol = "/usr/share/pymol/data/demo/";
    for (const std::string &input : {pymol + "1tii.pdb", pymol + "pept.pdb", (kSource / "scenes" / "neuron.swc").string()}) {
        Outcome r = run("render " + input + " -o " + path("ids.png") + " --aov id");
        ASSERT_EQ(r.code, 0) << input << r.err;
        EXPECT_NE(r.out.find("1280x960"), std::string::npos) << r.out;
        const cylcast::Image image = cylcast::read_image(path("ids.png"));
        const std::vector<std::uint32_t> ids = cylcast::decode_ids(image);
        unsigned top = image.height, bottom = 0;
        for (unsigned y = 0; y < image.height; ++y) {
            for (unsigned x = 0; x < image.width; ++x) {
                if (ids[std::size_t(y) * image.width + x] == 0) continue;
                EXPECT_TRUE(x > 0 && y > 0 && x + 1 < image.width && y + 1 < image.height) << input;
                top = std::min(top, y), bottom = std::max(bottom, y);
            }
        }
        EXPECT_GT(bottom - top, image.height / 3) << input;
    }
}

// ---- the first hour ---------------------------------------------------------------

// auto renders on Vulkan when the default device is a GPU, and on the CPU backend when
// it is a CPU implementation such as lavapipe; --stats says which and why.
TEST_F(Cli, AutoPicksTheFasterBackendAndSaysSo) {
    fs::path scene = write("s.json", kSmallScene);
    Outcome devices = run("devices");
    ASSERT_EQ(devices.code, 0) << devices.err;
    const bool cpu_device = devices.out.find("(CPU, Vulkan") != std::string::npos &&
                            devices.out.find("GPU, Vulkan") == std::string::npos;
    Outcome r = run("render " + scene.string() + " -o " + path("a.png") + " --stats");
    ASSERT_EQ(r.code, 0) << r.err;
    if (cpu_device) {
        EXPECT_NE(r.out.find(", cpu, "), std::string::npos) << r.out;
        EXPECT_NE(r.err.find("stats: auto chose the CPU backend: the only Vulkan device, "), std::string::npos) << r.err;
    } else {
        EXPECT_NE(r.out.find(", vulkan: "), std::string::npos) << r.out;
        EXPECT_NE(r.err.find("stats: auto chose Vulkan"), std::string::npos) << r.err;
    }
    // Either way, the same image as both backends named.
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("v.png") + " --backend vulkan").code, 0);
    EXPECT_EQ(slurp(path("a.png")), slurp(path("v.png")));
}

TEST_F(Cli, MistypedOptionsGetTheNearestOne) {
    fs::path scene = write("s.json", kSmallScene);
    Outcome r = run("render " + scene.string() + " -o " + path("x.png") + " --widht 40 --backnd cpu --zzzzzz");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("cylcast: unknown option --widht; did you mean --width?"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("cylcast: unknown option --backnd; did you mean --backend?"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("--zzzzzz; did you mean"), std::string::npos) << r.err;  // nothing near it
    EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, CountsReadAsEnglish) {
    fs::path scene = write("s.json", kSmallScene);  // one cylinder, one light
    Outcome r = run("check " + scene.string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find(", 1 cylinder, 1 light\n"), std::string::npos) << r.out;
    Outcome render = run("render " + scene.string() + " -o " + path("x.png"));
    EXPECT_NE(render.out.find(" 1 cylinder, "), std::string::npos) << render.out;
    Outcome device = run("render " + scene.string() + " -o " + path("x.png") + " --backend vulkan --device 7");
    EXPECT_EQ(device.code, 2);
    EXPECT_NE(device.err.find("--device 7 does not exist: there is 1 device (see `cylcast devices`)"), std::string::npos)
        << device.err;
}

// The CPU time a process has used so far, user and system, in seconds.
double cpu_seconds(pid_t pid) {
    const std::string stat = slurp("/proc/" + std::to_string(pid) + "/stat");
    std::istringstream fields(stat.substr(stat.rfind(')') + 2));  // past the command's name
    std::string field;
    double ticks = 0;
    for (int k = 3; fields >> field && k <= 15; ++k) {
        if (k >= 14) ticks += std::stod(field);  // utime and stime
    }
    return ticks / double(sysconf(_SC_CLK_TCK));
}

// A render that will take more than a minute says so early, in one line, off a
// terminal too; --quiet silences it. Both runs are on one thread, so that CPU time
// measures how far a run has come, however loaded the machine, and is never more
// than the time it has run: the first is stopped once it has told its estimate, and
// the quiet one may use half as much CPU time again as that took, and a second more
// (RLIMIT_CPU: the kernel then ends it with SIGXCPU), well past the point where it
// would have told it; it must have said nothing.
TEST_F(Cli, LongRendersTellTheirEstimate) {
    fs::path scene = write("endless.json", endless_scene(10000));  // on one thread
    const std::vector<std::string> args{"render", scene.string(), "-o", path("out.png"), "--backend", "cpu",
                                        "--threads", "1"};
    const std::string line = "cylcast: this render will take about ";
    int err = -1;
    pid_t pid = start_piped(args, err);
    ASSERT_GT(pid, 0);
    std::string said;
    EXPECT_TRUE(read_until(err, pid, line, said)) << said;
    const double telling = cpu_seconds(pid);
    kill(pid, SIGINT);
    Outcome told = finish_piped(pid, err, said);
    EXPECT_EQ(told.code, 130) << told.err;
    EXPECT_NE(told.err.find(" more (from the rate of its first "), std::string::npos) << told.err;

    std::vector<std::string> quiet = args;
    quiet.push_back("--quiet");
    pid = start(quiet);
    ASSERT_GT(pid, 0);
    const rlimit cpu{rlim_t(1.5 * telling + 1), RLIM_INFINITY}, no_core{0, 0};
    EXPECT_EQ(prlimit(pid, RLIMIT_CORE, &no_core, nullptr), 0);
    EXPECT_EQ(prlimit(pid, RLIMIT_CPU, &cpu, nullptr), 0);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGXCPU) << status;
    EXPECT_EQ(slurp(path("stderr")), "");
}

// The README's pictures are what their commands render today, byte for byte.
TEST_F(Cli, ReadmePicturesMatchTheirCommands) {
    ASSERT_EQ(run("render " + (kSource / "scenes" / "demo.json").string() + " -o " + path("demo.png")).code, 0);
    EXPECT_EQ(slurp(path("demo.png")), slurp(kSource / "docs" / "demo.png")) << "docs/demo.png is stale";
    ASSERT_EQ(run("render /usr/share/pymol/data/demo/1tii.pdb --view 76,-15 --width 960 --height 720 -o " +
                  path("protein.png")).code, 0);
    EXPECT_EQ(slurp(path("protein.png")), slurp(kSource / "docs" / "protein.png")) << "docs/protein.png is stale";
    ASSERT_EQ(run("render " + (kSource / "scenes" / "bundles.tck").string() + " --view 20,-55 --streamline-radius 0.4 "
                  "--max-streamlines 400 --width 720 --height 540 --backend cpu -o " + path("tractogram.png")).code, 0);
    EXPECT_EQ(slurp(path("tractogram.png")), slurp(kSource / "docs" / "tractogram.png")) << "docs/tractogram.png is stale";
}

// ---- images: what diff says, folders as -o, previews ---------------------------

// An id image of `width` x `height`, background 0 but for the pixels given.
void write_ids(const std::string &file, unsigned width, unsigned height,
               const std::vector<std::pair<std::size_t, std::uint32_t>> &set) {
    cylcast::Image image{width, height, 3, true, {}};
    image.bytes.assign(std::size_t(width) * height * 3, 0);
    for (const auto &[index, id] : set) {
        for (int c = 0; c < 3; ++c) image.bytes[index * 3 + c] = std::uint8_t((id >> (8 * c)) & 0xffu);
    }
    cylcast::write_image(file, image);
}

// diff --id counts the pixels whose id changed, on and off silhouettes, and prints no
// difference to measure: a 2x2 square of id 1 moved right by a pixel (4 on the
// silhouette), and one stray pixel of id 7 (off it).
TEST_F(Cli, DiffOfIdImagesSaysWhatChanged) {
    write_ids(path("a.png"), 6, 4, {{7, 1}, {8, 1}, {13, 1}, {14, 1}});
    write_ids(path("b.png"), 6, 4, {{8, 1}, {9, 1}, {14, 1}, {15, 1}, {23, 7}});
    Outcome r = run("diff --id " + path("a.png") + " " + path("b.png"));
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(r.out, "compared 24 pixels: 19 identical, 5 with another id (4 on silhouettes, 1 off them)\nDIFFER\n");
    write_ids(path("a2.png"), 6, 4, {{7, 1}, {8, 1}, {13, 1}, {14, 1}});  // a's pixels, another file
    Outcome same = run("diff --id " + path("a.png") + " " + path("a2.png"));
    EXPECT_EQ(same.code, 0);
    EXPECT_EQ(same.out, "compared 24 pixels: 24 identical, 0 with another id (0 on silhouettes, 0 off them)\nagree\n");
    // The plain diff of the same files keeps its values.
    Outcome plain = run("diff " + path("a.png") + " " + path("b.png"));
    EXPECT_EQ(plain.out, "compared 24 pixels: 19 identical, 5 different, max difference 7, 5 beyond tolerance\nDIFFER\n");
}

// Images of different sizes name both files and sizes, for --id and plain diffs; an
// id diff of a float image names the file.
TEST_F(Cli, DiffOfImagesOfDifferentSizesNamesBoth) {
    write_ids(path("a.png"), 6, 4, {});
    write_ids(path("b.png"), 5, 4, {});
    for (const char *flag : {"", " --id"}) {
        Outcome r = run(std::string("diff") + flag + " " + path("a.png") + " " + path("b.png"));
        EXPECT_EQ(r.code, 2) << flag;
        EXPECT_EQ(r.err, "cylcast: " + path("a.png") + " is 6x4 but " + path("b.png") + " is 5x4\n") << flag;
        EXPECT_EQ(r.out, "");
    }
    cylcast::write_image(path("f.pfm"), cylcast::Image{6, 4, 1, false, cylcast::LargeVector<float>(24, 1.0f)});
    Outcome floats = run("diff --id " + path("a.png") + " " + path("f.pfm"));
    EXPECT_EQ(floats.code, 2);
    EXPECT_EQ(floats.err, "cylcast: " + path("f.pfm") + ": an id image must be an 8-bit RGB PNG, got 1 channel(s) of floats\n");
}

// -o naming a folder says so, and what to name instead; before the render.
TEST_F(Cli, OutputThatIsAFolderSaysSo) {
    fs::path scene = write("s.json", kSmallScene);
    fs::create_directory(dir_ / "out");
    const std::string out = path("out");
    for (const std::string &o : {out, out + "/"}) {
        Outcome r = run("render " + scene.string() + " -o " + o + " --backend cpu");
        EXPECT_EQ(r.code, 2) << o;
        EXPECT_EQ(r.err, "cylcast: " + out + ": is a folder; -o names the image file to write, such as " + out +
                             "/image.png\n");
        EXPECT_EQ(r.out, "");
    }
    Outcome heat = run("diff " + scene.string() + " " + scene.string() + " -o " + out);
    EXPECT_EQ(heat.code, 2);
    EXPECT_EQ(heat.err, "cylcast: " + out + ": is a folder; -o names the image file to write, such as " + out +
                            "/image.png\n");
    EXPECT_TRUE(fs::is_empty(dir_ / "out"));
}

// --aov depth to a .png: the grey ramp over the frame's finite depths, pixel for pixel
// what the PFM's depths give; in bands of a row as in one band.
TEST_F(Cli, DepthToPngIsAGreyRamp) {
    fs::path scene = write("s.json", kSmallScene);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("d.pfm") + " --aov depth --backend cpu").code, 0);
    Outcome r = run("render " + scene.string() + " -o " + path("d.png") + " --aov depth --backend cpu --band-rows 1");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("32x24 depth"), std::string::npos) << r.out;
    const cylcast::Image depth = cylcast::read_image(path("d.pfm")), grey = cylcast::read_image(path("d.png"));
    ASSERT_TRUE(grey.eight_bit);
    ASSERT_EQ(grey.channels, 1u);
    ASSERT_EQ(grey.pixel_count(), depth.pixel_count());
    float near = HUGE_VALF, far = -HUGE_VALF;
    for (float d : depth.samples) {
        if (std::isfinite(d)) near = std::min(near, d), far = std::max(far, d);
    }
    ASSERT_LT(near, far);
    std::size_t background = 0, nearest = 0, farthest = 0;
    for (std::size_t i = 0; i < grey.pixel_count(); ++i) {
        EXPECT_EQ(grey.bytes[i], cylcast::depth_ramp_level(depth.samples[i], near, far)) << i;
        background += grey.bytes[i] == 0;
        nearest += grey.bytes[i] == 255;
        farthest += grey.bytes[i] == 32;
        if (std::isfinite(depth.samples[i])) {
            EXPECT_GE(grey.bytes[i], 32) << i;
        }
    }
    EXPECT_GT(background, 0u);
    EXPECT_GT(nearest, 0u);
    EXPECT_GT(farthest, 0u);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("d2.png") + " --aov depth --backend cpu --preview").code, 0);
    EXPECT_EQ(slurp(path("d2.png")), slurp(path("d.png")));
}

// --preview with --aov id: each pixel the false colour of the id the plain id image
// holds there, background black.
TEST_F(Cli, IdPreviewIsFalseColours) {
    fs::path scene = write("s.json", kSmallScene);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("id.png") + " --aov id --backend cpu").code, 0);
    Outcome r = run("render " + scene.string() + " -o " + path("p.png") + " --aov id --preview --backend cpu");
    ASSERT_EQ(r.code, 0) << r.err;
    const std::vector<std::uint32_t> ids = cylcast::decode_ids(cylcast::read_image(path("id.png")));
    const cylcast::Image preview = cylcast::read_image(path("p.png"));
    ASSERT_EQ(preview.channels, 3u);
    ASSERT_EQ(preview.pixel_count(), ids.size());
    std::size_t black = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
        const std::array<std::uint8_t, 3> c = cylcast::id_preview_color(ids[i]);
        for (int k = 0; k < 3; ++k) EXPECT_EQ(preview.sample(i, k), c[k]) << i;
        black += ids[i] == 0;
    }
    EXPECT_GT(black, 0u);
    EXPECT_LT(black, ids.size());
}

// --preview is refused before the render for the AOVs that need none, and for a PFM.
TEST_F(Cli, PreviewOfOtherAovsIsRefused) {
    fs::path scene = write("s.json", kSmallScene);
    const std::pair<std::string, std::string> cases[] = {
        {"-o " + path("c.png") + " --aov color --preview",
         "--preview is for --aov id and object (false colours) and depth (a grey ramp); the color AOV is viewable as it is: "
         "leave --preview out"},
        {"-o " + path("n.pfm") + " --aov normal --preview",
         "--preview is for --aov id and object (false colours) and depth (a grey ramp); the normal AOV is viewable as it is: "
         "leave --preview out"},
        {"-o " + path("i.pfm") + " --aov id --preview", "--preview writes an 8-bit image to look at: give -o a .png name"},
        {"-o " + path("d.pfm") + " --aov depth --preview",
         "--preview writes an 8-bit image to look at: give -o a .png name"},
    };
    for (const auto &[args, message] : cases) {
        Outcome r = run("render " + scene.string() + " " + args + " --backend cpu");
        EXPECT_EQ(r.code, 2) << args;
        EXPECT_EQ(r.err, "cylcast: " + message + "\n") << args;
        EXPECT_EQ(r.out, "");
    }
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 3);  // s.json, stdout, stderr
}

// Valid scenes that are most likely mistakes get one warning line each, render as
// asked, and --quiet silences them.
TEST_F(Cli, LikelyMistakesAreWarnedOf) {
    const std::string camera = R"("camera": {"eye": [0, 0, 6], "target": [0, 0, 0]}, "image": {"width": 32, "height": 24})";
    struct Case {
        std::string scene, warning;
    };
    const Case cases[] = {
        {"{" + camera + R"(, "cylinders": [{"base": [0,-1,0], "top": [0,1,0], "radius": 0.8, "color": [255,128,0]},
                                           {"base": [2,-1,0], "top": [2,1,0], "radius": 0.5, "color": [0,0,2]}]})",
         "every cylinder's color has a component above 1: colours are linear, from 0 to 1 (0-255 values? divide "
         "them by 255)"},
        {"{" + camera + R"(, "cylinders": [{"base": [0,0,0], "top": [0,1,0], "radius": 0.1},
                                           {"base": [0,0,5], "top": [0,0,7], "radius": 1}]})",
         "the camera is inside cylinders[1], which has caps: the image will show its inside only"},
        {R"({"camera": {"eye": [0, 0, 6], "target": [0, 0, 12]}, "image": {"width": 32, "height": 24},
             "cylinders": [{"base": [0,-1,0], "top": [0,1,0], "radius": 0.8}]})",
         "no cylinder is in view"},
    };
    for (const Case &c : cases) {
        fs::path scene = write("s.json", c.scene);
        Outcome r = run("render " + scene.string() + " -o " + path("x.png"));
        EXPECT_EQ(r.code, 0) << r.err;
        EXPECT_NE(r.err.find("cylcast: warning: " + scene.string() + ": " + c.warning + "\n"), std::string::npos) << r.err;
        EXPECT_TRUE(fs::exists(path("x.png")));
        Outcome quiet = run("render " + scene.string() + " -o " + path("x.png") + " --quiet");
        EXPECT_EQ(quiet.err, "");
    }
    // An open tube around the eye, or colours within 0..1, are no mistake.
    fs::path fine = write("fine.json", "{" + camera + R"(, "cylinders": [{"base": [0,0,5], "top": [0,0,7], "radius": 1,
                                                                          "caps": false, "color": [1, 0.5, 0]},
                                                                         {"base": [0,-1,0], "top": [0,1,0], "radius": 1}]})");
    EXPECT_EQ(run("render " + fine.string() + " -o " + path("x.png")).err.find("warning"), std::string::npos);
}

TEST_F(Cli, CheckStatsSplitsTheTime) {
    fs::path scene = write("s.json", kSmallScene);
    Outcome r = run("check " + scene.string() + " --stats");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("stats: load "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(", peak "), std::string::npos) << r.err;
}

// ---- outlines ---------------------------------------------------------------------

// Outlines are drawn on the host from AOVs the backends agree on, each band's rows
// once the rows below them are in: the same bytes for any --threads and --band-rows,
// on either backend, and in every frame of a turntable.
TEST_F(Cli, OutlinesAreTheSameBytesWhateverTheThreadsBandsAndBackend) {
    const std::string scene = (kSource / "scenes" / "demo.json").string() + " --width 96 --height 72";
    const std::string outline = " --outline 2.5 --outline-color 0.1,0.2,0.3";
    ASSERT_EQ(run("render " + scene + " -o " + path("plain.pfm") + " --backend cpu").code, 0);
    ASSERT_EQ(run("render " + scene + outline + " -o " + path("reference.pfm") + " --backend cpu --threads 1").code, 0);
    const std::string expected = slurp(path("reference.pfm"));
    ASSERT_GT(expected.size(), 96u * 72 * 12);
    EXPECT_NE(expected, slurp(path("plain.pfm")));
    for (const char *options : {"--backend cpu --threads 2 --band-rows 1", "--backend cpu --threads 3 --band-rows 7",
                                "--backend vulkan --band-rows 1", "--backend vulkan --band-rows 5", "--backend vulkan"}) {
        Outcome r = run("render " + scene + outline + " -o " + path("o.pfm") + " " + options);
        ASSERT_EQ(r.code, 0) << options << "\n" << r.err;
        EXPECT_TRUE(slurp(path("o.pfm")) == expected) << options;
    }
    Outcome turn = run("render " + scene + outline + " -o " + path("f%d.pfm") + " --frames 2 --orbit 0 --band-rows 3");
    ASSERT_EQ(turn.code, 0) << turn.err;
    EXPECT_TRUE(slurp(path("f0.pfm")) == expected);
    EXPECT_TRUE(slurp(path("f1.pfm")) == expected);
}

// Only the colour is outlined: 8-bit output too, and black by default.
TEST_F(Cli, OutlinesDarkenThePngAtTheSilhouette) {
    fs::path scene = write("s.json", kSmallScene);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("plain.png") + " --backend cpu").code, 0);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("ink.png") + " --backend cpu --outline 1").code, 0);
    ASSERT_EQ(run("render " + scene.string() + " -o " + path("id.png") + " --aov id --backend cpu").code, 0);
    const cylcast::Image plain = cylcast::read_image(path("plain.png")), ink = cylcast::read_image(path("ink.png"));
    const std::vector<std::uint32_t> ids = cylcast::decode_ids(cylcast::read_image(path("id.png")));
    std::size_t changed = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
        if (ink.sample(i, 0) == plain.sample(i, 0) && ink.sample(i, 1) == plain.sample(i, 1) &&
            ink.sample(i, 2) == plain.sample(i, 2))
            continue;
        ++changed;
        EXPECT_TRUE(ink.sample(i, 0) == 0 && ink.sample(i, 1) == 0 && ink.sample(i, 2) == 0) << i;
        EXPECT_NE(ids[i], 0u) << i;  // on the cylinder, never on the background
    }
    EXPECT_GT(changed, 20u);
}

// Bad values are refused before the render, naming the option and the value.
TEST_F(Cli, BadOutlinesAreRefusedNamingTheOption) {
    fs::path scene = write("s.json", kSmallScene);
    const std::pair<std::string, std::string> cases[] = {
        {"--outline 0", "--outline must be a width in pixels, greater than 0 and at most 64, got 0"},
        {"--outline -1", "--outline must be a width in pixels, greater than 0 and at most 64, got -1"},
        {"--outline nan", "--outline must be a width in pixels, greater than 0 and at most 64, got nan"},
        {"--outline 65", "--outline must be a width in pixels, greater than 0 and at most 64, got 65"},
        {"--outline abc", "--outline = abc"},
        {"--outline 1 --outline-color 1.5,0,0", "--outline-color must be R,G,B, linear, each between 0 and 1, got 1.5,0,0"},
        {"--outline 1 --outline-color 0,-0.1,0", "--outline-color must be R,G,B, linear, each between 0 and 1, got 0,-0.1,0"},
        {"--outline 1 --outline-color 0,nan,0", "--outline-color must be R,G,B, linear, each between 0 and 1, got 0,nan,0"},
        {"--outline 1 --outline-color 0,0", "--outline-color: At least 3 required but received 2"},
        {"--outline 1 --outline-color 0,0,0,0", "--outline-color: At Most 3 required but received 4"},
        {"--outline 1 --outline-color a,b,c", "--outline-color = a,b,c"},
        {"--outline-color 0,0,0", "--outline-color colours the lines of --outline: give --outline WIDTH too"},
        {"--outline 1 --aov depth", "--outline draws on the color AOV; the depth AOV is written as rendered"},
    };
    for (const auto &[args, message] : cases) {
        Outcome r = run("render " + scene.string() + " -o " + path("x.pfm") + " --backend cpu " + args);
        EXPECT_EQ(r.code, 2) << args;
        EXPECT_NE(r.err.find(message), std::string::npos) << args << "\n" << r.err;
        EXPECT_FALSE(fs::exists(path("x.pfm"))) << args;
    }
}

}  // namespace
