# Third-party header-only libraries (docs/DEPLOY.md "Third-party libraries"):
#   toml++ 3      the TOML files (clutchd's configuration, controller IV's state), also in the
#                 Python extension: target clutchctl_tomlplusplus
#   CLI11 2.1     the command lines of clutchd and clutch-plant: clutchctl_cli11
#   nlohmann-json 3.11  their --stats-json summary: clutchctl_nlohmann_json
# CLI11 and nlohmann-json: Debian's packages (libcli11-dev, nlohmann-json3-dev; tools/ensure_libs.sh
# installs them, `make cpp` runs it), found by find_path. toml++: the copy in third_party/ (upstream
# after 3.4.0 plus one patch, third_party/tomlplusplus/README.md), header-only, in every build:
# Debian's 3.3.0 reaches undefined behaviour on some malformed text (docs/SAFETY.md), and the
# wheel builds in pip's isolated environment on the user's machine, without apt.
# CLUTCHCTL_BUNDLED_TOMLPP=OFF takes a system toml++ of at least 3.5 instead, if one is found.
# Each library's own directory (toml++/, CLI/, nlohmann/) is linked into one include directory of
# the build tree, never the whole /usr/include: a cross build (`make ecu`) takes these
# architecture-independent headers from the host without the host's libc headers.
set(_clutchctl_inc "${PROJECT_BINARY_DIR}/third_party_include")
file(MAKE_DIRECTORY "${_clutchctl_inc}")
function(clutchctl_header_lib target dir sub)
  file(REMOVE "${_clutchctl_inc}/${sub}")
  file(CREATE_LINK "${dir}/${sub}" "${_clutchctl_inc}/${sub}" SYMBOLIC)
  add_library(${target} INTERFACE)
  # SYSTEM: our strict warnings (-Wconversion, -Wshadow) are for our code.
  target_include_directories(${target} SYSTEM INTERFACE "${_clutchctl_inc}")
  message(STATUS "${sub}: ${dir}/${sub}")
endfunction()
# "MAJOR.MINOR" of a header's two version macros ("" if not found).
function(clutchctl_header_version out file major minor)
  file(STRINGS "${file}" _v REGEX "^#define (${major}|${minor}) +[0-9]+")
  string(REGEX REPLACE ".*${major} +([0-9]+).*" "\\1" _a "${_v}")
  string(REGEX REPLACE ".*${minor} +([0-9]+).*" "\\1" _b "${_v}")
  set(${out} "${_a}.${_b}" PARENT_SCOPE)
endfunction()

option(CLUTCHCTL_BUNDLED_TOMLPP "Use third_party/tomlplusplus (OFF: a system toml++ >= 3.5 where found)" ON)
set(_tomlpp_dir "${PROJECT_SOURCE_DIR}/third_party/tomlplusplus/include")
if(NOT CLUTCHCTL_BUNDLED_TOMLPP)
  find_path(CLUTCHCTL_TOMLPP_INCLUDE_DIR toml++/toml.h NO_CMAKE_FIND_ROOT_PATH)
  if(CLUTCHCTL_TOMLPP_INCLUDE_DIR)
    set(_f "${CLUTCHCTL_TOMLPP_INCLUDE_DIR}/toml++/impl/version.hpp")  # 3.4 on
    if(NOT EXISTS "${_f}")
      set(_f "${CLUTCHCTL_TOMLPP_INCLUDE_DIR}/toml++/impl/version.h")
    endif()
    clutchctl_header_version(_v "${_f}" TOML_LIB_MAJOR TOML_LIB_MINOR)
    if(_v MATCHES "^3\\." AND _v VERSION_GREATER_EQUAL 3.5)
      set(_tomlpp_dir "${CLUTCHCTL_TOMLPP_INCLUDE_DIR}")
    else()
      message(STATUS "toml++ ${_v} in ${CLUTCHCTL_TOMLPP_INCLUDE_DIR} lacks the parser fixes: the bundled copy is used")
    endif()
  endif()
endif()
clutchctl_header_lib(clutchctl_tomlplusplus "${_tomlpp_dir}" toml++)

# The deploy binaries (Linux, not the wheel) need CLI11 and nlohmann-json.
if(NOT SKBUILD AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  find_path(CLUTCHCTL_CLI11_INCLUDE_DIR CLI/CLI.hpp NO_CMAKE_FIND_ROOT_PATH)
  find_path(CLUTCHCTL_NLOHMANN_JSON_INCLUDE_DIR nlohmann/json.hpp NO_CMAKE_FIND_ROOT_PATH)
  set(_cli11_v "")
  set(_json_v "")
  if(CLUTCHCTL_CLI11_INCLUDE_DIR)
    clutchctl_header_version(_cli11_v "${CLUTCHCTL_CLI11_INCLUDE_DIR}/CLI/Version.hpp" CLI11_VERSION_MAJOR
                             CLI11_VERSION_MINOR)
  endif()
  if(CLUTCHCTL_NLOHMANN_JSON_INCLUDE_DIR)
    set(_f "${CLUTCHCTL_NLOHMANN_JSON_INCLUDE_DIR}/nlohmann/detail/abi_macros.hpp")  # 3.11 on
    if(NOT EXISTS "${_f}")
      set(_f "${CLUTCHCTL_NLOHMANN_JSON_INCLUDE_DIR}/nlohmann/json.hpp")
    endif()
    clutchctl_header_version(_json_v "${_f}" NLOHMANN_JSON_VERSION_MAJOR NLOHMANN_JSON_VERSION_MINOR)
  endif()
  if(NOT _cli11_v OR _cli11_v VERSION_LESS 2.1 OR NOT _json_v OR _json_v VERSION_LESS 3.11)
    message(FATAL_ERROR "clutchd and clutch-plant need CLI11 >= 2.1 (found: '${_cli11_v}') and nlohmann-json "
                        ">= 3.11 (found: '${_json_v}'): run tools/ensure_libs.sh (Debian: apt-get install "
                        "libcli11-dev nlohmann-json3-dev), or set CMAKE_PREFIX_PATH to where they are installed")
  endif()
  clutchctl_header_lib(clutchctl_cli11 "${CLUTCHCTL_CLI11_INCLUDE_DIR}" CLI)
  clutchctl_header_lib(clutchctl_nlohmann_json "${CLUTCHCTL_NLOHMANN_JSON_INCLUDE_DIR}" nlohmann)
  message(STATUS "CLI11 ${_cli11_v}, nlohmann-json ${_json_v}")
endif()

# OpenSSL 3's libcrypto (Debian libssl-dev; tools/ensure_libs.sh installs it): CMAC-AES-128 for
# SecOC in clutchd and clutch-plant (docs/SAFETY.md, "SecOC"), never in the wheel. A native
# build needs it (or -DCLUTCHCTL_SECOC=OFF); a cross build (`make ecu`) without a libcrypto of
# the target builds the daemons without SecOC, says so here, and they refuse a key at start-up.
option(CLUTCHCTL_SECOC "SecOC (CMAC-AES-128 from OpenSSL's libcrypto) in clutchd and clutch-plant" ON)
set(CLUTCHCTL_HAVE_SECOC OFF)
if(NOT SKBUILD AND CLUTCHCTL_SECOC)
  find_package(OpenSSL 3.0 COMPONENTS Crypto)
  if(OpenSSL_FOUND AND TARGET OpenSSL::Crypto)
    set(CLUTCHCTL_HAVE_SECOC ON)
    message(STATUS "SecOC: OpenSSL ${OPENSSL_VERSION} libcrypto ${OPENSSL_CRYPTO_LIBRARY}")
  elseif(CMAKE_CROSSCOMPILING)
    message(WARNING "SecOC is OFF in this cross build: no OpenSSL >= 3.0 libcrypto for ${CMAKE_SYSTEM_PROCESSOR} "
                    "under ${CMAKE_FIND_ROOT_PATH}; clutchd and clutch-plant are built without it and refuse "
                    "--secoc-key / secoc.key_file (point OPENSSL_ROOT_DIR at the target's OpenSSL to have it, "
                    "or -DCLUTCHCTL_SECOC=OFF to silence this)")
  else()
    message(FATAL_ERROR "SecOC needs OpenSSL >= 3.0 libcrypto: run tools/ensure_libs.sh (Debian: apt-get install "
                        "libssl-dev), or configure with -DCLUTCHCTL_SECOC=OFF to build the daemons without SecOC")
  endif()
endif()
