find_package(GTest REQUIRED CONFIG)
include(GoogleTest)

# Where the shared test data lives (../shared/data beside the checkout); tests that need it
# skip, saying so, when it is absent.
get_filename_component(POLYCHROME_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)

add_library(polychrome_testing STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp)
target_include_directories(polychrome_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(polychrome_testing PUBLIC polychrome_core GTest::gtest)
target_compile_definitions(polychrome_testing PUBLIC
  POLYCHROME_SHARED_DIR="${POLYCHROME_SHARED_DIR}"
  POLYCHROME_BINARY="$<TARGET_FILE:polychrome>"
  POLYCHROME_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Files kept out of their stage's unity translation unit: their fixtures' names (the plate's
# sizes, the JSON type, the stroke helper) are those of a neighbour with different values.
set_source_files_properties(
  ${CMAKE_CURRENT_SOURCE_DIR}/propagation/valley_gates_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/server/exports_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scribbles/stroke_triangles_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/numerics/metis_ordering_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/numerics/geometric_dissection_test.cpp
  PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# One test executable per pipeline stage (tests/<stage>/*.cpp mirrors src/<stage>/).
file(GLOB STAGES LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(stage ${STAGES})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${stage} AND NOT stage STREQUAL "support" AND NOT stage STREQUAL "browser")
    file(GLOB STAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*.cpp)
    if(stage STREQUAL "render" AND NOT TARGET polychrome_render)
      set(STAGE_SOURCES "")  # OSMesa or libpng missing: no renderer to test
    endif()
    if(STAGE_SOURCES)
      add_executable(test_${stage} ${STAGE_SOURCES})
      # One translation unit per stage (POLYCHROME_UNITY_TESTS): gtest and Eigen are parsed once,
      # a third of the compile time of separate files. A file whose helpers share names with a
      # neighbour's (different fixtures) stays on its own. The fixtures in anonymous namespaces
      # would warn under -Wsubobject-linkage once included into the unity file.
      set_target_properties(test_${stage} PROPERTIES UNITY_BUILD ${POLYCHROME_UNITY_TESTS} UNITY_BUILD_BATCH_SIZE 0)
      target_compile_options(test_${stage} PRIVATE -Wno-subobject-linkage)
      target_link_libraries(test_${stage} PRIVATE polychrome_testing GTest::gtest_main nlohmann_json::nlohmann_json)
      if(stage STREQUAL "cli")
        add_dependencies(test_${stage} polychrome)
      endif()
      if(stage STREQUAL "numerics")  # the internal numerics (src/numerics) against CHOLMOD
        target_link_libraries(test_${stage} PRIVATE polychrome_suitesparse TBB::tbb)
      endif()
      if(stage STREQUAL "render")
        target_link_libraries(test_${stage} PRIVATE polychrome_render)
        add_dependencies(test_${stage} polychrome)
      endif()
      if(stage STREQUAL "server" AND TARGET polychrome_server)
        target_link_libraries(test_${stage} PRIVATE polychrome_server)
        pkg_check_modules(HTTPLIB_T REQUIRED IMPORTED_TARGET cpp-httplib)
        target_link_libraries(test_${stage} PRIVATE PkgConfig::HTTPLIB_T)
        add_dependencies(test_${stage} polychrome)  # proxy_session_test compares with `colorize --proxy`
      endif()
      gtest_discover_tests(test_${stage} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${stage})
    endif()
  endif()
endforeach()
