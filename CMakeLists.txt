cmake_minimum_required(VERSION 3.22)
project(polychrome VERSION 0.1.0 LANGUAGES C CXX)
include(GNUInstallDirs)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(POLYCHROME_WERROR "Treat warnings as errors" OFF)
option(POLYCHROME_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(POLYCHROME_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(POLYCHROME_TESTS "Build the tests" ON)
option(POLYCHROME_UNITY_TESTS "Compile each test stage as one translation unit (halves the tests' build time)" ON)
option(POLYCHROME_BENCH "Build the benchmark" ON)
option(POLYCHROME_SERVER "Build the HTTP server (polychrome serve)" ON)
option(POLYCHROME_RENDER "Build offscreen rendering (polychrome render, OSMesa)" ON)
option(POLYCHROME_PYTHON "Build the Python module (pybind11) into build/python" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# ---------------------------------------------------------------- dependencies
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(fmt REQUIRED CONFIG)
find_package(TBB REQUIRED CONFIG)
find_package(nanoflann REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(ZLIB REQUIRED)  # the 3MF writer's zip (deflate, crc32)
find_package(meshoptimizer REQUIRED CONFIG)  # src/multires: the proxy's simplification
find_package(Boost 1.74 REQUIRED)  # header-only: Boost.Graph's max-flow (propagation/label_refinement)

# Debian's SuiteSparse 5.12 ships no CMake config: find CHOLMOD and UMFPACK by hand.
find_path(SUITESPARSE_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
foreach(lib cholmod umfpack amd camd colamd ccolamd suitesparseconfig)
  find_library(SUITESPARSE_${lib}_LIBRARY NAMES ${lib} REQUIRED)
  list(APPEND SUITESPARSE_LIBRARIES ${SUITESPARSE_${lib}_LIBRARY})
endforeach()
add_library(polychrome_suitesparse INTERFACE)
target_include_directories(polychrome_suitesparse SYSTEM INTERFACE ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(polychrome_suitesparse INTERFACE ${SUITESPARSE_LIBRARIES})
# METIS, called directly for large meshes' fill-reducing orders (src/numerics/metis_ordering);
# CHOLMOD already links its library, the header comes with Debian's libmetis-dev.
find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY NAMES metis REQUIRED)
target_include_directories(polychrome_suitesparse SYSTEM INTERFACE ${METIS_INCLUDE_DIR})
target_link_libraries(polychrome_suitesparse INTERFACE ${METIS_LIBRARY})

# ---------------------------------------------------------------- warnings / sanitizers
add_library(polychrome_flags INTERFACE)
target_compile_options(polychrome_flags INTERFACE -Wall -Wextra)
if(POLYCHROME_WERROR)
  target_compile_options(polychrome_flags INTERFACE -Werror)
endif()
if(POLYCHROME_SANITIZE)
  target_compile_options(polychrome_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(polychrome_flags INTERFACE -fsanitize=address,undefined)
endif()

# ---------------------------------------------------------------- core library
# One folder per pipeline stage: io → geometry → descriptors → field → propagation.
# Installed as libpolychrome.a with the exported target polychrome::polychrome (see "install"
# below); the warning and sanitizer flags stay private to this build.
file(GLOB_RECURSE POLYCHROME_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(polychrome_core STATIC ${POLYCHROME_CORE_SOURCES})
add_library(polychrome::polychrome ALIAS polychrome_core)
set_target_properties(polychrome_core PROPERTIES
  OUTPUT_NAME polychrome EXPORT_NAME polychrome
  POSITION_INDEPENDENT_CODE ON)  # the Python module links it into a shared object
target_include_directories(polychrome_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(polychrome_core
  # The flags reach the project's own targets (tests, apps: a sanitized build links the
  # sanitizer runtime everywhere), never the installed target.
  PUBLIC Eigen3::Eigen $<BUILD_INTERFACE:polychrome_flags>
  PRIVATE $<BUILD_INTERFACE:polychrome_suitesparse>
          nlohmann_json::nlohmann_json fmt::fmt TBB::tbb nanoflann::nanoflann Threads::Threads ZLIB::ZLIB meshoptimizer::meshoptimizer
          $<BUILD_INTERFACE:Boost::headers>  # header-only, used in the .cpp: not a dependency of the installed library
  # In the installed package SuiteSparse comes from polychromeConfig.cmake's own search.
  INTERFACE $<INSTALL_INTERFACE:$<LINK_ONLY:polychrome::suitesparse>>)
target_compile_definitions(polychrome_core PUBLIC EIGEN_MPL2_ONLY)

# ---------------------------------------------------------------- offscreen rendering
if(POLYCHROME_RENDER)
  pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
  find_package(PNG)
  if(OSMESA_FOUND AND PNG_FOUND)
    file(GLOB POLYCHROME_RENDER_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/render/*.cpp)
    if(POLYCHROME_RENDER_SOURCES)
      add_library(polychrome_render STATIC ${POLYCHROME_RENDER_SOURCES})
      target_include_directories(polychrome_render PUBLIC ${PROJECT_SOURCE_DIR}/render)
      target_link_libraries(polychrome_render PUBLIC polychrome_core PRIVATE PkgConfig::OSMESA PNG::PNG)
    endif()
  else()
    message(STATUS "polychrome: OSMesa or libpng missing, 'polychrome render' disabled")
    set(POLYCHROME_RENDER OFF)
  endif()
endif()

# ---------------------------------------------------------------- HTTP server
if(POLYCHROME_SERVER)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  file(GLOB POLYCHROME_SERVER_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/server/*.cpp)
  if(POLYCHROME_SERVER_SOURCES)
    add_library(polychrome_server STATIC ${POLYCHROME_SERVER_SOURCES})
    target_include_directories(polychrome_server PUBLIC ${PROJECT_SOURCE_DIR}/server)
    target_link_libraries(polychrome_server PUBLIC polychrome_core
      PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
  endif()
endif()

# ---------------------------------------------------------------- the CLI
file(GLOB POLYCHROME_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/polychrome/*.cpp)
add_executable(polychrome ${POLYCHROME_APP_SOURCES})
target_link_libraries(polychrome PRIVATE polychrome_core CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
if(TARGET polychrome_server)
  target_link_libraries(polychrome PRIVATE polychrome_server)
  target_compile_definitions(polychrome PRIVATE POLYCHROME_HAVE_SERVER=1)
endif()
if(TARGET polychrome_render)
  target_link_libraries(polychrome PRIVATE polychrome_render)
  target_compile_definitions(polychrome PRIVATE POLYCHROME_HAVE_RENDER=1)
endif()
set_target_properties(polychrome PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# No source path is compiled in: the executable finds the web app and the demo scribbles
# relative to itself, in <bin>/web and <bin>/demo (here: links into the source tree) or in
# <bin>/../share/polychrome/{web,demo} (installed).
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/web/dist ${PROJECT_BINARY_DIR}/web SYMBOLIC)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/demo ${PROJECT_BINARY_DIR}/demo SYMBOLIC)

# ---------------------------------------------------------------- tests, bench, fuzz
if(POLYCHROME_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(POLYCHROME_BENCH AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(POLYCHROME_FUZZ)
  add_subdirectory(fuzz)
endif()

# ---------------------------------------------------------------- the browser app
# Bundles web/src with esbuild into web/dist (what `polychrome serve` serves) when the npm
# packages are installed (scripts/install-deps runs npm install in web/).
find_program(NODE_PROGRAM node)
if(NODE_PROGRAM AND EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/esbuild)
  file(GLOB POLYCHROME_WEB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/web/src/*)
  add_custom_command(OUTPUT ${PROJECT_SOURCE_DIR}/web/dist/index.html
    COMMAND ${NODE_PROGRAM} build.mjs
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web
    DEPENDS ${POLYCHROME_WEB_SOURCES} ${PROJECT_SOURCE_DIR}/web/build.mjs
    COMMENT "Bundling the browser app into web/dist")
  add_custom_target(polychrome_web ALL DEPENDS ${PROJECT_SOURCE_DIR}/web/dist/index.html)
else()
  message(STATUS "polychrome: web/node_modules missing (run scripts/install-deps): the browser app is not bundled")
endif()

# ---------------------------------------------------------------- Python module
if(POLYCHROME_PYTHON)
  # Debian's interpreter (its numpy, pybind11 and pytest), not one earlier in PATH (pyenv).
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "polychrome: python3-dev or python3-pybind11 missing (scripts/install-deps): no Python module")
    set(POLYCHROME_PYTHON OFF)
  endif()
endif()

# ---------------------------------------------------------------- install
#   cmake --install build --prefix P
# P/include/polychrome, P/lib/libpolychrome.a, P/lib/cmake/polychrome (find_package(polychrome)),
# P/bin/polychrome, P/share/polychrome/{web,demo}, and the Python module (see python/).
include(CMakePackageConfigHelpers)
set(POLYCHROME_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/polychrome)
install(TARGETS polychrome_core EXPORT polychromeTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/polychrome DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT polychromeTargets NAMESPACE polychrome:: DESTINATION ${POLYCHROME_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/polychromeConfig.cmake.in
  ${PROJECT_BINARY_DIR}/polychromeConfig.cmake INSTALL_DESTINATION ${POLYCHROME_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/polychromeConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/polychromeConfig.cmake ${PROJECT_BINARY_DIR}/polychromeConfigVersion.cmake
  DESTINATION ${POLYCHROME_CMAKE_DIR})
install(TARGETS polychrome RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/demo/ DESTINATION ${CMAKE_INSTALL_DATADIR}/polychrome/demo)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/dist/ DESTINATION ${CMAKE_INSTALL_DATADIR}/polychrome/web OPTIONAL)
