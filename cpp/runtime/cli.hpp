// What clutchd and clutch-plant share at their command line and around the loop: option
// parsing (CLI11) with one clear error line (exit 2), the SIGTERM/SIGINT stop flag, the
// real-time request with its warnings, and the summary on stdout and in its file. Configure
// and exit time only: nothing here runs inside the loop (which run() only calls).
#pragma once

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "node/node_common.hpp"
#include "runtime/loop.hpp"
#include "runtime/rt.hpp"
#include "runtime/summary.hpp"

namespace clutchctl::runtime {

// The OS layer drives the pure node logic (cpp/node, its own namespace) by the node's names.
using namespace clutchctl::node;

// Set by SIGTERM / SIGINT; the loop polls it once per period and exits through the shutdown
// frame (the handler does nothing else).
inline volatile std::sig_atomic_t g_stop = 0;
extern "C" inline void clutchctl_on_stop_signal(int) { g_stop = 1; }

inline void install_stop_handlers() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = clutchctl_on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
}

// The options both programs take.
struct CommonOptions {
  std::string iface;       // --can
  std::string stats_path;  // --stats-json
  double duration = 0.0;   // --duration [s]; 0: until SIGTERM/SIGINT
  int time_scale = 1;      // --time-scale
  bool quiet = false;      // --quiet

  std::int64_t duration_ns() const noexcept { return duration > 0 ? seconds_to_ns(duration) : 0; }
};

// Command-line values of one program: every mistake is one line on stderr and exit code 2.
struct Cli {
  const char* prog;

  [[noreturn]] void usage_error(const std::string& what) const {
    std::fprintf(stderr, "%s: error: %s (see %s --help)\n", prog, what.c_str(), prog);
    std::exit(2);
  }
  double number(const std::string& opt, const char* s, double lo, double hi) const {
    char* end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s || *end != '\0' || !(v >= lo && v <= hi))
      usage_error(opt + " needs a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + s + "'");
    return v;
  }
  double seconds(const std::string& opt, const char* s) const {
    char* end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s || *end != '\0' || !(v > 0) || v > 1e7)
      usage_error(opt + " needs a positive number of seconds, got '" + s + "'");
    return v;
  }
  // A whole number: "1.5" is a mistake, not 1.
  int whole(const std::string& opt, const char* s, int lo, int hi) const {
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE || v < lo || v > hi)
      usage_error(opt + " needs a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" +
                  s + "'");
    return int(v);
  }

  // The real-time request; each refusal is a warning on stderr (the program runs anyway).
  std::vector<std::string> setup_realtime(const rt::RtRequest& req) const {
    std::vector<std::string> w = rt::setup_realtime(req);
    for (const std::string& s : w) std::fprintf(stderr, "%s: warning: %s\n", prog, s.c_str());
    return w;
  }

  // Around either program's loop: the stop flag's handlers, the real-time request (its
  // warnings go into the summary), then loop(stats) on statistics kept off the stack (the
  // lateness histogram is 80 kB), allocated after the memory lock.
  template <class Loop>
  std::unique_ptr<LoopStats> run(const rt::RtRequest& req, SummaryExtra& extra, Loop&& loop) const {
    install_stop_handlers();
    extra.node = prog;
    extra.rt_warnings = setup_realtime(req);
    auto st = std::make_unique<LoopStats>();
    loop(*st);
    return st;
  }

  // The summary: `text` on stdout unless --quiet, and json() in the --stats-json file (built
  // only when there is one). False when the file cannot be written.
  template <class Json>
  bool report(const CommonOptions& o, const std::string& text, Json&& json) const {
    if (!o.quiet) std::fputs(text.c_str(), stdout);
    return o.stats_path.empty() || write_file(o.stats_path, json());
  }

  // Writes the --stats-json file; false (with one line naming the file and the reason on
  // stderr) when it cannot. The data reach the file only at fflush / fclose (a full disk,
  // /dev/full): their failures count as much as fopen's.
  bool write_file(const std::string& path, const std::string& text) const {
    auto failed = [] { return errno ? errno : EIO; };
    FILE* f = std::fopen(path.c_str(), "w");
    int err = f ? 0 : failed();
    if (f && (std::fwrite(text.data(), 1, text.size(), f) != text.size() || std::fflush(f) != 0)) err = failed();
    if (f && std::fclose(f) != 0 && !err) err = failed();
    if (!err) return true;
    std::fprintf(stderr, "%s: error: cannot write --stats-json %s: %s\n", prog, path.c_str(), std::strerror(err));
    return false;
  }
};

// One program's command line on CLI11: the options both programs take (CommonOptions), the
// program's own added through the methods below, --help generated from their descriptions.
// Values are converted by Cli's checks, so a mistake reads as it always has (the messages are
// ours, CLI11's differ): one line "<prog>: error: <what> (see <prog> --help)" and exit 2.
class CommandLine {
 public:
  CommandLine(const Cli& cli, const std::string& description, const std::string& footer, CommonOptions& o)
      : cli_(cli), app_(description, cli.prog) {
    app_.footer(footer);
    app_.allow_extras();  // reported by parse() in our words
    app_.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);  // last one wins
    app_.get_formatter()->column_width(24);
    text("--can", o.iface, "IFACE", "SocketCAN interface (can0, vcan0)");
    seconds("--duration", o.duration, "stop after S seconds (tests); default: run until SIGTERM/SIGINT");
    text("--stats-json", o.stats_path, "FILE", "write the run summary (lateness percentiles, frames) as JSON");
    whole("--time-scale", o.time_scale, 1, 100, "tests in slow emulators only: N ms of wall clock per 1 ms period");
    flag("--quiet", o.quiet, "no summary on stdout");
    // "clutchd 0.1.0": the package's version, as `clutchctl --version` prints it.
    app_.set_version_flag("--version", std::string(cli.prog) + " " + CLUTCHCTL_VERSION, "print the version and exit");
  }

  CLI::App& app() { return app_; }
  CLI::Option* flag(const std::string& name, bool& out, const std::string& help) {
    return app_.add_flag(name, out, help);
  }
  CLI::Option* text(const std::string& name, std::string& out, const std::string& type, const std::string& help) {
    return app_.add_option(name, out, help)->type_name(type);
  }
  // A whole number in lo..hi ("1.5" is a mistake, not 1).
  CLI::Option* whole(const std::string& name, int& out, int lo, int hi, const std::string& help,
                     const std::string& type = "N") {
    return value(name, type, help, [this, name, &out, lo, hi](const std::string& s) {
      out = cli_.whole(name, s.c_str(), lo, hi);
    });
  }
  CLI::Option* number(const std::string& name, double& out, double lo, double hi, const std::string& type,
                      const std::string& help) {
    return value(name, type, help, [this, name, &out, lo, hi](const std::string& s) {
      out = cli_.number(name, s.c_str(), lo, hi);
    });
  }
  CLI::Option* seconds(const std::string& name, double& out, const std::string& help) {
    return value(name, "S", help, [this, name, &out](const std::string& s) { out = cli_.seconds(name, s.c_str()); });
  }

  // --help and --version print and exit 0; a mistake exits 2 (Cli::usage_error).
  void parse(int argc, char** argv) {
    try {
      app_.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      std::exit(app_.exit(e));
    } catch (const CLI::CallForVersion& e) {
      std::exit(app_.exit(e));
    } catch (const CLI::ArgumentMismatch& e) {
      // "--can: 1 required IFACE missing": the option is the part before the colon.
      const std::string w = e.what();
      cli_.usage_error(w.find(':') != std::string::npos ? w.substr(0, w.find(':')) + " needs a value" : w);
    } catch (const CLI::ParseError& e) {
      cli_.usage_error(e.what());
    }
    const std::vector<std::string> rest = app_.remaining();
    if (!rest.empty()) cli_.usage_error("unknown option '" + rest.front() + "'");
  }

 private:
  template <class F>
  CLI::Option* value(const std::string& name, const std::string& type, const std::string& help, F&& set) {
    return app_.add_option_function<std::string>(name, std::forward<F>(set), help)->type_name(type);
  }

  const Cli& cli_;
  CLI::App app_;
};

}  // namespace clutchctl::runtime
