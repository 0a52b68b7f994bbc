get_filename_component(POLYCHROME_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)
add_executable(polychrome_bench table1.cpp)
target_link_libraries(polychrome_bench PRIVATE polychrome_core fmt::fmt)
target_compile_definitions(polychrome_bench PRIVATE POLYCHROME_SHARED_DIR="${POLYCHROME_SHARED_DIR}")
set_target_properties(polychrome_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
add_executable(polychrome_bench_proxy proxy_table.cpp)
target_link_libraries(polychrome_bench_proxy PRIVATE polychrome_core)
target_compile_definitions(polychrome_bench_proxy PRIVATE POLYCHROME_SHARED_DIR="${POLYCHROME_SHARED_DIR}")
set_target_properties(polychrome_bench_proxy PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
if(TARGET polychrome_server)  # the second table: strokes through the app's session
  target_link_libraries(polychrome_bench_proxy PRIVATE polychrome_server nlohmann_json::nlohmann_json)
  target_compile_definitions(polychrome_bench_proxy PRIVATE POLYCHROME_BENCH_SESSION)
endif()
# Fill-reducing orders compared (METIS through CHOLMOD, METIS_NodeND's settings,
# numerics/geometric_dissection).
add_executable(polychrome_bench_ordering ordering_table.cpp)
target_link_libraries(polychrome_bench_ordering PRIVATE polychrome_core polychrome_suitesparse)
target_compile_definitions(polychrome_bench_ordering PRIVATE POLYCHROME_SHARED_DIR="${POLYCHROME_SHARED_DIR}")
set_target_properties(polychrome_bench_ordering PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
