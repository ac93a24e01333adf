#include "runtime/secoc_setup.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string.h>  // explicit_bzero (glibc)
#include <ctime>
#include <exception>

namespace clutchctl::runtime {

namespace {
int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
constexpr std::size_t kKeyBytes = can::secoc::kKeyBytes;
}  // namespace

bool key_file_private(const std::string& path, unsigned uid, unsigned mode, unsigned euid, const char* cred_dir) {
  if (uid != 0 && uid != euid) return false;
  if ((mode & 077) == 0) return true;
  // systemd gives the service user its credential by an ACL where the file system has them
  // (the group bits then show the ACL mask) or by ownership, in a directory of this unit alone.
  // There: readable, never writable, nothing for others.
  if (!cred_dir || !*cred_dir) return false;
  std::string dir = cred_dir;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  const bool inside = path.size() > dir.size() + 1 && path.compare(0, dir.size(), dir) == 0 &&
                      path[dir.size()] == '/' && path.find('/', dir.size() + 1) == std::string::npos &&
                      path.find("/..", dir.size()) == std::string::npos;
  return inside && (mode & 0227) == 0;
}

std::string read_key_file(const std::string& path, can::secoc::Key& key) {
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
  } else if (!key_file_private(path, st.st_uid, st.st_mode & 07777, ::geteuid(), std::getenv("CREDENTIALS_DIRECTORY"))) {
    char b[200];
    std::snprintf(b, sizeof b,
                  "must be owned by root or by this user (uid %u) with mode 0600 or 0400, or be a systemd "
                  "credential (LoadCredential=) (owner uid %u, mode %04o)",
                  unsigned(::geteuid()), unsigned(st.st_uid), unsigned(st.st_mode & 07777));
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
  explicit_bzero(text, sizeof text);  // not a dead store the compiler may drop, as memset is
  if (!ok) {
    explicit_bzero(key.data(), key.size());
    return head + "expected 32 hex digits (a 128-bit key, `openssl rand -hex 16`) and at most a newline";
  }
  return {};
}

std::string setup_secoc(const std::string& key_file, SecocSetup& out) {
  if (key_file.empty()) return {};
  can::secoc::Key key{};
  std::string e = read_key_file(key_file, key);
  if (!e.empty()) return e;
  try {
    out.mac = std::make_unique<can::secoc::CmacAes128>(key);
  } catch (const std::exception& ex) {
    e = ex.what();
  }
  explicit_bzero(key.data(), key.size());
  if (!e.empty()) return e;
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  const std::uint64_t ms = ts.tv_sec < 0 ? 0 : std::uint64_t(ts.tv_sec) * 1000u + std::uint64_t(ts.tv_nsec) / 1000000u;
  e = freshness_from_clock(ms, out);
  if (!e.empty()) out.mac.reset();
  return e;
}

std::string freshness_from_clock(std::uint64_t wall_ms, SecocSetup& out) {
  if (wall_ms < kWallClockFloorMs) {
    const std::time_t t = static_cast<std::time_t>(wall_ms / 1000u);
    std::tm tm{};
    char when[32] = "?";
    if (gmtime_r(&t, &tm) != nullptr) std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", &tm);
    return std::string("SecOC: the wall clock reads ") + when +
           ", before 2024-01-01: set it (RTC or NTP) before starting; the freshness values start "
           "from it and would be refused as replays by every receiver that saw an earlier run";
  }
  out.freshness_start = wall_ms;
  out.reference = wall_ms - (std::uint64_t{1} << 31);
  return {};
}

}  // namespace clutchctl::runtime
