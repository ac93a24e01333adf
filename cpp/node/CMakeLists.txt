# clutchctl_nodes: the deploy node logic (controller node, plant node, the configuration file).
# Pure: no OS, no clock (times come in as arguments), so clutchd, clutch-plant, the Python
# bindings and the tests run the very same objects.
add_library(clutchctl_nodes STATIC controller_node.cpp node_config.cpp supervisor.cpp e2e.cpp rationality.cpp tracking.cpp node_loop.cpp plant_node.cpp toml_doc.cpp config.cpp
            calibration_file.cpp xcp.cpp a2l.cpp)
target_include_directories(clutchctl_nodes PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
target_link_libraries(clutchctl_nodes PUBLIC clutchctl_core clutchctl_can PRIVATE clutchctl_tomlplusplus)
target_compile_options(clutchctl_nodes PRIVATE ${CLUTCHCTL_WARNINGS})

if(NOT SKBUILD AND BUILD_TESTING)
  # test_rationality's seven cases as three ctest tests (tests/cpp/check.hpp, --shard K/N):
  # under qemu-user the program ran 414 s alone on one core of `make ecu-test`'s `ctest -j 2`,
  # longer than the other 33 programs together on the other (docs/TESTING.md, "CI time").
  # Shard 1 has the slow-drift case (the longest), shard 2 the 20-minute rests, shard 3 the
  # false-trip run; the costs (their seconds under qemu-user at load 3-4: 281, 98, 94) start
  # them first on a tree without ctest's timing data.
  set(CLUTCHCTL_TEST_SHARDS_test_rationality 3)
  set(CLUTCHCTL_TEST_COST_test_rationality 280 100 95)
  clutchctl_cpp_tests(node clutchctl_nodes test_controller_node test_plant_node test_config test_rationality test_e2e
                      test_fault_matrix test_xcp test_tracking)
endif()

# The node's time arithmetic near the int64 wrap, with the node sources compiled again under
# UBSan's signed-overflow check (where the compiler and its runtime have it): an overflowing
# subtraction aborts the test instead of silently wrapping.
if(NOT SKBUILD AND BUILD_TESTING)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "-fsanitize=signed-integer-overflow -fno-sanitize-recover=all")
  set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=signed-integer-overflow")
  check_cxx_source_compiles("int main() { return 0; }" CLUTCHCTL_HAVE_UBSAN_OVERFLOW)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  add_executable(test_node_time_wrap ${PROJECT_SOURCE_DIR}/tests/cpp/node/test_node_time_wrap.cpp
                 controller_node.cpp node_config.cpp supervisor.cpp e2e.cpp rationality.cpp tracking.cpp plant_node.cpp)
  target_include_directories(test_node_time_wrap PRIVATE ${PROJECT_SOURCE_DIR}/cpp ${PROJECT_SOURCE_DIR}/tests/cpp)
  target_link_libraries(test_node_time_wrap PRIVATE clutchctl_core clutchctl_can)
  target_compile_options(test_node_time_wrap PRIVATE ${CLUTCHCTL_WARNINGS})
  if(CLUTCHCTL_HAVE_UBSAN_OVERFLOW)
    target_compile_options(test_node_time_wrap PRIVATE -fsanitize=signed-integer-overflow -fno-sanitize-recover=all)
    target_link_options(test_node_time_wrap PRIVATE -fsanitize=signed-integer-overflow)
  endif()
  add_test(NAME test_node_time_wrap COMMAND test_node_time_wrap)
endif()
