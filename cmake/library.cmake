# The renderer as a library. cylcast_api (static) is what the command line, the tests
# and the Python module link; libcylcast.so holds the same, is installed with the
# headers of include/cylcast/ and a CMake package, and exports only the public API:
# its dependencies (simdjson, gemmi, volk, glm, libdeflate...) stay hidden inside it,
# so a program that uses it needs none of their headers, packages or config files,
# and may use other versions of them itself.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# With the session and the scene split, the layers that call the API's own functions
# (image names, its exceptions): cylcast_core below them calls nothing of the API's.
add_library(cylcast_api_objects OBJECT src/api/scene.cpp src/api/cylinder_arrays.cpp src/api/session.cpp
                                       src/api/images.cpp src/api/tools.cpp src/api/version.cpp
                                       src/api/distributed.cpp
                                       src/split/share.cpp src/split/split_renderer.cpp
                                       src/session/backends.cpp src/session/images.cpp src/session/session.cpp
                                       src/session/objects.cpp)
set_source_files_properties(src/api/version.cpp PROPERTIES COMPILE_DEFINITIONS CYLCAST_VERSION="${PROJECT_VERSION}")
target_link_libraries(cylcast_api_objects PUBLIC cylcast_core)
set_target_properties(cylcast_api_objects PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                                     VISIBILITY_INLINES_HIDDEN ON)
add_library(cylcast_api STATIC $<TARGET_OBJECTS:cylcast_api_objects>)
target_link_libraries(cylcast_api PUBLIC cylcast_core)

add_library(cylcast_shared SHARED $<TARGET_OBJECTS:cylcast_api_objects>)
add_library(cylcast::cylcast ALIAS cylcast_shared)
target_link_libraries(cylcast_shared PRIVATE cylcast_core)
target_link_options(cylcast_shared PRIVATE -Wl,--no-undefined)
target_include_directories(cylcast_shared INTERFACE $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                                                    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(cylcast_shared INTERFACE cxx_std_20)
set_target_properties(cylcast_shared PROPERTIES OUTPUT_NAME cylcast EXPORT_NAME cylcast LINKER_LANGUAGE CXX
                                                VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

set(package_dir ${CMAKE_INSTALL_LIBDIR}/cmake/cylcast)
install(TARGETS cylcast_shared EXPORT cylcastTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/cylcast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT cylcastTargets NAMESPACE cylcast:: DESTINATION ${package_dir})
configure_package_config_file(cmake/cylcastConfig.cmake.in ${CMAKE_BINARY_DIR}/cylcastConfig.cmake
                              INSTALL_DESTINATION ${package_dir})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cylcastConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cylcastConfig.cmake ${CMAKE_BINARY_DIR}/cylcastConfigVersion.cmake
        DESTINATION ${package_dir})
