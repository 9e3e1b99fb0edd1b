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

# mamm_fuzz_target(<name> DEPS ...): fuzz_<name> from fuzz_<name>.cpp, seeds in corpus/<name>/.
function(mamm_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS} mamm_flags)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(targets ${targets} ${name} PARENT_SCOPE)
endfunction()

mamm_fuzz_target(bvh DEPS mamm::io mamm::motion)
mamm_fuzz_target(wave DEPS mamm::control)
mamm_fuzz_target(labels DEPS mamm::control)
mamm_fuzz_target(matrix DEPS mamm::control)
mamm_fuzz_target(sketch DEPS mamm::control)
mamm_fuzz_target(keyframes DEPS mamm::control)
if(MAMM_AUDIO_ENABLED)
  mamm_fuzz_target(audio DEPS mamm::control)
else()
  message(STATUS "mamm: fuzz_audio off (audio controls are off)")
endif()
if(TARGET mamm_studio_core)  # add_subdirectory(fuzz) comes after apps/studio
  mamm_fuzz_target(studio_request DEPS mamm_studio_core)
  target_compile_definitions(fuzz_studio_request PRIVATE MAMM_REPO_DATA="${PROJECT_SOURCE_DIR}/data")
else()
  message(STATUS "mamm: fuzz_studio_request off (the studio is off)")
endif()

set(MAMM_FUZZ_TARGETS ${targets} CACHE INTERNAL "The fuzz targets (tests/robustness runs each)")
list(TRANSFORM targets PREPEND fuzz_ OUTPUT_VARIABLE executables)
add_custom_target(mamm_fuzz DEPENDS ${executables})
