# A program of its own that uses an installed cylcast:
#   cmake --install build --prefix /opt/cylcast
#   cmake -S examples/cpp -B helix-build -DCMAKE_PREFIX_PATH=/opt/cylcast && cmake --build helix-build
#   helix-build/helix helix.png
cmake_minimum_required(VERSION 3.25)
project(cylcast_helix LANGUAGES CXX)

find_package(cylcast 1.0 CONFIG REQUIRED)
add_executable(helix helix.cpp)
target_link_libraries(helix PRIVATE cylcast::cylcast)
