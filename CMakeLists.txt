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
  # ccache caches a compile that uses a precompiled header only with this sloppiness; without it every torch file
  # would be compiled again.
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_SLOPPINESS=pch_defines,time_macros ${CCACHE_PROGRAM})
endif()

option(RAGRASP_BUILD_TESTS "Build the GoogleTest suites" ON)

# Debian's libtorch-dev, or an official LibTorch (CPU or CUDA) through CMAKE_PREFIX_PATH.
find_package(Torch REQUIRED)
# The torch-free libraries, OpenCV, yaml-cpp and fmt use the C++11 string ABI; a LibTorch of the old one cannot link.
if(TORCH_CXX_FLAGS MATCHES "_GLIBCXX_USE_CXX11_ABI=0")
  message(FATAL_ERROR "${Torch_DIR}: this LibTorch uses the pre-C++11 string ABI; use its cxx11-ABI download "
                      "(libtorch-cxx11-abi-shared-with-deps-...), as docs/gpu.md says")
endif()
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
# An official LibTorch ships fmt headers of its own, in an include folder searched before the system's: the files
# that see them take that fmt header-only instead of calling a libfmt of another version (an undefined vformat).
get_target_property(RAGRASP_FMT_INCLUDE fmt::fmt INTERFACE_INCLUDE_DIRECTORIES)
foreach(dir IN LISTS TORCH_INCLUDE_DIRS)
  if(NOT dir IN_LIST RAGRASP_FMT_INCLUDE AND EXISTS "${dir}/fmt/format.h")
    message(STATUS "LibTorch's fmt in ${dir}: the torch libraries use it header-only")
    target_link_libraries(ragrasp_models PUBLIC fmt::fmt-header-only)
    break()
  endif()
endforeach()
target_compile_options(ragrasp_models PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_precompile_headers(ragrasp_models PUBLIC <torch/torch.h>)
# The fused BatchNorm + SiLU kernels clamp before their exp; GCC if-converts (and so vectorises) a clamp only when
# floating-point comparisons may not trap, which nothing here relies on.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/models/batch_norm_silu.cpp PROPERTIES COMPILE_OPTIONS
                            -fno-trapping-math)

ragrasp_sources(RAGRASP_LIB_SOURCES ${RAGRASP_TORCH_FOLDERS})
# The one-pass AdamW rounds exactly where LibTorch's kernels round: no multiply and add contracted into one but those
# it writes, and a square root without errno so that it vectorises (flags the precompiled header was not built with).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/ragrasp/train/parameter_update.cpp PROPERTIES COMPILE_OPTIONS
                            "-ffp-contract=off;-fno-math-errno" SKIP_PRECOMPILE_HEADERS ON)
add_library(ragrasp_lib STATIC ${RAGRASP_LIB_SOURCES})
target_link_libraries(ragrasp_lib PUBLIC ragrasp_models PkgConfig::HTTPLIB)
target_compile_options(ragrasp_lib PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_precompile_headers(ragrasp_lib REUSE_FROM ragrasp_models)

# Data-parallel training on c10d: Gloo's headers (Debian's libgloo-dev; an official LibTorch ships them) turn on
# ProcessGroupGloo, and NCCL's beside a CUDA LibTorch ProcessGroupNCCL. Without Gloo, `train --nproc-per-node`
# says what to install.
find_path(RAGRASP_GLOO_INCLUDE gloo/config.h HINTS ${TORCH_INCLUDE_DIRS})
set(RAGRASP_DISTRIBUTED_DEFINITIONS)
if(RAGRASP_GLOO_INCLUDE)
  list(APPEND RAGRASP_DISTRIBUTED_DEFINITIONS USE_C10D_GLOO RAGRASP_HAS_GLOO)
  find_path(RAGRASP_NCCL_INCLUDE nccl.h HINTS ${TORCH_INCLUDE_DIRS} ${CUDA_INCLUDE_DIRS})
  if(RAGRASP_NCCL_INCLUDE AND TORCH_CUDA_LIBRARIES)
    list(APPEND RAGRASP_DISTRIBUTED_DEFINITIONS USE_C10D_NCCL RAGRASP_HAS_NCCL)
  endif()
else()
  message(WARNING "gloo/config.h not found (install libgloo-dev): ragrasp builds without data-parallel training")
endif()
# c10d's Reducer (ragrasp/train/data_parallel.cpp) includes a distributed-autograd header that Debian's package
# leaves out; third_party/torch_autograd_context declares the two types the Reducer names of it.
find_path(RAGRASP_DIST_AUTOGRAD_INCLUDE torch/csrc/distributed/autograd/context/context.h HINTS ${TORCH_INCLUDE_DIRS})
if(NOT RAGRASP_DIST_AUTOGRAD_INCLUDE)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/ragrasp/train/data_parallel.cpp PROPERTIES
                              INCLUDE_DIRECTORIES ${CMAKE_CURRENT_SOURCE_DIR}/third_party/torch_autograd_context)
endif()
# Only the process group's translation unit sees them: the others share the precompiled header.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/ragrasp/runtime/distributed.cpp PROPERTIES
                            COMPILE_DEFINITIONS "${RAGRASP_DISTRIBUTED_DEFINITIONS}" SKIP_PRECOMPILE_HEADERS ON)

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
