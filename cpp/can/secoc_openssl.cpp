#include "can/secoc_openssl.hpp"

#include <fcntl.h>
#include <openssl/core_names.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace clutchctl::can::secoc {

namespace {
std::string openssl_error(const char* what) {
  char b[256];
  ERR_error_string_n(ERR_get_error(), b, sizeof b);
  return std::string("CMAC-AES-128: ") + what + ": " + b;
}

int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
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

std::string read_key_file(const std::string& path, Key& key) {
  const std::string head = "SecOC key file " + path + ": ";
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return head + std::strerror(errno);
  struct stat st;
  std::string e;
  char text[80];
  ssize_t n = -1;
  if (::fstat(fd, &st) != 0) {
    e = head + std::strerror(errno);
  } else if (!S_ISREG(st.st_mode)) {
    e = head + "not a regular file";
  } else if (st.st_uid != 0 || (st.st_mode & 077) != 0) {
    char b[128];
    std::snprintf(b, sizeof b, "must be owned by root with mode 0600 or 0400 (owner uid %u, mode %04o)",
                  unsigned(st.st_uid), unsigned(st.st_mode & 07777));
    e = head + b;
  } else {
    n = ::read(fd, text, sizeof text);
    if (n < 0) e = head + std::strerror(errno);
  }
  ::close(fd);
  if (!e.empty()) return e;
  std::size_t len = static_cast<std::size_t>(n);
  if (len > 0 && text[len - 1] == '\n') --len;
  bool ok = len == 2 * kKeyBytes;
  for (std::size_t i = 0; ok && i < kKeyBytes; ++i) {
    const int hi = hex_digit(text[2 * i]), lo = hex_digit(text[2 * i + 1]);
    ok = hi >= 0 && lo >= 0;
    if (ok) key[i] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  std::memset(text, 0, sizeof text);
  if (!ok) {
    key.fill(0);
    return head + "expected 32 hex digits (a 128-bit key, `openssl rand -hex 16`) and at most a newline";
  }
  return {};
}

}  // namespace clutchctl::can::secoc
