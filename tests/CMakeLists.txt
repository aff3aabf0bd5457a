find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per subsystem of src/; test_main.cpp sets up lavapipe and validation,
# cli_test runs the cylcast binary on the scenes of the source tree.
foreach(name kernel scene accel image render cpu vulkan vk_context cli util import import_molecule framing lighting outline)
  add_executable(${name}_test ${name}_test.cpp test_main.cpp)
  target_link_libraries(${name}_test PRIVATE cylcast_core GTest::gtest)
  target_compile_definitions(${name}_test PRIVATE CYLCAST_BINARY="$<TARGET_FILE:cylcast>"
                                                  CYLCAST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(${name}_test cylcast)
  gtest_discover_tests(${name}_test TEST_FILTER "-*LargestScene*" PROPERTIES TIMEOUT 600 DISCOVERY_TIMEOUT 60)
endforeach()

# Tests of the largest scenes take gigabytes: alone, and not in the sanitized run.
gtest_discover_tests(vulkan_test TEST_FILTER "*LargestScene*" TEST_SUFFIX ".large" DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 900 LABELS large RUN_SERIAL TRUE)
