// Controller IV's saved load estimate (clutchd's robust.state_file): the round trip, and every
// kind of bad file refused with a reason naming the file (and the key and its line).
#include <cstdio>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include "check.hpp"
#include "controller/controller.hpp"
#include "runtime/robust_state.hpp"

using namespace clutchctl;
using namespace clutchctl::runtime;

namespace {
std::string tmp_path(const char* name) {
  return "/tmp/clutchctl_test_robust_state_" + std::to_string(::getpid()) + "_" + name;
}
void write(const std::string& path, const std::string& text) {
  FILE* f = std::fopen(path.c_str(), "wb");
  CHECK(f != nullptr);
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
}
bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const ControllerParams kP = valveset_controller(1, ControllerType::Robust);
const LoadRange kRange = load_range(kP.model, kP.robust);

// A bad file of ours: the magic header line, then `text` (so its lines count from 2).
std::string bad(const std::string& text) {
  const std::string path = tmp_path("bad.toml");
  write(path, std::string(kLoadStateMagic) + "\n" + text);
  const LoadStateRead r = read_load_state(path, kRange);
  std::remove(path.c_str());
  CHECK(r.status == LoadStateRead::Status::Bad);
  CHECK(has(r.message, path));
  return r.message;
}
}  // namespace

TEST_CASE("round trip: what is written is read back bit for bit") {
  const std::string path = tmp_path("ok.toml");
  const LoadEstimate L{4123.456789012345, 21987.5, 512.25, 37.125, 999.0, 23};
  CHECK(write_load_state(path, L).empty());
  const LoadStateRead r = read_load_state(path, kRange);
  CHECK(r.status == LoadStateRead::Status::Ok);
  CHECK(r.estimate.Kl == L.Kl && r.estimate.Ml == L.Ml && r.estimate.Ll == L.Ll && r.estimate.Fc == L.Fc);
  CHECK(r.estimate.updates == 23);
  // Overwritten in place, no temporary left behind.
  CHECK(write_load_state(path, LoadEstimate{4000.0, 20000.0, 500.0, 0.0, 0.0, 0}).empty());
  CHECK(read_load_state(path, kRange).estimate.Kl == 4000.0);
  CHECK(std::fopen((path + ".tmp").c_str(), "rb") == nullptr);
  std::remove(path.c_str());
}

TEST_CASE("a missing file is Missing, an unwritable one an error, a NaN estimate never written") {
  const LoadStateRead r = read_load_state("/nonexistent/dir/state.toml", kRange);
  CHECK(r.status == LoadStateRead::Status::Missing);
  CHECK(has(r.message, "/nonexistent/dir/state.toml: cannot open"));
  CHECK(has(write_load_state("/nonexistent/dir/state.toml", LoadEstimate{4000, 2e4, 500, 0, 0, 1}),
            "cannot create"));
  const std::string path = tmp_path("nan.toml");
  CHECK(has(write_load_state(path, LoadEstimate{std::nan(""), 2e4, 500, 0, 0, 1}), "not finite"));
  CHECK(read_load_state(path, kRange).status == LoadStateRead::Status::Missing);
}

TEST_CASE("bad files: the reason, the key and the line") {
  const std::string ok = "format = 1\nKl = 4000\nMl = 20000\nLl = 500\nFc = 10\nupdates = 3\n";
  CHECK(has(bad(""), "format: missing"));
  CHECK(has(bad("garbage\n"), ":2:"));
  CHECK(has(bad("format = 2\nKl = 4000\n"), ":2: format: must be 1, got 2"));
  CHECK(has(bad("format = 1\nKl = 4000\nMl = 20000\nLl = 500\nupdates = 3\n"), "Fc: missing"));
  CHECK(has(bad("format = 1\nKl = 9000\nMl = 20000\nLl = 500\nFc = 10\nupdates = 3\n"),
            ":3: Kl: must be in [2000, 6400] N"));
  CHECK(has(bad("format = 1\nKl = nan\nMl = 20000\nLl = 500\nFc = 10\nupdates = 3\n"), ":3:"));  // the parser refuses nan
  CHECK(has(bad("format = 1\nKl = 4000\nMl = 20000\nLl = 100\nFc = 10\nupdates = 3\n"), ":5: Ll: must be in [200, 1250]"));
  CHECK(has(bad("format = 1\nKl = 4000\nMl = 20000\nLl = 500\nFc = 1000\nupdates = 3\n"), ":6: Fc: must be in [0, 400]"));
  CHECK(has(bad("format = 1\nKl = 4000\nMl = -1\nLl = 500\nFc = 10\nupdates = 3\n"), ":4: Ml"));
  CHECK(has(bad("format = 1\nKl = \"4000\"\nMl = 20000\nLl = 500\nFc = 10\nupdates = 3\n"), ":3: Kl: expected a number"));
  CHECK(has(bad("format = 1\nKl = 4000\nMl = 20000\nLl = 500\nFc = 10\nupdates = -3\n"), ":7: updates: must be in"));
  CHECK(has(bad("format = 1\nKl = 4000\nMl = 20000\nLl = 500\nFc = 10\nupdates = 2.5\n"), ":7: updates: expected a whole number"));
  CHECK(has(bad(ok + "Kx = 1\n"), ":8: Kx: unknown key"));
  // Another valveset's clutch: inside its own projection, outside this one's.
  const ControllerParams p2 = valveset_controller(2, ControllerType::Robust);
  const std::string path = tmp_path("vs2.toml");
  CHECK(write_load_state(path, LoadEstimate{1.55 * p2.model.Kl, p2.model.Ml, 2.4 * p2.model.Ll, 5.0, 0, 9}).empty());
  CHECK(read_load_state(path, load_range(p2.model, p2.robust)).status == LoadStateRead::Status::Ok);
  CHECK(read_load_state(path, kRange).status == LoadStateRead::Status::Bad);
  std::remove(path.c_str());
}

TEST_CASE("a path of another kind is Foreign: neither read nor overwritten") {
  const LoadEstimate L{4000.0, 20000.0, 500.0, 0.0, 0.0, 1};
  const std::string path = tmp_path("foreign.toml");
  for (const std::string text : {"", "garbage\n", "format = 1\nKl = 4000\n", "# clutchd\n"}) {
    write(path, text);
    const LoadStateRead r = read_load_state(path, kRange);
    CHECK(r.status == LoadStateRead::Status::Foreign);
    CHECK(has(r.message, path + ": not a controller IV state file"));
    CHECK(has(write_load_state(path, L), "not a controller IV state file"));
    FILE* f = std::fopen(path.c_str(), "rb");  // untouched
    std::string back(64, '\0');
    back.resize(std::fread(&back[0], 1, back.size(), f));
    std::fclose(f);
    CHECK(back == text);
  }
  std::remove(path.c_str());
  // A directory, a symlink (even to a file of ours), a foreign leftover .tmp.
  const std::string dir = tmp_path("dir");
  CHECK(::mkdir(dir.c_str(), 0700) == 0);
  CHECK(read_load_state(dir, kRange).status == LoadStateRead::Status::Foreign);
  CHECK(has(write_load_state(dir, L), "not a regular file"));
  ::rmdir(dir.c_str());
  const std::string ours = tmp_path("ours.toml"), link = tmp_path("link.toml");
  CHECK(write_load_state(ours, L).empty());
  CHECK(::symlink(ours.c_str(), link.c_str()) == 0);
  CHECK(read_load_state(link, kRange).status == LoadStateRead::Status::Foreign);
  CHECK(has(write_load_state(link, L), "not a regular file"));
  ::unlink(link.c_str());
  write(ours + ".tmp", "precious\n");
  CHECK(has(write_load_state(ours, L), ".tmp: not a controller IV state file"));
  std::remove((ours + ".tmp").c_str());
  // A leftover of ours (a crash mid-write: empty, or a partial file of ours) is replaced.
  write(ours + ".tmp", "");
  CHECK(write_load_state(ours, L).empty());
  write(ours + ".tmp", std::string(kLoadStateMagic) + " at shutd");
  CHECK(write_load_state(ours, L).empty());
  CHECK(read_load_state(ours, kRange).status == LoadStateRead::Status::Ok);
  std::remove(ours.c_str());
}

TEST_MAIN()
