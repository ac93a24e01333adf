// A minimal test harness: CHECK records a failure with file and line and goes on; main()
// returns non-zero if any check failed. Enough for ctest, with no dependency to install.
#pragma once

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace check {

struct Case {
  const char* name;
  std::function<void()> fn;
};
inline std::vector<Case>& cases() {
  static std::vector<Case> c;
  return c;
}
inline int& failures() {
  static int f = 0;
  return f;
}
struct Register {
  Register(const char* n, std::function<void()> f) { cases().push_back({n, std::move(f)}); }
};
inline void fail(const char* file, int line, const std::string& what) {
  std::printf("  FAIL %s:%d: %s\n", file, line, what.c_str());
  ++failures();
}
inline std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}
inline bool close(double a, double b, double rel, double abs_tol) {
  return std::fabs(a - b) <= abs_tol + rel * std::fabs(b);
}
// The cases run in registration order; run_all(K, N) runs the K-th of N shards (1 <= K <= N):
// the cases whose index i (from 0) has i % N == K - 1, so the N shards together run each case
// once. A program registered in ctest once per shard (`PROGRAM --shard K/N`) spreads its cases
// over `ctest -j` (cpp/node/CMakeLists.txt: test_rationality under qemu-user, make ecu-test).
inline int run_all(int shard = 1, int shards = 1) {
  int failed_cases = 0, ran = 0;
  for (std::size_t i = 0; i < cases().size(); ++i) {
    if (static_cast<int>(i % static_cast<std::size_t>(shards)) != shard - 1) continue;
    const Case& c = cases()[i];
    const int before = failures();
    c.fn();
    const bool ok = failures() == before;
    failed_cases += !ok;
    ++ran;
    std::printf("[%s] %s\n", ok ? " OK " : "FAIL", c.name);
  }
  if (ran == 0 && shards > 1) {  // a shard beyond the cases would pass having run nothing
    std::printf("FAIL: shard %d/%d has no case (%zu cases)\n", shard, shards, cases().size());
    return 1;
  }
  if (shards > 1) std::printf("shard %d/%d: ", shard, shards);
  std::printf("%d passed, %d failed\n", ran - failed_cases, failed_cases);
  return failed_cases ? 1 : 0;
}
// main's arguments: none (every case), or `--shard K/N`; anything else is an error (exit 2).
inline int run_all(int argc, char** argv) {
  if (argc == 1) return run_all();
  int k = 0, n = 0;
  char end = 0;
  if (argc == 3 && std::string(argv[1]) == "--shard" &&
      std::sscanf(argv[2], "%d/%d%c", &k, &n, &end) == 2 && n >= 1 && k >= 1 && k <= n)
    return run_all(k, n);
  std::fprintf(stderr, "usage: %s [--shard K/N]  (1 <= K <= N)\n", argv[0]);
  return 2;
}

}  // namespace check

#define CHECK_CAT2(a, b) a##b
#define CHECK_CAT(a, b) CHECK_CAT2(a, b)
#define TEST_CASE(name)                                                         \
  static void CHECK_CAT(test_fn_, __LINE__)();                                  \
  static check::Register CHECK_CAT(test_reg_, __LINE__)(name, CHECK_CAT(test_fn_, __LINE__)); \
  static void CHECK_CAT(test_fn_, __LINE__)()
#define CHECK(cond) \
  do { if (!(cond)) check::fail(__FILE__, __LINE__, #cond); } while (0)
#define CHECK_CLOSE(a, b, rel, abs_tol)                                                       \
  do {                                                                                        \
    const double va_ = (a), vb_ = (b);                                                        \
    if (!check::close(va_, vb_, rel, abs_tol))                                                \
      check::fail(__FILE__, __LINE__, std::string(#a " = ") + check::fmt(va_) + " vs " #b \
                  " = " + check::fmt(vb_));                                               \
  } while (0)
#define TEST_MAIN() int main(int argc, char** argv) { return check::run_all(argc, argv); }
