# clutchctl_can: the CAN frame codec (can/clutchctl.dbc) and the pure SecOC framing. Pure
# computation, no OS dependency; the SocketCAN transport is a separate library on top of it.
add_library(clutchctl_can STATIC frames.cpp secoc.cpp)
target_include_directories(clutchctl_can PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
target_compile_options(clutchctl_can PRIVATE ${CLUTCHCTL_WARNINGS})

# clutchctl_secoc: CMAC-AES-128 from OpenSSL's libcrypto (Debian libssl-dev; `make cpp` installs
# it when missing, tools/ensure_openssl.sh), for clutchd, clutch-plant, the benchmarks and the
# tests. Never in the wheel: the extension does not need libcrypto (docs/SAFETY.md, "SecOC").
if(NOT SKBUILD)
  find_package(OpenSSL 3.0 REQUIRED COMPONENTS Crypto)
  add_library(clutchctl_secoc STATIC secoc_openssl.cpp)
  target_include_directories(clutchctl_secoc PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
  target_link_libraries(clutchctl_secoc PUBLIC clutchctl_can OpenSSL::Crypto)
  target_compile_options(clutchctl_secoc PRIVATE ${CLUTCHCTL_WARNINGS})
endif()

# The C++ tests (not for the wheel).
if(NOT SKBUILD AND BUILD_TESTING)
  # clutchctl_core only for the check that the bus codes equal the controller's enums.
  clutchctl_cpp_tests(can "clutchctl_can;clutchctl_core" test_can_codec)
  # The nodes with a key too (the library is defined later in the tree: linked by name).
  clutchctl_cpp_tests(can "clutchctl_secoc;clutchctl_nodes" test_secoc)
endif()

# clutchctl_socketcan: the Linux SocketCAN port (raw socket, filters, error frames).
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(clutchctl_socketcan STATIC socketcan.cpp)
  target_include_directories(clutchctl_socketcan PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
  target_compile_options(clutchctl_socketcan PRIVATE ${CLUTCHCTL_WARNINGS})
endif()
