cmake_minimum_required(VERSION 3.18)
project(ragrasp VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(RAGRASP_BUILD_TESTS "Build the GoogleTest suites" ON)

# Debian's libtorch-dev, or an official LibTorch (CPU or CUDA) through CMAKE_PREFIX_PATH.
find_package(Torch REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # Debian's libcpp-httplib-dev, for `serve`

# The library in layers (docs/architecture.md): each folder includes only itself and the folders before it in
# this list, which scripts/check_layers.sh enforces. The torch-free layers build in seconds and have tests
# of their own.
set(RAGRASP_TORCH_FREE_FOLDERS ragrasp/core datasets ragrasp/report)
set(RAGRASP_TORCH_FOLDERS ragrasp/runtime ragrasp/ram ragrasp/io ragrasp/deploy ragrasp/eval ragrasp/train
    ragrasp/analysis)

function(ragrasp_sources out)
  set(sources)
  foreach(folder ${ARGN})
    file(GLOB folder_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
    list(APPEND sources ${folder_sources})
  endforeach()
  set(${out} ${sources} PARENT_SCOPE)
endfunction()

ragrasp_sources(RAGRASP_CORE_SOURCES ${RAGRASP_TORCH_FREE_FOLDERS})
add_library(ragrasp_core STATIC ${RAGRASP_CORE_SOURCES})
target_include_directories(ragrasp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ragrasp_core PUBLIC ${OpenCV_LIBS} fmt::fmt nlohmann_json::nlohmann_json tinyxml2::tinyxml2
                      yaml-cpp OpenMP::OpenMP_CXX)
target_compile_options(ragrasp_core PRIVATE -Wall -Wextra)

# torch/torch.h costs ~20 s a file to parse: parse it once per target.
file(GLOB RAGRASP_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/*.cpp)
add_library(ragrasp_models STATIC ${RAGRASP_MODEL_SOURCES})
target_link_libraries(ragrasp_models PUBLIC ragrasp_core ${TORCH_LIBRARIES})
target_compile_options(ragrasp_models PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_precompile_headers(ragrasp_models PUBLIC <torch/torch.h>)

ragrasp_sources(RAGRASP_LIB_SOURCES ${RAGRASP_TORCH_FOLDERS})
add_library(ragrasp_lib STATIC ${RAGRASP_LIB_SOURCES})
target_link_libraries(ragrasp_lib PUBLIC ragrasp_models PkgConfig::HTTPLIB)
target_compile_options(ragrasp_lib PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_precompile_headers(ragrasp_lib REUSE_FROM ragrasp_models)

file(GLOB RAGRASP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ragrasp/cli/*.cpp)
add_executable(ragrasp ${RAGRASP_CLI_SOURCES})
target_link_libraries(ragrasp PRIVATE ragrasp_lib CLI11::CLI11)
target_precompile_headers(ragrasp REUSE_FROM ragrasp_models)

# The deployment example (LibTorch and OpenCV only; its folder builds on its own too). The tests run it.
add_subdirectory(examples/best_grasp)

if(RAGRASP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
