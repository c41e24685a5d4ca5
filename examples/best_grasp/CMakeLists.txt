# best_grasp: a deployment of a `ragrasp export --decode` archive with LibTorch and OpenCV only.
# Standalone: copy this folder anywhere and
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/libtorch && cmake --build build
# (Debian's libtorch-dev needs no prefix). The ragrasp build also builds it, for its tests.
cmake_minimum_required(VERSION 3.18)
project(best_grasp LANGUAGES CXX)

if(NOT TORCH_FOUND)
  find_package(Torch REQUIRED)
endif()
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_executable(best_grasp main.cpp)
target_compile_features(best_grasp PRIVATE cxx_std_17)
target_link_libraries(best_grasp PRIVATE ${TORCH_LIBRARIES} ${OpenCV_LIBS})
