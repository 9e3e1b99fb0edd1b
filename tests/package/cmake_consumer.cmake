# package_cmake_consumer (see CMakeLists.txt): -DBUILD= -DCONSUMER= -DWORK= -DGENERATOR= -DCXX=
# [-DLAUNCHER=] -DCLIP=. Fails with the step's output when a step fails.
function(step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(step_out "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK})
set(prefix ${WORK}/prefix)
step("cmake --install" ${CMAKE_COMMAND} --install ${BUILD} --prefix ${prefix})

# What the package must hold.
file(GLOB config ${prefix}/lib*/cmake/mamm/mammConfig.cmake ${prefix}/lib/*/cmake/mamm/mammConfig.cmake)
if(NOT config)
  message(FATAL_ERROR "no mammConfig.cmake under ${prefix}/lib*/cmake/mamm")
endif()
get_filename_component(config_dir ${config} DIRECTORY)
get_filename_component(libdir ${config_dir}/../.. ABSOLUTE)
foreach(f ${config_dir}/mammConfigVersion.cmake ${config_dir}/mammTargets.cmake
          ${prefix}/include/mamm/io/read_bvh.hpp ${prefix}/include/mamm/pipeline/run_alignment.hpp)
  if(NOT EXISTS ${f})
    message(FATAL_ERROR "the install lacks ${f}")
  endif()
endforeach()
foreach(lib align control io motion ot parallel patch pipeline report)
  if(NOT EXISTS ${libdir}/libmamm_${lib}.a)
    message(FATAL_ERROR "the install lacks ${libdir}/libmamm_${lib}.a")
  endif()
endforeach()

set(launcher)
if(LAUNCHER)
  set(launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
step("configuring the consumer" ${CMAKE_COMMAND} -S ${CONSUMER} -B ${WORK}/build -G ${GENERATOR}
     -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CXX} ${launcher} -DCMAKE_PREFIX_PATH=${prefix}
     -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
step("building the consumer" ${CMAKE_COMMAND} --build ${WORK}/build)
step("running the consumer" ${WORK}/build/mamm_consumer ${CLIP} ${WORK}/out.bvh)
if(NOT step_out STREQUAL "aligned 90 frames at 30 fps\n")
  message(FATAL_ERROR "the consumer printed [${step_out}], expected [aligned 90 frames at 30 fps]")
endif()
if(NOT EXISTS ${WORK}/out.bvh)
  message(FATAL_ERROR "the consumer wrote no ${WORK}/out.bvh")
endif()
message(STATUS "installed, built and ran the consumer against ${prefix}")
