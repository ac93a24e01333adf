#include "runtime/robust_state.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "node/toml_doc.hpp"

namespace clutchctl::runtime {

namespace {

constexpr long long kFormat = 1;

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

// "" when path is new or a file of ours (a regular file starting with the magic header; empty
// too when `empty_ok`: a crash between create and write), else why it is not. Symlinks are not
// followed: one pointing elsewhere is not ours either.
std::string foreign(const std::string& path, bool empty_ok) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return errno == ENOENT ? "" : path + ": " + std::strerror(errno);
  if (!S_ISREG(st.st_mode))
    return path + ": not a regular file: not a controller IV state file, left alone";
  if (empty_ok && st.st_size == 0) return "";
  const std::string magic = kLoadStateMagic;
  std::string head(magic.size(), '\0');
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return path + ": cannot open: " + std::strerror(errno);
  head.resize(std::fread(&head[0], 1, head.size(), f));
  std::fclose(f);
  if (head != magic)
    return path + ": not a controller IV state file (it does not start with \"" + magic + "\"), left alone";
  return "";
}

}  // namespace

LoadStateRead read_load_state(const std::string& path, const LoadRange& range) {
  LoadStateRead r;
  if (std::string e = foreign(path, false); !e.empty()) {
    r.status = LoadStateRead::Status::Foreign;
    r.message = std::move(e);
    return r;
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    r.status = errno == ENOENT ? LoadStateRead::Status::Missing : LoadStateRead::Status::Bad;
    r.message = path + ": cannot open: " + std::strerror(errno);
    return r;
  }
  std::string text;
  char buf[1024];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0 && text.size() < 65536) text.append(buf, n);
  const bool read_error = std::ferror(f) != 0;
  std::fclose(f);
  r.status = LoadStateRead::Status::Bad;
  if (read_error) {
    r.message = path + ": read error";
    return r;
  }
  toml_doc::Document doc;
  try {
    doc = toml_doc::parse(text, path);
  } catch (const std::exception& e) {
    r.message = e.what();
    return r;
  }
  const auto where = [&](const std::string& key) {
    const auto it = doc.find(key);
    return path + (it == doc.end() ? std::string() : ":" + std::to_string(it->second.line)) + ": " + key;
  };
  for (const auto& kv : doc) {
    const std::string& key = kv.first;
    if (key != "format" && key != "Kl" && key != "Ml" && key != "Ll" && key != "Fc" && key != "updates") {
      r.message = where(key) + ": unknown key";
      return r;
    }
  }
  const auto integer = [&](const char* key, long long& out) {
    const auto it = doc.find(key);
    if (it == doc.end()) return r.message = path + ": " + key + ": missing", false;
    if (it->second.kind != toml_doc::Value::Kind::Integer)
      return r.message = where(key) + ": expected a whole number, got " + it->second.text, false;
    out = it->second.i;
    return true;
  };
  long long format = 0, updates = 0;
  if (!integer("format", format)) return r;
  if (format != kFormat) {
    r.message = where("format") + ": must be " + std::to_string(kFormat) + ", got " + std::to_string(format);
    return r;
  }
  if (!integer("updates", updates)) return r;
  if (updates < 0 || updates > 1000000000) {
    r.message = where("updates") + ": must be in 0..1000000000, got " + std::to_string(updates);
    return r;
  }
  const struct {
    const char* name;
    double LoadEstimate::*m;
    const char* unit;
  } fields[] = {{"Kl", &LoadEstimate::Kl, "N"}, {"Ml", &LoadEstimate::Ml, "N/m"},
                {"Ll", &LoadEstimate::Ll, "1/m"}, {"Fc", &LoadEstimate::Fc, "N"}};
  LoadEstimate L;
  for (const auto& fd : fields) {
    const auto it = doc.find(fd.name);
    if (it == doc.end()) {
      r.message = path + ": " + fd.name + ": missing";
      return r;
    }
    const toml_doc::Value& v = it->second;
    if (v.kind != toml_doc::Value::Kind::Float && v.kind != toml_doc::Value::Kind::Integer) {
      r.message = where(fd.name) + ": expected a number, got " + v.text;
      return r;
    }
    const double x = v.f, lo = range.lo.*fd.m, hi = range.hi.*fd.m;
    if (!(std::isfinite(x) && x >= lo && x <= hi)) {
      r.message = where(fd.name) + ": must be in [" + num(lo) + ", " + num(hi) + "] " + fd.unit +
                  " (controller IV's projection for this configuration), got " + v.text;
      return r;
    }
    L.*fd.m = x;
  }
  L.updates = static_cast<int>(updates);
  r.status = LoadStateRead::Status::Ok;
  r.estimate = L;
  return r;
}

std::string write_load_state(const std::string& path, const LoadEstimate& L) {
  if (!(std::isfinite(L.Kl) && std::isfinite(L.Ml) && std::isfinite(L.Ll) && std::isfinite(L.Fc)))
    return path + ": the estimate is not finite, not saved";
  if (std::string e = foreign(path, false); !e.empty()) return e;
  const std::string tmp = path + ".tmp";
  if (std::string e = foreign(tmp, true); !e.empty()) return e;
  std::remove(tmp.c_str());  // a leftover of ours, from a crash mid-write
  // O_EXCL | O_NOFOLLOW: nothing created in between (a symlink, another file) is written through.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) return tmp + ": cannot create: " + std::strerror(errno);
  std::FILE* f = ::fdopen(fd, "wb");
  if (!f) {
    ::close(fd);
    std::remove(tmp.c_str());
    return tmp + ": cannot create: " + std::strerror(errno);
  }
  const std::string text =
      std::string(kLoadStateMagic) + " at shutdown, restored at the next start\n"
      "# (docs/DEPLOY.md). fl(x1) = Kl (1 - exp(-Ll x1)) - Ml x1, Coulomb friction Fc. SI units.\n"
      "format = " + std::to_string(kFormat) + "\n"
      "Kl = " + num(L.Kl) + "  # [N]\n"
      "Ml = " + num(L.Ml) + "  # [N/m]\n"
      "Ll = " + num(L.Ll) + "  # [1/m]\n"
      "Fc = " + num(L.Fc) + "  # [N]\n"
      "updates = " + std::to_string(L.updates < 0 ? 0 : L.updates) + "  # rest points used\n";
  bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  ok = std::fflush(f) == 0 && ok;
  ok = ::fsync(fileno(f)) == 0 && ok;  // on disk before the rename makes it the file
  ok = std::fclose(f) == 0 && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    return tmp + ": write error";
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string e = std::strerror(errno);
    std::remove(tmp.c_str());
    return path + ": cannot replace: " + e;
  }
  return {};
}

}  // namespace clutchctl::runtime
