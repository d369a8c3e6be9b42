# A project outside tagnav that uses the installed package (docs/python.md, "C++ package"):
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=/path/to/tagnav/prefix
#   cmake --build build-example && build-example/locate_drive tests/data/valid_small fusion-ekf
# CTest builds and runs it against a fresh install (test install.example_cpp).
cmake_minimum_required(VERSION 3.25)
project(tagnav_example_cpp LANGUAGES CXX)

find_package(tagnav 0.1 REQUIRED)

add_executable(locate_drive locate_drive.cpp)
target_link_libraries(locate_drive PRIVATE tagnav::tagnav)
