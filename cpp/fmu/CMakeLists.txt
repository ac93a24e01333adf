# The FMI 2.0 co-simulation library (docs/FMU.md): one shared object for both FMUs (controller
# and plant; clutchctl.fmu copies it into each as binaries/linux64/<modelIdentifier>.so). The
# core and the C++ runtime are linked in statically so that an FMU needs nothing from the
# importer's machine but glibc, and the version script exports only the fmi2* functions and
# clutchctl_fmu_describe (nothing of the core can clash with an importer's own symbols).
add_library(clutchctl_fmu_obj OBJECT fmi2.cpp instance.cpp)
set_target_properties(clutchctl_fmu_obj PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(clutchctl_fmu_obj PUBLIC clutchctl_core)
target_compile_options(clutchctl_fmu_obj PRIVATE ${CLUTCHCTL_WARNINGS})

# A shared object cannot carry the sanitizer runtimes it would need with -z defs: the sanitizer
# tree builds and tests the objects only.
if(NOT CMAKE_BUILD_TYPE STREQUAL "Sanitize")
  add_library(clutchctl_fmu MODULE $<TARGET_OBJECTS:clutchctl_fmu_obj>)
  set_target_properties(clutchctl_fmu PROPERTIES PREFIX "")
  target_link_libraries(clutchctl_fmu PRIVATE clutchctl_core -static-libstdc++ -static-libgcc
                        -Wl,-z,defs "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/exports.map")
  set_property(TARGET clutchctl_fmu APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exports.map)
  # Every FMU carries a copy: unused sections dropped, stripped in Release (0.5 MB).
  target_link_options(clutchctl_fmu PRIVATE -Wl,--gc-sections $<$<CONFIG:Release>:-s>)
endif()

if(NOT SKBUILD AND BUILD_TESTING)
  clutchctl_cpp_tests(fmu clutchctl_fmu_obj test_fmu_api)
endif()
