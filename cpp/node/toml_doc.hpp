// TOML files of the deploy runtime (clutchd's configuration, controller IV's saved state) as a
// flat map "table.key" -> value with its line. toml++ parses (any TOML 1.0); this layer
// flattens its tables and words its syntax errors as "<file>:<line>: [<key>: ]<what>", in the
// project's terms where it has them (docs/DEPLOY.md "Third-party libraries"). Configure time
// only (allocates; never on the 1 ms path).
#pragma once

#include <map>
#include <stdexcept>
#include <string>

namespace clutchctl::toml_doc {

struct Value {
  // Other: an array, an empty inline table, a date or time (no key of ours takes one).
  enum class Kind { String, Integer, Float, Bool, Other } kind = Kind::String;
  std::string text;  // the string, or the literal as written
  long long i = 0;
  double f = 0.0;
  bool b = false;
  int line = 0;
};

// Thrown with "<file>:<line>: <what>" for syntax errors.
struct ParseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Flat map from "table.key" to value (nested and inline tables flattened), sorted by key.
using Document = std::map<std::string, Value>;

Document parse(const std::string& text, const std::string& filename);
// The whole file; ParseError "<path>: cannot open / read the file: <reason>" (a directory, an
// I/O error) or for a file above kMaxFileBytes (a configuration is a few kB).
constexpr std::size_t kMaxFileBytes = 1 << 20;
std::string read_file(const std::string& path);
Document parse_file(const std::string& path);

}  // namespace clutchctl::toml_doc
