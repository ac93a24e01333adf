# Performance benchmarks, run by hand (not part of ctest); docs/PERFORMANCE.md has the commands.
foreach(b bench_tick tick_count bench_sim)
  add_executable(${b} ${b}.cpp)
  target_link_libraries(${b} PRIVATE clutchctl_core)
  target_include_directories(${b} PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)
  target_compile_options(${b} PRIVATE ${CLUTCHCTL_WARNINGS})
endforeach()

# The controller node with and without SecOC (CMAC-AES-128 from libcrypto).
if(CLUTCHCTL_HAVE_SECOC)
  add_executable(bench_secoc bench_secoc.cpp)
  target_link_libraries(bench_secoc PRIVATE clutchctl_nodes clutchctl_secoc)
  target_include_directories(bench_secoc PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)
  target_compile_options(bench_secoc PRIVATE ${CLUTCHCTL_WARNINGS})
endif()

# The cold tick after a 1 ms sleep, with and without the loop's warm-up (Linux runtime only).
if(TARGET clutchctl_runtime)
  add_executable(cold_tick cold_tick.cpp)
  target_link_libraries(cold_tick PRIVATE clutchctl_runtime)
  target_compile_options(cold_tick PRIVATE ${CLUTCHCTL_WARNINGS})
endif()

# What XCP adds to the controller node's period (benchmarks/callgrind_xcp.sh).
add_executable(xcp_count xcp_count.cpp)
target_link_libraries(xcp_count PRIVATE clutchctl_nodes)
target_include_directories(xcp_count PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)
target_compile_options(xcp_count PRIVATE ${CLUTCHCTL_WARNINGS})
