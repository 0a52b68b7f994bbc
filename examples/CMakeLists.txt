# polychrome's examples, built against an installed polychrome (never the build tree):
#   cmake --install build --prefix /tmp/pc
#   cmake -S examples -B /tmp/pc-examples -DCMAKE_PREFIX_PATH=/tmp/pc && cmake --build /tmp/pc-examples
cmake_minimum_required(VERSION 3.22)
project(polychrome_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(polychrome CONFIG REQUIRED)

add_executable(colorize colorize.cpp)
target_link_libraries(colorize PRIVATE polychrome::polychrome)

add_executable(session session.cpp)
target_link_libraries(session PRIVATE polychrome::polychrome)
