# libFuzzer targets for the input boundary: the mesh readers and the scribble parser.
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DPOLYCHROME_FUZZ=ON \
#     -DPOLYCHROME_SERVER=OFF -DPOLYCHROME_RENDER=OFF -DPOLYCHROME_TESTS=OFF -DPOLYCHROME_BENCH=OFF
#   fuzz/run-all.sh SECONDS      (builds, then runs every target; non-zero on any crash)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POLYCHROME_FUZZ needs clang: configure a fresh build dir with CC=clang CXX=clang++")
endif()

# The code under test, compiled again with coverage instrumentation and the sanitizers.
file(GLOB POLYCHROME_FUZZ_LIB_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/src/io/*.cpp ${PROJECT_SOURCE_DIR}/src/core/*.cpp ${PROJECT_SOURCE_DIR}/src/scribbles/*.cpp)
set(POLYCHROME_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
  -fno-omit-frame-pointer -g)
add_library(polychrome_fuzz_core STATIC ${POLYCHROME_FUZZ_LIB_SOURCES})
target_include_directories(polychrome_fuzz_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(polychrome_fuzz_core PUBLIC EIGEN_MPL2_ONLY)
target_compile_options(polychrome_fuzz_core PUBLIC ${POLYCHROME_FUZZ_FLAGS})
target_link_options(polychrome_fuzz_core PUBLIC -fsanitize=address,undefined)
target_link_libraries(polychrome_fuzz_core
  PUBLIC Eigen3::Eigen polychrome_flags
  PRIVATE polychrome_suitesparse nlohmann_json::nlohmann_json fmt::fmt TBB::tbb nanoflann::nanoflann Threads::Threads ZLIB::ZLIB)

foreach(target fuzz_obj fuzz_ply fuzz_off fuzz_stl fuzz_gltf fuzz_scribbles)
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp)
  target_link_libraries(${target} PRIVATE polychrome_fuzz_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
