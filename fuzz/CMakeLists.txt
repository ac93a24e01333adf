# libFuzzer targets (docs/SAFETY.md, "Fuzzing and sanitizers"). Clang only; `make fuzz` and
# `make fuzz-smoke` configure build/fuzz with CLUTCHCTL_FUZZ=ON and the whole tree compiled
# with -fsanitize=fuzzer-no-link,address,undefined, so the libraries under test carry the
# coverage instrumentation and the sanitizers too.
set(_fuzz_libs clutchctl_nodes clutchctl_can clutchctl_core)

# One target per frame decoder: the same source, the frame type chosen at compile time.
foreach(pair sensor:SensorFrame valve_cmd:ValveCmdFrame reference:ReferenceFrame
             status:StatusFrame load_estimate:LoadEstimateFrame supervisor:SupervisorFrame)
  string(REPLACE ":" ";" pair ${pair})
  list(GET pair 0 name)
  list(GET pair 1 frame)
  add_executable(fuzz_${name} fuzz_frame.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE FUZZ_FRAME=${frame})
  target_link_libraries(fuzz_${name} PRIVATE clutchctl_can)
  list(APPEND _fuzz_targets fuzz_${name})
endforeach()

foreach(t fuzz_config fuzz_controller_node)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE ${_fuzz_libs})
  list(APPEND _fuzz_targets ${t})
endforeach()

foreach(t ${_fuzz_targets})
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)  # test_mac.hpp
  target_compile_options(${t} PRIVATE ${CLUTCHCTL_WARNINGS})
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(fuzz_targets DEPENDS ${_fuzz_targets})

# The seed generator (fuzz/make_corpus.sh): a plain program, no libFuzzer main.
add_executable(make_corpus make_corpus.cpp)
target_link_libraries(make_corpus PRIVATE clutchctl_can)
target_compile_options(make_corpus PRIVATE ${CLUTCHCTL_WARNINGS})
