// main() of every test binary. Tests render with lavapipe and the Khronos validation
// layer, whatever GPU the machine has: that is where cylcast promises bit-identical
// CPU and GPU images.
#include <gtest/gtest.h>

#include <cstdlib>

int main(int argc, char **argv) {
    setenv("VK_DRIVER_FILES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 1);
    setenv("CYLCAST_VALIDATE", "1", 1);
    ::testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
