#include "can/secoc_openssl.hpp"

#include <openssl/core_names.h>
#include <openssl/err.h>
#include <openssl/evp.h>

#include <stdexcept>
#include <string>

namespace clutchctl::can::secoc {

namespace {
std::string openssl_error(const char* what) {
  char b[256];
  ERR_error_string_n(ERR_get_error(), b, sizeof b);
  return std::string("CMAC-AES-128: ") + what + ": " + b;
}
}  // namespace

CmacAes128::CmacAes128(const Key& key) {
  EVP_MAC* alg = EVP_MAC_fetch(nullptr, "CMAC", nullptr);
  if (alg == nullptr) throw std::runtime_error(openssl_error("EVP_MAC_fetch"));
  ctx_ = EVP_MAC_CTX_new(alg);
  EVP_MAC_free(alg);  // the context keeps its own reference
  if (ctx_ == nullptr) throw std::runtime_error(openssl_error("EVP_MAC_CTX_new"));
  char cipher[] = "AES-128-CBC";
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_CIPHER, cipher, 0),
                               OSSL_PARAM_construct_end()};
  if (EVP_MAC_init(ctx_, key.data(), key.size(), params) != 1) {
    EVP_MAC_CTX_free(ctx_);
    throw std::runtime_error(openssl_error("EVP_MAC_init"));
  }
}

CmacAes128::~CmacAes128() { EVP_MAC_CTX_free(ctx_); }

bool CmacAes128::tag(const std::uint8_t* msg, std::size_t n, std::uint8_t out[kTagBytes]) noexcept {
  // A null key re-initialises with the key already set: no key schedule, no allocation.
  std::size_t len = 0;
  return EVP_MAC_init(ctx_, nullptr, 0, nullptr) == 1 && EVP_MAC_update(ctx_, msg, n) == 1 &&
         EVP_MAC_final(ctx_, out, &len, kTagBytes) == 1 && len == kTagBytes;
}

}  // namespace clutchctl::can::secoc
