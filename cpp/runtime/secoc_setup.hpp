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
// A key anyone else can read authenticates anyone: the file must be a regular file (not a
// symlink) that only root and this process's user can read (key_file_private). "" on success,
// else what is wrong (one line naming the file).
std::string read_key_file(const std::string& path, can::secoc::Key& key);

// Whether a key file of owner `uid` and permission bits `mode` is private to root and the user
// `euid`: owned by either, with no group or other permission (0600, 0400; under the shipped
// unit, User=clutchd, the systemd credential or a clutchd-owned file); or a file directly in
// `cred_dir` ($CREDENTIALS_DIRECTORY of LoadCredential=, which systemd makes the unit's alone),
// owned by either, not writable and nothing for others (systemd's ACL shows as group bits).
bool key_file_private(const std::string& path, unsigned uid, unsigned mode, unsigned euid, const char* cred_dir);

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
