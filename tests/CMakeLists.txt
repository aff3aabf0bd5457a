find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per subsystem of src/; test_main.cpp sets up lavapipe and validation,
# cli_test runs the cylcast binary on the scenes of the source tree.
foreach(name kernel shapes scene scene_keys cylinder_rules accel image render cpu vulkan vk_context cli util import import_molecule import_crystal import_tractogram framing lighting outline)
  add_executable(${name}_test ${name}_test.cpp test_main.cpp)
  target_link_libraries(${name}_test PRIVATE cylcast_core GTest::gtest)
  target_compile_definitions(${name}_test PRIVATE CYLCAST_BINARY="$<TARGET_FILE:cylcast>"
                                                  CYLCAST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(${name}_test cylcast)
  gtest_discover_tests(${name}_test TEST_FILTER "-*LargestScene*" PROPERTIES TIMEOUT 600 DISCOVERY_TIMEOUT 60)
endforeach()
# accel_test runs the CPU's walks on each SIMD target Highway compiled them for.
target_link_libraries(accel_test PRIVATE hwy::hwy)

# The command line's own text: src/cli/progress.cpp is compiled into the test, as into
# the executable, whichever library it may or may not be part of.
add_executable(progress_test progress_test.cpp ${CMAKE_SOURCE_DIR}/src/cli/progress.cpp test_main.cpp)
target_link_libraries(progress_test PRIVATE cylcast_api GTest::gtest)
gtest_discover_tests(progress_test PROPERTIES TIMEOUT 600 DISCOVERY_TIMEOUT 60)

# The public API, as the library's users call it.
foreach(name api session)
  add_executable(${name}_test ${name}_test.cpp test_main.cpp)
  target_link_libraries(${name}_test PRIVATE cylcast_api GTest::gtest)
  gtest_discover_tests(${name}_test PROPERTIES TIMEOUT 600 DISCOVERY_TIMEOUT 60)
endforeach()

# The scene split with ranks as threads: the public API and the split's own headers.
add_executable(split_test split_test.cpp test_main.cpp)
target_link_libraries(split_test PRIVATE cylcast_api GTest::gtest)
gtest_discover_tests(split_test PROPERTIES TIMEOUT 600 DISCOVERY_TIMEOUT 60)

# No Vulkan call in src/vulkan/ goes through volk's process-wide pointers.
add_test(NAME Source.VulkanCallsGoThroughTables
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/vulkan_calls_check.sh ${CMAKE_SOURCE_DIR})

# Tests of the largest scenes take gigabytes: alone, and not in the sanitized run.
gtest_discover_tests(vulkan_test TEST_FILTER "*LargestScene*" TEST_SUFFIX ".large" DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 900 LABELS large RUN_SERIAL TRUE)

# The installed package as another project uses it (not under the sanitizers: the
# example is built without them, and their runtime must come first in a program).
if(NOT CYLCAST_SANITIZE AND NOT CYLCAST_SANITIZE_THREAD)
  # With the Python module, the installed package is imported too.
  set(installed_python "")
  if(TARGET _cylcast)
    set(installed_python -DPYTHON=${Python3_EXECUTABLE} -DPYTHON_DIR=${CYLCAST_PYTHON_INSTALL_DIR})
  endif()
  add_test(NAME Library.CppExampleFromFreshInstall
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_example ${installed_python}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install_example.cmake)
  set_tests_properties(Library.CppExampleFromFreshInstall PROPERTIES TIMEOUT 600)
endif()

# The Python module's tests (python/tests), with the interpreter it was built for,
# the module of this build tree and the cylcast binary to compare with.
if(TARGET _cylcast)
  foreach(name arrays render interrupt tractograms notebook)
    add_test(NAME Python.${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/python/tests/test_${name}.py)
    set_tests_properties(Python.${name} PROPERTIES TIMEOUT 600 ENVIRONMENT
                         "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CYLCAST_BINARY=$<TARGET_FILE:cylcast>")
  endforeach()
endif()

# The folders of src/ are layers that only point down, the command line and the
# Python module use the public API alone, and no library links CLI11.
find_program(PYTHON3 python3 REQUIRED)
add_test(NAME Layers.IncludesPointDown COMMAND ${PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/check-layers.py)

# cylcast-mpi's splits against cylcast's bytes, and its faults (tests/mpi/), with
# Open MPI allowed to run as root here only, and ranks that yield when they wait (the
# oversubscribed ones share 2 cores).
if(CYLCAST_MPI)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)  # the Python module's, where it is built
  foreach(name exactness scene_split faults)
    add_test(NAME MPI.${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_${name}.py)
    set_tests_properties(MPI.${name} PROPERTIES TIMEOUT 600 ENVIRONMENT
                         "CYLCAST_BINARY=$<TARGET_FILE:cylcast>;CYLCAST_MPI_BINARY=$<TARGET_FILE:cylcast-mpi>;MPIEXEC=${MPIEXEC_EXECUTABLE};CYLCAST_VALIDATE=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_mpi_yield_when_idle=1")
  endforeach()
endif()
