// CMAC-AES-128 (RFC 4493, the AUTOSAR SecOC default) from OpenSSL's libcrypto behind the pure
// secoc::Mac interface. Not part of the wheel's extension: only clutchd, clutch-plant and the
// C++ tests link libcrypto (docs/SAFETY.md, "SecOC"). The key file: runtime/secoc_setup.hpp.
#pragma once

#include <array>
#include <cstdint>

#include "can/secoc.hpp"

struct evp_mac_ctx_st;

namespace clutchctl::can::secoc {

using Key = std::array<std::uint8_t, kKeyBytes>;

// Keyed once at construction (configure time: fetches the algorithm, allocates the context);
// tag() then re-initialises the keyed context, which OpenSSL 3 does without allocating
// (checked by tests/cpp/can/test_secoc.cpp with counting allocators).
class CmacAes128 final : public Mac {
 public:
  explicit CmacAes128(const Key& key);  // throws std::runtime_error naming OpenSSL's error
  ~CmacAes128();
  CmacAes128(const CmacAes128&) = delete;
  CmacAes128& operator=(const CmacAes128&) = delete;
  bool tag(const std::uint8_t* msg, std::size_t n, std::uint8_t out[kTagBytes]) noexcept override;

 private:
  evp_mac_ctx_st* ctx_ = nullptr;
};

}  // namespace clutchctl::can::secoc
