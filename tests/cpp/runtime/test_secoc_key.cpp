// The SecOC key file (runtime/secoc_setup.hpp): 32 hex digits in a root-only regular file, else
// one line naming the file; and the set-up that keys the MAC from it (or, in a build without
// libcrypto, refuses it).
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "check.hpp"
#include "runtime/secoc_setup.hpp"

using namespace clutchctl;
using namespace clutchctl::runtime;

namespace {
const can::secoc::Key kRfcKey = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                                 0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};
}

TEST_CASE("key file: 32 hex digits in a root-only regular file, else one line naming the file") {
  char dir[] = "/tmp/clutchctl-secoc-XXXXXX";
  CHECK(mkdtemp(dir) != nullptr);
  const std::string path = std::string(dir) + "/key";
  auto write = [&](const char* text, mode_t mode) {
    FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(text, f);
    std::fclose(f);
    chmod(path.c_str(), mode);
  };
  can::secoc::Key k{};
  write("2b7e151628aed2a6abf7158809cf4f3c\n", 0600);
  if (geteuid() == 0) {
    CHECK(read_key_file(path, k).empty());
    CHECK(k == kRfcKey);
    write("2b7e151628aed2a6abf7158809cf4f3c", 0400);
    CHECK(read_key_file(path, k).empty());
    write("2b7e151628aed2a6abf7158809cf4f3", 0600);  // 31 digits
    CHECK(read_key_file(path, k).find("expected 32 hex digits") != std::string::npos);
    write("2b7e151628aed2a6abf7158809cf4f3g", 0600);
    CHECK(!read_key_file(path, k).empty());
    write("2b7e151628aed2a6abf7158809cf4f3c\n\n", 0600);
    CHECK(!read_key_file(path, k).empty());
    CHECK(chown(path.c_str(), 1000, 0) == 0);
    const std::string e = read_key_file(path, k);
    CHECK(e.find("must be owned by root") != std::string::npos && e.find(path) != std::string::npos);
    CHECK(chown(path.c_str(), 0, 0) == 0);
  }
  write("2b7e151628aed2a6abf7158809cf4f3c\n", 0640);
  const std::string e = read_key_file(path, k);
  CHECK(e.find(path) != std::string::npos && e.find("mode 0600 or 0400") != std::string::npos);
  CHECK(e.find('\n') == std::string::npos);
  CHECK(read_key_file(std::string(dir) + "/missing", k).find("No such file") != std::string::npos);
  CHECK(!read_key_file(dir, k).empty());  // a directory
  std::remove(path.c_str());
  rmdir(dir);
}

TEST_CASE("who may own the key: root or this user, 0600/0400; a systemd credential as systemd leaves it") {
  const char* cred = "/run/credentials/clutchd.service";
  const std::string in = std::string(cred) + "/secoc.key";
  // The shipped unit runs as User=clutchd (say uid 998): its own 0400 file (LoadCredential= on
  // a file system without ACLs chowns it to the user), or root's 0600 for a root daemon.
  CHECK(key_file_private("/etc/k", 0, 0600, 0, nullptr));
  CHECK(key_file_private("/etc/k", 998, 0400, 998, nullptr));
  CHECK(key_file_private("/etc/k", 0, 0400, 998, nullptr));  // root's, readable only through a credential
  CHECK(!key_file_private("/etc/k", 1000, 0600, 998, nullptr));  // another user's
  CHECK(!key_file_private("/etc/k", 998, 0640, 998, nullptr));
  CHECK(!key_file_private("/etc/k", 998, 0604, 998, nullptr));
  // In the credentials directory, systemd's ACL for the user shows as group bits (mask r--).
  CHECK(key_file_private(in, 0, 0440, 998, cred));
  CHECK(key_file_private(in, 0, 0440, 998, "/run/credentials/clutchd.service/"));
  CHECK(!key_file_private(in, 0, 0440, 998, nullptr));  // not under systemd: a group may read it
  CHECK(!key_file_private("/etc/k", 0, 0440, 998, cred));  // outside the directory
  CHECK(!key_file_private(in + "x/../k", 0, 0440, 998, cred));
  CHECK(!key_file_private(std::string(cred) + "x/k", 0, 0440, 998, cred));
  CHECK(!key_file_private(in, 0, 0460, 998, cred));  // writable
  CHECK(!key_file_private(in, 0, 0444, 998, cred));  // others
  CHECK(!key_file_private(in, 1000, 0400, 998, cred));
}

TEST_CASE("freshness from the wall clock: a clock before 2024 (an ECU without RTC or NTP) is refused") {
  SecocSetup s;
  const std::string e = freshness_from_clock(86400000ull, s);  // 1970-01-02
  CHECK(e.find("1970-01-02 00:00:00 UTC") != std::string::npos && e.find("before 2024-01-01") != std::string::npos);
  CHECK(e.find('\n') == std::string::npos && s.freshness_start == 1 && s.reference == 0);
  CHECK(!freshness_from_clock(kWallClockFloorMs - 1, s).empty());
  CHECK(freshness_from_clock(kWallClockFloorMs, s).empty());
  CHECK(s.freshness_start == kWallClockFloorMs && s.reference == kWallClockFloorMs - (1ull << 31));
}

TEST_CASE("set-up: no key file, no SecOC; a good one keys the MAC and starts from the wall clock") {
  SecocSetup off;
  CHECK(setup_secoc("", off).empty() && off.mac == nullptr);
  if (geteuid() != 0) return;  // a root-owned file needs root (CI runs as root)
  char dir[] = "/tmp/clutchctl-secoc-XXXXXX";
  CHECK(mkdtemp(dir) != nullptr);
  const std::string path = std::string(dir) + "/key";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs("2b7e151628aed2a6abf7158809cf4f3c\n", f);
  std::fclose(f);
  chmod(path.c_str(), 0600);
  SecocSetup on;
#if CLUTCHCTL_HAVE_SECOC
  CHECK(setup_secoc(path, on).empty() && on.mac != nullptr);
  CHECK(on.freshness_start > 1700000000000ull);  // ms since 1970, after 2023
  CHECK(on.reference == on.freshness_start - (1ull << 31));
  std::uint8_t tag[can::secoc::kTagBytes];
  CHECK(on.mac->tag(nullptr, 0, tag) && tag[0] == 0xbb && tag[15] == 0x46);  // RFC 4493, empty message
#else
  // A build without libcrypto (cpp/can/secoc_none.cpp) refuses a good key, saying why.
  CHECK(setup_secoc(path, on).find("SecOC is not in this build") != std::string::npos && on.mac == nullptr);
#endif
  std::remove(path.c_str());
  rmdir(dir);
}

TEST_MAIN()
