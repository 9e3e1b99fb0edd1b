# `cmake --install <build> [--prefix P]`: the public headers (P/include/mamm/), the static
# libraries of every stage (P/lib/libmamm_*.a, internal mamm_parallel included: the others link
# it) and a CMake package, P/lib/cmake/mamm/ (mammConfig.cmake, mammConfigVersion.cmake,
# mammTargets.cmake), so that a project does
#     find_package(mamm CONFIG REQUIRED)
#     target_link_libraries(app PRIVATE mamm::pipeline)   # or mamm::io, mamm::motion, ...
# The config finds the packages the libraries' headers and link interfaces need (Eigen3 3.4,
# nlohmann_json 3, Threads, and through pkg-config stb and, when audio is built, sndfile and
# soxr). tests/package/ installs a build and builds a consumer against it.
include(CMakePackageConfigHelpers)

get_property(mamm_installed GLOBAL PROPERTY MAMM_INSTALLED_TARGETS)
# With MAMM_NATIVE (the presets' default) the libraries are compiled for this CPU, and Eigen's
# alignment of fixed-size members (Quaterniond in Motion, ...) follows the instruction set: code
# that uses them must be compiled with the same flags, or the two disagree on struct layouts. So
# the installed targets hand the flags on to their users.
if(MAMM_NATIVE)
  foreach(t ${mamm_installed})
    foreach(f ${MAMM_ARCH_FLAGS})  # CMakeLists.txt: -march=native, -mno-avx512f without MAMM_AVX512
      target_compile_options(${t} INTERFACE $<INSTALL_INTERFACE:${f}>)
    endforeach()
  endforeach()
endif()
install(TARGETS ${mamm_installed} EXPORT mammTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/mamm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(MAMM_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mamm)
install(EXPORT mammTargets NAMESPACE mamm:: DESTINATION ${MAMM_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/mammConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/mammConfig.cmake INSTALL_DESTINATION ${MAMM_CMAKE_DIR})
# 0.x: a minor version may change the API, so only the same minor version is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mammConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mammConfig.cmake ${PROJECT_BINARY_DIR}/mammConfigVersion.cmake
        DESTINATION ${MAMM_CMAKE_DIR})
