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

# Torch-free pieces: geometry, the metric, label formats, readers, the scene generator, augmentations.
# Every file in datasets/ belongs here; so do the files of ragrasp/ listed by name.
set(RAGRASP_BASE_CORE_SOURCES
  ragrasp/grasp.cpp
  ragrasp/rotated_iou.cpp
  ragrasp/metric.cpp
  ragrasp/predictions_io.cpp
  ragrasp/eval_report.cpp
  ragrasp/runtime.cpp
  ragrasp/file_io.cpp
  ragrasp/label_weighting.cpp
  ragrasp/lr_schedule.cpp
  ragrasp/image_folder.cpp
  ragrasp/feature_similarity.cpp
  ragrasp/contact_sheet.cpp
)
file(GLOB RAGRASP_DATASET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/datasets/*.cpp)
add_library(ragrasp_base STATIC ${RAGRASP_BASE_CORE_SOURCES} ${RAGRASP_DATASET_SOURCES})
target_include_directories(ragrasp_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ragrasp_base PUBLIC ${OpenCV_LIBS} fmt::fmt nlohmann_json::nlohmann_json tinyxml2::tinyxml2
                      yaml-cpp OpenMP::OpenMP_CXX)
target_compile_options(ragrasp_base PRIVATE -Wall -Wextra)

# Everything that runs a network.
file(GLOB RAGRASP_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/*.cpp)
file(GLOB RAGRASP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ragrasp/*.cpp)
foreach(src ${RAGRASP_BASE_CORE_SOURCES})
  list(REMOVE_ITEM RAGRASP_CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${src})
endforeach()
add_library(ragrasp_lib STATIC ${RAGRASP_MODEL_SOURCES} ${RAGRASP_CORE_SOURCES})
target_include_directories(ragrasp_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ragrasp_lib PUBLIC ragrasp_base ${TORCH_LIBRARIES})
target_compile_options(ragrasp_lib PRIVATE -Wall -Wextra -Wno-unused-parameter)
# torch/torch.h costs ~20 s a file to parse: parse it once.
target_precompile_headers(ragrasp_lib PUBLIC <torch/torch.h>)

add_executable(ragrasp ragrasp/cli/main.cpp)
file(GLOB RAGRASP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ragrasp/cli/command_*.cpp)
target_sources(ragrasp PRIVATE ${RAGRASP_CLI_SOURCES})
target_link_libraries(ragrasp PRIVATE ragrasp_lib CLI11::CLI11)
target_precompile_headers(ragrasp REUSE_FROM ragrasp_lib)

# The deployment example (LibTorch and OpenCV only; its folder builds on its own too). The tests run it.
add_subdirectory(examples/best_grasp)

if(RAGRASP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
