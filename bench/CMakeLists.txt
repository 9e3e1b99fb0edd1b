# Benchmarks print figures (medians, ratios to the machine's measured GEMM rate); they never
# pass or fail on time. Run them by hand: build/release/bench/<name>.
function(mamm_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} mamm_flags)
  target_compile_definitions(${name} PRIVATE
    MAMM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data" MAMM_REPO_DATA="${PROJECT_SOURCE_DIR}/data")
endfunction()

mamm_add_bench(bench_bvh SOURCES bench_bvh.cpp DEPS mamm::io mamm::motion)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_fsugw.cpp)
  mamm_add_bench(bench_fsugw SOURCES bench_fsugw.cpp DEPS mamm::ot)
endif()
find_package(nlohmann_json 3 REQUIRED)
mamm_add_bench(bench_align SOURCES bench_align.cpp DEPS mamm::align mamm::io mamm::motion mamm::control nlohmann_json::nlohmann_json)
# bench_align also times the whole `mamm align` command, as a user runs it.
if(TARGET mamm)
  target_compile_definitions(bench_align PRIVATE MAMM_CLI="$<TARGET_FILE:mamm>")
  add_dependencies(bench_align mamm)
endif()
mamm_add_bench(bench_quality SOURCES bench_quality.cpp DEPS mamm::align mamm::io mamm::motion)
mamm_add_bench(bench_clean_motion SOURCES bench_clean_motion.cpp DEPS mamm::pipeline mamm::io mamm::motion mamm::control)
mamm_add_bench(bench_stream SOURCES bench_stream.cpp DEPS mamm::align mamm::io mamm::motion mamm::control)
# The library schedule against the dense fast one on one library (docs/libraries.md).
mamm_add_bench(bench_library SOURCES bench_library.cpp DEPS mamm::pipeline mamm::align mamm::control)
