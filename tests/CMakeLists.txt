find_package(GTest REQUIRED)
include(GoogleTest)

# Tests of the torch-free library build in seconds; keep them apart from the network tests.
file(GLOB BASE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/base/*.cpp)
add_executable(ragrasp_base_tests ${BASE_TEST_SOURCES})
target_link_libraries(ragrasp_base_tests PRIVATE ragrasp_core GTest::gtest_main)
target_include_directories(ragrasp_base_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ragrasp_base_tests PRIVATE RAGRASP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(ragrasp_base_tests DISCOVERY_TIMEOUT 60)

# The layering of docs/architecture.md and the code's format, checked like any test.
add_test(NAME Layers.IncludesRunDownOnly COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_layers.sh)
add_test(NAME Format.ClangFormatClean COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)

file(GLOB TORCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/torch/*.cpp)
if(TORCH_TEST_SOURCES)
  add_executable(ragrasp_tests ${TORCH_TEST_SOURCES})
  target_link_libraries(ragrasp_tests PRIVATE ragrasp_lib GTest::gtest_main)
  target_include_directories(ragrasp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_precompile_headers(ragrasp_tests REUSE_FROM ragrasp_models)
  target_compile_definitions(ragrasp_tests PRIVATE RAGRASP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                             RAGRASP_BINARY="$<TARGET_FILE:ragrasp>"
                             RAGRASP_BEST_GRASP_BINARY="$<TARGET_FILE:best_grasp>")
  add_dependencies(ragrasp_tests ragrasp best_grasp)
  gtest_discover_tests(ragrasp_tests DISCOVERY_TIMEOUT 120)
endif()
