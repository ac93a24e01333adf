// SecOC at start-up for clutchd and clutch-plant (docs/SAFETY.md, "SecOC"): the key file read
// and checked, the CMAC context keyed, the freshness start taken from the wall clock.
// Configure time only: the loop gets a keyed context that it never re-keys.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "can/secoc_openssl.hpp"

namespace clutchctl::runtime {

// Reads a key file: 32 hex digits (16 bytes; `openssl rand -hex 16`), one optional newline.
// The file must be a regular file owned by root with no group or other permission (0600 or
// 0400): a key anyone can read authenticates anyone. "" on success, else what is wrong (one
// line naming the file).
std::string read_key_file(const std::string& path, can::secoc::Key& key);

struct SecocSetup {
  std::unique_ptr<can::secoc::CmacAes128> mac;  // null: SecOC off
  // First freshness value of this run's frames: the wall clock in ms, so that a restart
  // continues above every value the previous run sent (one frame per ms at most).
  std::uint64_t freshness_start = 1;
  // Where the receivers reconstruct from before their first frame: 2^31 ms (about 24 days)
  // below our clock, so a sender with a clock that close is found at once.
  std::uint64_t reference = 0;
};

// "" (SecOC off for an empty key_file, or set up), else the key file's or the clock's problem,
// one line.
std::string setup_secoc(const std::string& key_file, SecocSetup& out);

// The freshness start and the receivers' reference from the wall clock in ms since 1970.
// Refuses a clock before kWallClockFloorMs (2024-01-01 UTC): an ECU that booted without its
// RTC or NTP reads 1970, and its frames would be numbered below every earlier run's, so each
// receiver that saw an earlier run would refuse them all as replays; better to say so at start.
constexpr std::uint64_t kWallClockFloorMs = 1704067200000ull;
std::string freshness_from_clock(std::uint64_t wall_ms, SecocSetup& out);

}  // namespace clutchctl::runtime
