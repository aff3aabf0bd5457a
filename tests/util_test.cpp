// Utilities (src/util): whole files read up to a limit.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "util/error.h"
#include "util/text.h"
#include "util/read_file.h"

namespace {

using namespace cylcast;
namespace fs = std::filesystem;

class ReadWholeFile : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("cylcast_util_test_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    fs::path write(const std::string &name, const std::string &content) {
        std::ofstream(dir_ / name, std::ios::binary) << content;
        return dir_ / name;
    }

    // A FIFO that a thread fills with `bytes` bytes and then closes: a stream whose
    // size no fstat tells.
    fs::path fifo_of(std::size_t bytes) {
        fs::path fifo = dir_ / "fifo";
        fs::remove(fifo);
        EXPECT_EQ(mkfifo(fifo.c_str(), 0600), 0);
        writer_ = std::thread([fifo, bytes] {
            std::ofstream out(fifo, std::ios::binary);
            out << std::string(bytes, 'x');
        });
        return fifo;
    }

    std::string error(const fs::path &path, std::size_t limit) {
        try {
            read_whole_file(path, {limit, "the limit of this test"});
        } catch (const InputError &e) {
            return e.what();
        }
        ADD_FAILURE() << "no InputError for " << path;
        return "";
    }

    void join() {
        if (writer_.joinable()) writer_.join();
    }

    fs::path dir_;
    std::thread writer_;
};

TEST_F(ReadWholeFile, ReadsTheBytesThenZerosOfPadding) {
    fs::path file = write("f", std::string("a\0b", 3));
    EXPECT_EQ(read_whole_file(file, {3, "the limit of this test"}, 64), std::string("a\0b", 3) + std::string(64, '\0'));
    EXPECT_EQ(read_whole_file(file, {3, "the limit of this test"}), std::string("a\0b", 3));
    EXPECT_EQ(read_whole_file(write("empty", ""), {0, "the limit of this test"}), "");
    EXPECT_EQ(read_whole_file(write("empty", ""), {0, "the limit of this test"}, 2), std::string(2, '\0'));
}

// The size is known: refused before a byte is read, however large (a sparse 1 TiB).
TEST_F(ReadWholeFile, RegularFilePastTheLimitIsRefusedUnread) {
    fs::path file = write("f", "1234");
    EXPECT_EQ(error(file, 3), file.string() + ": is 4 bytes, more than the limit of this test");
    fs::resize_file(file, std::uintmax_t(1) << 40);
    EXPECT_EQ(error(file, std::size_t(4) << 30), file.string() + ": is 1099511627776 bytes, more than the limit of this test");
}

// The size is not known: read up to the limit, a stream of exactly the limit is
// whole, one byte more is refused, and a stream that never ends is refused there.
TEST_F(ReadWholeFile, StreamIsReadUpToTheLimitAndNoFurther) {
    std::signal(SIGPIPE, SIG_IGN);  // a writer left behind gets EPIPE, not the end of the test
    const std::size_t limit = 200000;  // past the first buffer, so the buffer grows
    fs::path fifo = fifo_of(limit);
    EXPECT_EQ(read_whole_file(fifo, {limit, "the limit of this test"}), std::string(limit, 'x'));
    join();
    fifo = fifo_of(limit);
    EXPECT_EQ(read_whole_file(fifo, {limit, "the limit of this test"}, 64), std::string(limit, 'x') + std::string(64, '\0'));
    join();
    fifo = fifo_of(limit + 1);
    EXPECT_EQ(error(fifo, limit),
              fifo.string() + ": holds more than the limit of this test (its size was not known: read up to the limit)");
    join();
    EXPECT_EQ(error("/dev/zero", std::size_t(1) << 20),
              "/dev/zero: holds more than the limit of this test (its size was not known: read up to the limit)");
}

TEST_F(ReadWholeFile, UnreadableFilesSayWhy) {
    EXPECT_EQ(error(dir_ / "none", 10), (dir_ / "none").string() + ": cannot open: No such file or directory");
    EXPECT_EQ(error(dir_, 10), dir_.string() + ": cannot read: Is a directory");
}

}  // namespace

namespace {

// Edits as a typist makes them: a letter added, dropped, changed, or two swapped; case
// does not count.
TEST(EditDistance, CountsTypistsEdits) {
    EXPECT_EQ(cylcast::edit_distance("raduis", "radius"), 1u);  // a swap
    EXPECT_EQ(cylcast::edit_distance("colour", "color"), 1u);
    EXPECT_EQ(cylcast::edit_distance("Target", "target"), 0u);
    EXPECT_EQ(cylcast::edit_distance("", "abc"), 3u);
    EXPECT_EQ(cylcast::edit_distance("xyz", "eye"), 2u);
    EXPECT_EQ(cylcast::edit_distance("ca", "abc"), 3u);  // no letter is swapped twice
}

}  // namespace
