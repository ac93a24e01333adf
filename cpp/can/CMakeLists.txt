# clutchctl_can: the CAN frame codec (can/clutchctl.dbc) and the pure SecOC framing. Pure
# computation, no OS dependency; the SocketCAN transport is a separate library on top of it.
add_library(clutchctl_can STATIC frames.cpp secoc.cpp)
target_include_directories(clutchctl_can PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
target_compile_options(clutchctl_can PRIVATE ${CLUTCHCTL_WARNINGS})

# clutchctl_secoc: CMAC-AES-128 from OpenSSL's libcrypto (cmake/ThirdParty.cmake finds it), for
# clutchd, clutch-plant, the benchmarks and the tests. Never in the wheel: the extension does not
# need libcrypto (docs/SAFETY.md, "SecOC"). Without libcrypto (a cross build without the
# target's OpenSSL) a stand-in whose keying refuses (secoc_none.cpp): the daemons refuse a key.
if(NOT SKBUILD)
  if(CLUTCHCTL_HAVE_SECOC)
    add_library(clutchctl_secoc STATIC secoc_openssl.cpp)
    target_include_directories(clutchctl_secoc PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
    target_link_libraries(clutchctl_secoc PUBLIC clutchctl_can OpenSSL::Crypto)
    target_compile_definitions(clutchctl_secoc PUBLIC CLUTCHCTL_HAVE_SECOC=1)
    target_compile_options(clutchctl_secoc PRIVATE ${CLUTCHCTL_WARNINGS})
  else()
    add_library(clutchctl_secoc STATIC secoc_none.cpp)
    target_include_directories(clutchctl_secoc PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
    target_link_libraries(clutchctl_secoc PUBLIC clutchctl_can)
    target_compile_definitions(clutchctl_secoc PUBLIC CLUTCHCTL_HAVE_SECOC=0)
    target_compile_options(clutchctl_secoc PRIVATE ${CLUTCHCTL_WARNINGS})
  endif()
endif()

# The C++ tests (not for the wheel).
if(NOT SKBUILD AND BUILD_TESTING)
  # clutchctl_core only for the check that the bus codes equal the controller's enums.
  clutchctl_cpp_tests(can "clutchctl_can;clutchctl_core" test_can_codec)
  # The nodes with a key too (the library is defined later in the tree: linked by name).
  if(CLUTCHCTL_HAVE_SECOC)
    clutchctl_cpp_tests(can "clutchctl_secoc;clutchctl_nodes" test_secoc)
  endif()
endif()

# clutchctl_socketcan: the Linux SocketCAN port (raw socket, filters, error frames).
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(clutchctl_socketcan STATIC socketcan.cpp)
  target_include_directories(clutchctl_socketcan PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
  target_compile_options(clutchctl_socketcan PRIVATE ${CLUTCHCTL_WARNINGS})
endif()
