// CmacAes128 in a build without OpenSSL's libcrypto (a cross build without the target's
// OpenSSL, or -DCLUTCHCTL_SECOC=OFF; cmake/ThirdParty.cmake): keying refuses, so clutchd and
// clutch-plant refuse a key at start-up with this message and never run unauthenticated when
// one was asked for.
#include <stdexcept>

#include "can/secoc_openssl.hpp"

namespace clutchctl::can::secoc {

CmacAes128::CmacAes128(const Key&) {
  throw std::runtime_error("SecOC is not in this build (no OpenSSL libcrypto for this target; docs/DEPLOY.md)");
}

CmacAes128::~CmacAes128() = default;

bool CmacAes128::tag(const std::uint8_t*, std::size_t, std::uint8_t*) noexcept { return false; }

}  // namespace clutchctl::can::secoc
