# libFuzzer targets, one per parser (docs/robustness.md). Built only with MAMM_FUZZ=ON and clang:
#   cmake --preset fuzz && cmake --build --preset fuzz --target mamm_fuzz
# or scripts/fuzz.sh. With MAMM_FUZZ on, the whole project is compiled with coverage
# instrumentation (-fsanitize=fuzzer-no-link) and ASan + UBSan, so the parsers the targets call are
# instrumented; every other binary of the build still works as usual (the ASan runtime provides the
# coverage callbacks).
option(MAMM_FUZZ "Build the libFuzzer targets under fuzz/ (needs clang)" OFF)
if(NOT MAMM_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "mamm: MAMM_FUZZ needs clang (libFuzzer); configure with "
                      "-DCMAKE_CXX_COMPILER=clang++ or use `cmake --preset fuzz`")
endif()

target_compile_options(mamm_flags INTERFACE -fsanitize=fuzzer-no-link -fno-omit-frame-pointer -g)
if(NOT MAMM_SANITIZE)
  target_compile_options(mamm_flags INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  target_link_options(mamm_flags INTERFACE -fsanitize=address,undefined)
endif()

set(MAMM_FUZZ_TARGETS "" CACHE INTERNAL "The fuzz targets (tests/robustness runs each)")
set(targets)

# mamm_fuzz_target(<name> RUNS <n> DEPS ...): fuzz_<name> from fuzz_<name>.cpp, seeds in corpus/<name>/;
# RUNS is how many executions its CTest case runs (mamm_add_fuzz_tests below).
function(mamm_fuzz_target name)
  cmake_parse_arguments(ARG "" "RUNS" "DEPS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS} mamm_flags)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(targets ${targets} ${name} PARENT_SCOPE)
  set(MAMM_FUZZ_RUNS_${name} ${ARG_RUNS} CACHE INTERNAL "Executions of the fuzz.${name}.run CTest case")
endfunction()

# RUNS: about 20 s of each target on the 2-core CI machine, two targets at a time (measured on
# 540937c, docs/robustness.md); a count, not a time, so that every machine runs the same inputs.
mamm_fuzz_target(bvh RUNS 200000 DEPS mamm::io mamm::motion)
mamm_fuzz_target(wave RUNS 150000 DEPS mamm::control)
mamm_fuzz_target(labels RUNS 400 DEPS mamm::control)
mamm_fuzz_target(matrix RUNS 250000 DEPS mamm::control)
mamm_fuzz_target(sketch RUNS 120000 DEPS mamm::control)
mamm_fuzz_target(keyframes RUNS 80000 DEPS mamm::control)
mamm_fuzz_target(library_cache RUNS 100000 DEPS mamm::pipeline)
if(MAMM_AUDIO_ENABLED)
  mamm_fuzz_target(audio RUNS 20000 DEPS mamm::control)
else()
  message(STATUS "mamm: fuzz_audio off (audio controls are off)")
endif()
if(TARGET mamm_studio_core)  # add_subdirectory(fuzz) comes after apps/studio
  mamm_fuzz_target(studio_request RUNS 80000 DEPS mamm_studio_core)
  target_compile_definitions(fuzz_studio_request PRIVATE MAMM_REPO_DATA="${PROJECT_SOURCE_DIR}/data")
else()
  message(STATUS "mamm: fuzz_studio_request off (the studio is off)")
endif()

set(MAMM_FUZZ_TARGETS ${targets} CACHE INTERNAL "The fuzz targets (tests/robustness runs each)")
list(TRANSFORM targets PREPEND fuzz_ OUTPUT_VARIABLE executables)
add_custom_target(mamm_fuzz DEPENDS ${executables})

# The CTest cases of every target (label "fuzz"; tests/robustness/CMakeLists.txt calls this once
# testing is enabled). Both are deterministic, so CI's result cannot depend on luck or speed:
#   fuzz.TARGET.replay  every seed (corpus/TARGET) and regression input (regressions/TARGET) once
#   fuzz.TARGET.run     MAMM_FUZZ_RUNS_TARGET executions from -seed=MAMM_FUZZ_TEST_SEED, starting
#                       from those inputs, new inputs into an emptied build-tree folder
# fuzz/ctest_fuzz.sh runs each and prints one line with the executions and the seed.
set(MAMM_FUZZ_TEST_SEED 1 CACHE STRING "libFuzzer -seed of the fuzz.TARGET.run CTest cases")
function(mamm_add_fuzz_tests)
  set(script ${PROJECT_SOURCE_DIR}/fuzz/ctest_fuzz.sh)
  foreach(t IN LISTS MAMM_FUZZ_TARGETS)
    set(work ${PROJECT_BINARY_DIR}/fuzz/ctest/${t})
    set(flags -timeout=10 -rss_limit_mb=2048)
    if(EXISTS ${PROJECT_SOURCE_DIR}/fuzz/dict/${t}.dict)
      list(APPEND flags -dict=${PROJECT_SOURCE_DIR}/fuzz/dict/${t}.dict)
    endif()
    set(dirs ${PROJECT_SOURCE_DIR}/fuzz/corpus/${t})
    if(EXISTS ${PROJECT_SOURCE_DIR}/fuzz/regressions/${t})
      list(APPEND dirs ${PROJECT_SOURCE_DIR}/fuzz/regressions/${t})
    endif()
    add_test(NAME fuzz.${t}.replay COMMAND bash ${script} replay $<TARGET_FILE:fuzz_${t}> ${work} ${dirs} -- ${flags})
    # -use_cmp=0: libFuzzer's compare-guided mutations insert values the code compared, and those
    # include heap and stack addresses (ASLR) and the scratch file's process id, so with them two
    # runs from the same seed differ. Without them the same seed runs the same inputs every time.
    add_test(NAME fuzz.${t}.run COMMAND bash ${script} run $<TARGET_FILE:fuzz_${t}> ${work} ${MAMM_FUZZ_TEST_SEED}
                                        ${MAMM_FUZZ_RUNS_${t}} ${dirs} -- ${flags} -use_cmp=0)
    # The runs take about 20 s on CI; the margin is the one the time-based cases had (120 s).
    set_tests_properties(fuzz.${t}.replay fuzz.${t}.run PROPERTIES LABELS fuzz TIMEOUT 140)
  endforeach()
endfunction()
