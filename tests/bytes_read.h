// What a test can ask of the kernel about its own process, to tell that something
// was not done, whatever the machine's speed.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <string>

// The bytes this process has read so far, by the kernel's count (rchar of
// /proc/self/io): a file refused unread leaves it almost where it was.
inline std::uint64_t bytes_read() {
    std::ifstream io("/proc/self/io");
    std::string key;
    std::uint64_t value = 0;
    while (io >> key >> value) {
        if (key == "rchar:") return value;
    }
    ADD_FAILURE() << "no rchar in /proc/self/io";
    return 0;
}
