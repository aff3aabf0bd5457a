// main() of every test binary. Tests render with lavapipe and the Khronos validation
// layer, whatever GPU the machine has: that is where cylcast promises bit-identical
// CPU and GPU images.
#include <gtest/gtest.h>
#include <sys/utsname.h>

#include <cstdlib>
#include <string>

int main(int argc, char **argv) {
    // Debian names lavapipe's manifest after the architecture: lvp_icd.x86_64.json,
    // lvp_icd.aarch64.json, ...
    utsname machine{};
    uname(&machine);
    std::string lavapipe = std::string("/usr/share/vulkan/icd.d/lvp_icd.") + machine.machine + ".json";
    setenv("VK_DRIVER_FILES", lavapipe.c_str(), 1);
    setenv("CYLCAST_VALIDATE", "1", 1);
    ::testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
