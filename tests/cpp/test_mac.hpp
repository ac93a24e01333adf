// A stand-in for the SecOC MAC primitive (can::secoc::Mac) in tests and fuzzers of the nodes'
// handling of authenticated frames: keyed FNV-1a, NOT a cryptographic MAC, and no libcrypto
// (so these run in every build, the arm64 cross build under qemu too). CMAC-AES-128 itself is
// tested against RFC 4493 in tests/cpp/can/test_secoc.cpp.
#pragma once

#include <cstddef>
#include <cstdint>

#include "can/secoc.hpp"

namespace helpers {

class TestMac final : public clutchctl::can::secoc::Mac {
 public:
  explicit TestMac(std::uint64_t key = 0x5ec0c0ffee5ec0c0ull) noexcept : key_(key) {}
  bool tag(const std::uint8_t* msg, std::size_t n,
           std::uint8_t out[clutchctl::can::secoc::kTagBytes]) noexcept override {
    std::uint64_t h = 0xcbf29ce484222325ull ^ key_;
    for (std::size_t i = 0; i < n; ++i) h = (h ^ msg[i]) * 0x100000001b3ull;
    for (std::size_t i = 0; i < clutchctl::can::secoc::kTagBytes; ++i)
      out[i] = static_cast<std::uint8_t>(h >> (8 * (i % 8)));
    return true;
  }

 private:
  std::uint64_t key_;
};

}  // namespace helpers
