// SecOC at start-up for clutchd and clutch-plant (docs/SAFETY.md, "SecOC"): the key file read
// and checked, the CMAC context keyed, the freshness start taken from the wall clock.
// Configure time only: the loop gets a keyed context that it never re-keys.
#pragma once

#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "can/secoc_openssl.hpp"
#include "runtime/rt.hpp"

namespace clutchctl::runtime {

struct SecocSetup {
  std::unique_ptr<can::secoc::CmacAes128> mac;  // null: SecOC off
  // First freshness value of this run's frames: the wall clock in ms, so that a restart
  // continues above every value the previous run sent (one frame per ms at most).
  std::uint64_t freshness_start = 1;
  // Where the receivers reconstruct from before their first frame: 2^31 ms (about 24 days)
  // below our clock, so a sender with a clock that close is found at once.
  std::uint64_t reference = 0;
};

// "" (or the key file's problem, one line naming the file) and the setup.
inline std::string setup_secoc(const std::string& key_file, SecocSetup& out) {
  if (key_file.empty()) return {};
  can::secoc::Key key{};
  std::string e = can::secoc::read_key_file(key_file, key);
  if (!e.empty()) return e;
  try {
    out.mac = std::make_unique<can::secoc::CmacAes128>(key);
  } catch (const std::exception& ex) {
    e = ex.what();
  }
  key.fill(0);
  if (!e.empty()) return e;
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  const std::uint64_t ms = std::uint64_t(ts.tv_sec) * 1000u + std::uint64_t(ts.tv_nsec) / 1000000u;
  out.freshness_start = ms > 0 ? ms : 1;
  out.reference = ms > (std::uint64_t{1} << 31) ? ms - (std::uint64_t{1} << 31) : 0;
  return {};
}

}  // namespace clutchctl::runtime
