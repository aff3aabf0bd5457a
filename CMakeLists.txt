cmake_minimum_required(VERSION 3.25)
project(cylcast VERSION 1.0.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# lavapipe neither contracts a*b+c into a fused multiply-add nor reassociates, so the
# CPU backend, built the same way, computes the very same floats as the shader.
# {VK_STRUCTURE_TYPE_...} zero-fills the other members on purpose, hence -Wno-missing-field-initializers.
add_compile_options(-ffp-contract=off -fno-fast-math -Wall -Wextra -Wpedantic -Wno-missing-field-initializers)

# scripts/test-sanitized.sh builds with this in build-asan/ and runs the whole suite
# there: every binary, spirv_embed (run by the build itself) included, is checked.
option(CYLCAST_SANITIZE "Build with AddressSanitizer, LeakSanitizer and UBSan (gcc)" OFF)
if(CYLCAST_SANITIZE)
  # float-cast-overflow (a float out of an integer's range converted to it) is not in
  # gcc's "undefined", as it is in clang's, which the fuzzers build with.
  set(sanitize_flags -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${sanitize_flags})
  add_link_options(${sanitize_flags})
endif()
# ThreadSanitizer, which cannot be combined with ASan: scripts/test-sanitized.sh
# builds only the test binaries of the concurrency tests with it, in build-tsan/.
option(CYLCAST_SANITIZE_THREAD "Build with ThreadSanitizer (gcc)" OFF)
if(CYLCAST_SANITIZE_THREAD)
  if(CYLCAST_SANITIZE)
    message(FATAL_ERROR "CYLCAST_SANITIZE and CYLCAST_SANITIZE_THREAD exclude each other")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(simdjson 3.0 REQUIRED)
# gemmi (Debian's gemmi-dev, header-only, with tao-pegtl-dev) reads PDB and mmCIF; zlib gunzips them.
find_path(GEMMI_INCLUDE_DIR gemmi/mmread.hpp REQUIRED)
find_path(PEGTL_INCLUDE_DIR tao/pegtl.hpp REQUIRED)
find_package(ZLIB REQUIRED)
# Highway (libhwy-dev) compiles the CPU's wide walk for each SIMD target and picks one
# at run time (cpu/wide_walk.cpp).
find_package(hwy REQUIRED)

# The path from scene bytes to the device layout and its BVH: all that the fuzz target needs.
set(scene_sources src/scene/scene_file.cpp src/scene/json_diagnosis.cpp src/scene/framing.cpp src/scene/materials.cpp
                  src/util/read_file.cpp
                  src/import/fields.cpp src/import/swc.cpp src/import/csv.cpp src/import/formats.cpp
                  src/render/frame_setup.cpp src/render/shape_setup.cpp src/accel/bvh_builder.cpp src/accel/wide_bvh.cpp
                  src/util/huge_pages.cpp src/import/molecule.cpp src/import/crystal.cpp src/import/elements.cpp
                  src/scene/scene_writer.cpp src/util/output_file.cpp
                  src/scene/hdf5_table.cpp src/import/hdf5.cpp
                  src/import/byte_source.cpp src/import/streamlines.cpp src/import/tck.cpp src/import/trk.cpp)
# gemmi 0.5.7's cifdoc.hpp keeps a std::vector of a type not yet complete, which clang 14
# with libstdc++ 12 refuses in C++20 (constexpr vector); the files that include gemmi
# (molecule.cpp, crystal.cpp) are C++17 (the later -std wins), for gcc and the clang fuzz
# build alike. gemmi hashes
# residue numbers, negative ones too (-1 is common), by a left shift: undefined before
# C++20, two's complement in C++20 and in gcc and clang alike, so the sanitizers are
# told not to stop there.
# gemmi's number readers (atox.hpp) let a long run of digits overflow an int, which
# the fuzzer finds: -fwrapv makes that wrap, defined, in the files that include them.
set_source_files_properties(src/import/molecule.cpp src/import/crystal.cpp PROPERTIES COMPILE_OPTIONS
                            "-std=c++17;-fwrapv;-fno-sanitize=shift-base,signed-integer-overflow")
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# libhdf5-dev (serial, 1.10) reads and writes the HDF5 cylinder table (import/hdf5.h).
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)
option(CYLCAST_FUZZ "Build only the libFuzzer targets of the scene loader, the HDF5 table and the image readers (with clang; no Vulkan)" OFF)
if(CYLCAST_FUZZ)
  set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  # The loader's targets: bytes through the readers of scene_sources.
  foreach(target scene_fuzz hdf5_fuzz)
    add_executable(${target} tests/fuzz/${target}.cpp ${scene_sources})
    target_include_directories(${target} PRIVATE src include)
    target_include_directories(${target} SYSTEM PRIVATE ${GEMMI_INCLUDE_DIR} ${PEGTL_INCLUDE_DIR})
    target_compile_options(${target} PRIVATE ${sanitizers} -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE ${sanitizers})
    target_link_libraries(${target} PRIVATE glm::glm nlohmann_json::nlohmann_json simdjson::simdjson ZLIB::ZLIB
                                            PkgConfig::HDF5 Threads::Threads)
  endforeach()
  # The PNG and PFM readers of `diff` (image/image_file.cpp), stb's PNG decoder within.
  add_executable(image_fuzz tests/fuzz/image_fuzz.cpp src/image/image_file.cpp src/image/image.cpp
                            src/util/output_file.cpp src/util/read_file.cpp src/util/huge_pages.cpp)
  target_include_directories(image_fuzz PRIVATE src include)
  target_compile_options(image_fuzz PRIVATE ${sanitizers} -fno-omit-frame-pointer)
  target_link_options(image_fuzz PRIVATE ${sanitizers})
  target_link_libraries(image_fuzz PRIVATE glm::glm PkgConfig::STB PkgConfig::DEFLATE Threads::Threads)
  return()
endif()

find_package(Vulkan REQUIRED COMPONENTS glslangValidator)
# volk (libvulkan-volk-dev) loads libvulkan at run time instead of linking it, so a
# machine without the Vulkan loader still runs cylcast: --backend auto renders on the CPU.
find_path(VOLK_INCLUDE_DIR volk.h REQUIRED)
find_package(CLI11 REQUIRED)

# --- Shaders: compiled at build time, every float operation made exact, embedded --
add_executable(spirv_embed shaders/spirv_embed.cpp)
find_program(SPIRV_OPT spirv-opt REQUIRED)
# Two builds of the one shader text, each embedded: render_comp, the figure's features
# behind a specialization constant, and render_plain_comp, without them and with the
# dead code taken out by spirv-opt before it ships (constant propagation, dead
# branches, code and functions: no pass that rewrites arithmetic). lavapipe inlines
# and optimizes all of a module at every pipeline creation, dead code included: the
# plain scene's pipeline takes 124-148 ms to create against 176-187 ms.
function(cylcast_shader name)
  cmake_parse_arguments(SHADER "STRIP_DEAD_CODE" "" "DEFINES" ${ARGN})
  set(generated ${CMAKE_BINARY_DIR}/generated)
  set(spv ${generated}/${name}.spv)
  set(header ${generated}/${name}_spv.h)
  set(strip_dead_code)
  if(SHADER_STRIP_DEAD_CODE)
    set(strip_dead_code COMMAND ${SPIRV_OPT} --fold-spec-const-op-composite --ccp --eliminate-dead-branches
        --eliminate-dead-code-aggressive --eliminate-dead-functions --merge-blocks --eliminate-dead-branches
        --eliminate-dead-code-aggressive --eliminate-dead-functions ${spv} -o ${spv})
  endif()
  add_custom_command(
    OUTPUT ${spv}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${generated}
    COMMAND Vulkan::glslangValidator --quiet --target-env vulkan1.1 -I${CMAKE_SOURCE_DIR}/src ${SHADER_DEFINES}
            --depfile ${spv}.d -o ${spv} ${CMAKE_SOURCE_DIR}/shaders/render.comp
    ${strip_dead_code}
    DEPENDS ${CMAKE_SOURCE_DIR}/shaders/render.comp
    DEPFILE ${spv}.d
    COMMENT "Compiling shaders/render.comp to SPIR-V (${name})")
  add_custom_command(
    OUTPUT ${header}
    COMMAND spirv_embed ${spv} ${header} ${name}_spv
    DEPENDS spirv_embed ${spv}
    COMMENT "Embedding the SPIR-V, NoContraction on every float operation (${name})")
  set_property(GLOBAL APPEND PROPERTY cylcast_shader_headers ${header})
endfunction()
cylcast_shader(render_comp)
cylcast_shader(render_plain_comp DEFINES -DPLAIN_FIGURE STRIP_DEAD_CODE)
get_property(shader_headers GLOBAL PROPERTY cylcast_shader_headers)
add_custom_target(shaders DEPENDS ${shader_headers})

# --- The renderer: everything below the public API -------------------------------
# The folders are layers that only point down (scripts/check-layers.py says which):
# file -> scene -> BVH -> backend -> frame -> image -> file; the session and the scene
# split over them go with the API (cmake/library.cmake).
add_library(cylcast_core STATIC
  ${scene_sources}
  src/frame/frame.cpp
  src/render/backends.cpp
  src/render/resource_limits.cpp
  src/render/work_profile.cpp
  src/cpu/cpu_renderer.cpp
  src/cpu/wide_walk.cpp
  src/vulkan/volk.cpp
  src/vulkan/vk_check.cpp
  src/vulkan/vk_context.cpp
  src/vulkan/vulkan_renderer.cpp
  src/image/image.cpp
  src/image/image_file.cpp
  src/import/import.cpp
  src/scene/warnings.cpp
  src/image/image_diff.cpp
  src/image/frame_compare.cpp
  src/image/outline.cpp)
add_dependencies(cylcast_core shaders)
target_include_directories(cylcast_core PUBLIC src PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_include_directories(cylcast_core SYSTEM PUBLIC ${VOLK_INCLUDE_DIR} PRIVATE ${GEMMI_INCLUDE_DIR} ${PEGTL_INCLUDE_DIR})
# No Vulkan prototypes anywhere: every vk* name is volk's function pointer.
target_compile_definitions(cylcast_core PUBLIC VK_NO_PROTOTYPES)
target_link_libraries(cylcast_core PUBLIC glm::glm Vulkan::Headers nlohmann_json::nlohmann_json
                                          PkgConfig::STB PkgConfig::HDF5 Threads::Threads ${CMAKE_DL_LIBS} PRIVATE simdjson::simdjson PkgConfig::DEFLATE ZLIB::ZLIB hwy::hwy)
# Position-independent and hidden, so that the shared libcylcast.so below can hold it
# and export only the public API.
set_target_properties(cylcast_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                              VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(cylcast_core PUBLIC ${CMAKE_SOURCE_DIR}/include)

# --- The public API (include/cylcast/, src/api/) ----------------------------------
include(cmake/library.cmake)

# The command line: a client of the public API alone, and the one user of CLI11.
add_executable(cylcast src/cli/main.cpp src/cli/commands.cpp src/cli/render_options.cpp src/cli/progress.cpp)
target_link_libraries(cylcast PRIVATE cylcast_api CLI11::CLI11)
install(TARGETS cylcast RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# cylcast-mpi (src/mpi/): `cylcast render` over MPI ranks, another client of the public
# API alone, with the command line's render flags (src/cli/render_options.cpp).
option(CYLCAST_MPI "Build cylcast-mpi, the MPI front end (Open MPI: libopenmpi-dev, openmpi-bin)" OFF)
if(CYLCAST_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  add_executable(cylcast-mpi src/mpi/main.cpp src/mpi/dealer.cpp src/mpi/exchange.cpp src/mpi/world.cpp
                             src/cli/render_options.cpp src/cli/progress.cpp)
  target_link_libraries(cylcast-mpi PRIVATE cylcast_api CLI11::CLI11 MPI::MPI_CXX)
  install(TARGETS cylcast-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

option(CYLCAST_PYTHON "Build the Python module (pybind11 and numpy; not with the sanitizers)" OFF)
if(CYLCAST_PYTHON AND (CYLCAST_SANITIZE OR CYLCAST_SANITIZE_THREAD))
  # A sanitizer's runtime must come first in a process, which a Python interpreter's is not.
  message(STATUS "CYLCAST_SANITIZE(_THREAD): the Python module is not built")
elseif(CYLCAST_PYTHON)
  add_subdirectory(python)
endif()

# The test programs, the benchmarks and bench/'s Embree peer are for working on cylcast
# (the README's test command turns them on); a user's build makes the command, the
# library and the Python module only, and needs none of googletest, Embree, gdb or clang.
option(CYLCAST_TESTS "Build the tests (googletest), the benchmarks and the Embree peer of bench/peers.py" OFF)
if(NOT CYLCAST_TESTS)
  return()
endif()

# The benchmarks measure the plain build; no test runs them, so the sanitized builds,
# which only run the tests, leave them out (CI's minutes).
if(NOT CYLCAST_SANITIZE AND NOT CYLCAST_SANITIZE_THREAD)
  add_executable(cylcast_bench bench/bench.cpp)
  target_link_libraries(cylcast_bench PRIVATE cylcast_core CLI11::CLI11)

  add_executable(cylcast_import_bench bench/import_bench.cpp)
  target_link_libraries(cylcast_import_bench PRIVATE cylcast_api)

  add_executable(cylcast_share_bench bench/share_bench.cpp)
  target_link_libraries(cylcast_share_bench PRIVATE cylcast_api)

  # The Embree 3 peer of bench/peers.py. Optional: cylcast itself does not need Embree,
  # so a machine without it still builds everything else.
  find_package(embree 3 QUIET)
  if(embree_FOUND)
    add_executable(embree_cylinders bench/embree_cylinders.cpp)
    target_link_libraries(embree_cylinders PRIVATE embree simdjson::simdjson PkgConfig::STB Threads::Threads)
  else()
    message(STATUS "embree 3 not found: bench/embree_cylinders.cpp is not built")
  endif()
endif()

# --- Tests -----------------------------------------------------------------------
include(CTest)
add_subdirectory(tests)
