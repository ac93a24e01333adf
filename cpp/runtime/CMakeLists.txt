# The deploy runtime, what touches the OS: the 1 ms loop, the real-time setup and the two
# binaries clutchd and clutch-plant (Linux only). The node logic they run is cpp/node.
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(clutchctl_runtime STATIC rt.cpp summary.cpp robust_state.cpp secoc_setup.cpp plant_fault.cpp)
  target_include_directories(clutchctl_runtime PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
  target_link_libraries(clutchctl_runtime PUBLIC clutchctl_nodes clutchctl_socketcan clutchctl_secoc
                        clutchctl_nlohmann_json)
  target_compile_options(clutchctl_runtime PRIVATE ${CLUTCHCTL_WARNINGS})
  # --version of both programs (runtime/cli.hpp): the project's, pyproject.toml's.
  target_compile_definitions(clutchctl_runtime PUBLIC CLUTCHCTL_VERSION="${PROJECT_VERSION}")

  add_executable(clutchd clutchd.cpp)
  target_link_libraries(clutchd PRIVATE clutchctl_runtime clutchctl_cli11)
  target_compile_options(clutchd PRIVATE ${CLUTCHCTL_WARNINGS})
  add_executable(clutch-plant clutch_plant.cpp)
  target_link_libraries(clutch-plant PRIVATE clutchctl_runtime clutchctl_cli11)
  target_compile_options(clutch-plant PRIVATE ${CLUTCHCTL_WARNINGS})
  install(TARGETS clutchd clutch-plant DESTINATION bin)

  if(BUILD_TESTING)
    clutchctl_cpp_tests(runtime clutchctl_runtime test_loop test_runtime_no_alloc test_sim_port test_robust_state
                      test_secoc_key test_plant_fault)
  endif()
endif()
