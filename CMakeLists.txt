cmake_minimum_required(VERSION 3.25)
project(mamm VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Metric-Aligning Motion Matching: re-time a motion to follow any control sequence")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MAMM_BUILD_TESTS "Build the unit and CLI tests (GoogleTest, CTest)" ON)
option(MAMM_BUILD_BENCH "Build the benchmarks under bench/" ON)
option(MAMM_BUILD_PYTHON "Build the pybind11 Python module (needs pybind11-dev, python3-dev)" ON)
option(MAMM_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(MAMM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MAMM_CCACHE "Compile through ccache when it is installed (scripts/install-deps.sh installs it): the pip test's module build and rebuilds reuse the objects" ON)
option(MAMM_NATIVE "Optimise for the building machine's CPU (-march=native; the presets turn it on: builds run where they are used)" OFF)
option(MAMM_AVX512 "With MAMM_NATIVE: use AVX-512 where the building CPU has it (OFF: AVX2/FMA only, -mno-avx512f)" ON)

if(MAMM_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(MAMM_CCACHE_PROGRAM ccache)
  if(MAMM_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${MAMM_CCACHE_PROGRAM})
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP COMPONENTS CXX)

# Project-wide warning and sanitizer flags, applied through an interface target so that
# third-party headers (Eigen, pybind11, gtest) are included as SYSTEM and stay quiet.
add_library(mamm_flags INTERFACE)
target_compile_options(mamm_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion)
if(MAMM_WERROR)
  target_compile_options(mamm_flags INTERFACE -Werror)
endif()
if(MAMM_SANITIZE)
  # UBSan without its null and alignment checks: GCC emits them together on every load through a
  # pointer or reference, and inside Eigen's matrix kernels they made the suite 2-2.5x slower than
  # ASan with the rest of UBSan (a float GEMM and exp loop: 4.3x). A null dereference is still an
  # ASan SEGV report; the fuzz build (fuzz/CMakeLists.txt, clang) keeps every UBSan check on the
  # parsers, where those checks have found a bug (docs/robustness.md).
  target_compile_options(mamm_flags INTERFACE -fsanitize=address,undefined
                         -fno-sanitize=alignment,null -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(mamm_flags INTERFACE -fsanitize=address,undefined)
endif()
if(MAMM_NATIVE)
  # Everything the building CPU has, AVX-512 included unless MAMM_AVX512 is OFF. On this project's
  # machine (AMD Zen 5, full-width 512-bit FMA units) AVX-512 doubles Eigen's float GEMM rate
  # (78 -> 153 GFLOP/s) and the solver's pass: the paper's case aligns in 0.41 s instead of 0.58
  # (docs/speed.md, step 36). Turn it OFF for valgrind (callgrind cannot run AVX-512) or on CPUs
  # whose AVX-512 is slower than their AVX2.
  include(CheckCXXCompilerFlag)
  include(CheckCXXSourceCompiles)
  check_cxx_compiler_flag("-march=native -mno-avx512f" MAMM_HAS_NATIVE_NO_AVX512)
  set(CMAKE_REQUIRED_FLAGS "-march=native")
  check_cxx_source_compiles("#ifndef __AVX512F__\n#error no AVX-512F\n#endif\nint main() {}"
                            MAMM_NATIVE_HAS_AVX512)
  unset(CMAKE_REQUIRED_FLAGS)
  if(MAMM_AVX512 OR NOT MAMM_HAS_NATIVE_NO_AVX512)
    set(MAMM_ARCH_FLAGS -march=native)  # also handed on to installed targets' users (MammInstall)
    if(MAMM_NATIVE_HAS_AVX512 AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
       AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
      # GCC 12's own AVX-512 headers write "__m512 __Y = __Y;" for an unused operand, and every
      # intrinsic inlined from them (thousands, through Eigen) is then reported as a possibly
      # uninitialised read (GCC bug 105593, fixed in 13). The asan and fuzz builds, which do not
      # use -march=native, keep both warnings on for our code.
      target_compile_options(mamm_flags INTERFACE -Wno-maybe-uninitialized -Wno-uninitialized)
    endif()
  else()
    set(MAMM_ARCH_FLAGS -march=native -mno-avx512f)  # AVX2/FMA where the CPU has them
  endif()
  target_compile_options(mamm_flags INTERFACE ${MAMM_ARCH_FLAGS})
endif()

include(GNUInstallDirs)
include(cmake/MammLibrary.cmake)

add_subdirectory(src)
add_subdirectory(apps/studio)  # before apps/mamm: `mamm studio` runs mamm-studio
add_subdirectory(apps/mamm)
add_subdirectory(fuzz)  # libFuzzer targets, only with MAMM_FUZZ=ON and clang (docs/robustness.md)

if(MAMM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(MAMM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MAMM_BUILD_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development)
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND AND Python3_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "mamm: Python module off (install pybind11-dev and python3-dev to build it)")
  endif()
endif()

include(cmake/MammInstall.cmake)  # cmake --install: headers, libraries, find_package(mamm)
