# A project outside mamm's tree that uses an installed mamm (tests/package/CMakeLists.txt builds
# it against `cmake --install` output): find_package(mamm CONFIG REQUIRED), link mamm::pipeline.
cmake_minimum_required(VERSION 3.25)
project(mamm_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mamm CONFIG REQUIRED)
add_executable(mamm_consumer main.cpp)
target_link_libraries(mamm_consumer PRIVATE mamm::pipeline mamm::io)
