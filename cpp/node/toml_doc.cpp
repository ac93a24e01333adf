#include "node/toml_doc.hpp"

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <vector>

// Header-only (the one translation unit that includes it): clutchd needs no libtomlplusplus.so
// on the ECU, and the wheel builds from the headers alone. Formatters are not used.
#define TOML_HEADER_ONLY 1
#define TOML_ENABLE_FORMATTERS 0
// The bundled toml++ (third_party/tomlplusplus: the fixes after 3.3.0 for the inputs fuzz_config
// found). Under NDEBUG its TOML_ASSERT_ASSUME is __builtin_assume: a precondition that malformed
// text breaks would be undefined behaviour. A no-op instead: such a case, should fuzzing find
// another, still aborts where assertions are on (the fuzz and sanitizer builds) and goes on to
// toml++'s own error handling in a release build.
#define TOML_ASSUME(expr) static_cast<void>(0)
#include <toml++/toml.h>

namespace clutchctl::toml_doc {

namespace {

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::string(s.substr(a, b - a));
}

std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> out;
  std::size_t a = 0;
  while (a <= text.size()) {
    const std::size_t e = text.find('\n', a);
    out.push_back(text.substr(a, (e == std::string_view::npos ? text.size() : e) - a));
    if (e == std::string_view::npos) break;
    a = e + 1;
  }
  return out;
}

// A trailing comment outside of a "string" (for the wording of errors only).
std::string_view strip_comment(std::string_view s) {
  bool in_str = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '"' && (i == 0 || s[i - 1] != '\\')) in_str = !in_str;
    if (s[i] == '#' && !in_str) return s.substr(0, i);
  }
  return s;
}

// A key of ours: a TOML bare key, so that "table.key" names it unambiguously.
bool bare_key(std::string_view k) {
  if (k.empty()) return false;
  for (char c : k)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

// The text of a source region on its first line ("" when it is not plain ASCII up to there:
// toml++ counts columns in code points).
std::string slice(const std::vector<std::string_view>& lines, const toml::source_region& r) {
  if (r.begin.line < 1 || r.begin.line > lines.size() || r.begin.column < 1) return "";
  const std::string_view l = lines[r.begin.line - 1];
  const std::size_t a = r.begin.column - 1;
  const std::size_t b = r.end.line == r.begin.line ? r.end.column - 1 : l.size();
  if (a >= b || b > l.size()) return "";
  for (std::size_t i = 0; i < b; ++i)
    if (static_cast<unsigned char>(l[i]) >= 0x80) return "";
  return trim(l.substr(a, b - a));
}

struct Flattener {
  const std::string& file;
  const std::vector<std::string_view>& lines;
  Document doc;

  void table(const toml::table& t, const std::string& prefix) {
    for (auto&& [k, node] : t) {
      if (!bare_key(k.str()))
        throw ParseError(file + ":" + std::to_string(k.source().begin.line) + ": bad key '" + std::string(k.str()) +
                         "' (letters, digits, '_' and '-' only)");
      const std::string full = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      const toml::table* sub = node.as_table();
      if (sub && !(sub->is_inline() && sub->empty())) {
        table(*sub, full);
        continue;
      }
      Value v;
      v.line = static_cast<int>(node.source().begin.line);
      v.text = slice(lines, node.source());
      if (const auto* s = node.as_string()) {
        v.kind = Value::Kind::String;
        v.text = s->get();
      } else if (const auto* i = node.as_integer()) {
        v.kind = Value::Kind::Integer;
        v.i = i->get();
        v.f = double(v.i);
      } else if (const auto* f = node.as_floating_point()) {
        v.kind = Value::Kind::Float;
        v.f = f->get();
      } else if (const auto* b = node.as_boolean()) {
        v.kind = Value::Kind::Bool;
        v.b = b->get();
      } else {
        v.kind = Value::Kind::Other;
        if (v.text.empty()) v.text = node.is_array() ? "an array" : node.is_table() ? "a table" : "a date or time";
      }
      doc[full] = v;
    }
  }
};

// toml++'s verdict in the project's words where the old messages had them (tests and docs
// quote them): a control byte, a line without '=', a duplicate key, a malformed number. The
// line is the one toml++ points at; anything else keeps toml++'s description.
std::string wording(const std::vector<std::string_view>& lines, std::size_t n, std::size_t column,
                    const std::string& what) {
  if (n < 1 || n > lines.size()) return what;
  const std::string_view line = lines[n - 1];
  // A NUL or other control byte is no TOML (and would end a C string early: "5\0x" read as 5).
  for (char c : line)
    if ((static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\r') || c == 0x7F) {
      char b[8];
      std::snprintf(b, sizeof b, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(c)));
      return std::string("control character ") + b + " in the line";
    }
  const std::string s = trim(strip_comment(line));
  if (s.empty() || s.front() == '[') return what;
  const std::size_t eq = s.find('=');
  if (eq == std::string::npos)
    return what.find("expected '='") != std::string::npos ? "expected key = value" : what;
  // The table the line is in: the last [header] above it.
  std::string table;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const std::string h = trim(strip_comment(lines[i]));
    if (h.size() > 2 && h.front() == '[' && h.back() == ']') {
      const bool array = h.size() > 4 && h[1] == '[';
      table = trim(std::string_view(h).substr(array ? 2 : 1, h.size() - (array ? 4 : 2)));
    }
  }
  const std::string key = trim(std::string_view(s).substr(0, eq));
  const std::string full = table.empty() ? key : table + "." + key;
  if (what.find("cannot redefine") != std::string::npos) return "duplicate key " + full;
  const std::string raw = trim(std::string_view(s).substr(eq + 1));
  const std::size_t eq_column = line.find('=') + 1;
  if (column <= eq_column || raw.empty() || std::strchr("\"'[{", raw.front())) return full + ": " + what;
  // A bare literal (number, boolean, date): TOML allows '_' only between two digits (1_000);
  // anywhere else it is a typo, not a separator.
  const bool hex = raw.size() > 2 && raw[0] == '0' && (raw[1] == 'x' || raw[1] == 'X');
  auto digit = [hex](char c) {
    const auto u = static_cast<unsigned char>(c);
    return hex ? std::isxdigit(u) != 0 : std::isdigit(u) != 0;
  };
  for (std::size_t i = 0; i < raw.size(); ++i)
    if (raw[i] == '_' && !(i > 0 && i + 1 < raw.size() && digit(raw[i - 1]) && digit(raw[i + 1])))
      return full + ": '_' must sit between two digits: " + raw;
  return full + ": not a number, boolean or \"string\": " + raw;
}

}  // namespace

Document parse(const std::string& text, const std::string& filename) {
  const std::vector<std::string_view> lines = split_lines(text);
  toml::table t;
  try {
    t = toml::parse(std::string_view(text), std::string_view(filename));
  } catch (const toml::parse_error& e) {
    const toml::source_position p = e.source().begin;
    throw ParseError(filename + ":" + std::to_string(p.line) + ": " +
                     wording(lines, p.line, p.column, std::string(e.description())));
  }
  Flattener f{filename, lines, {}};
  f.table(t, "");
  return std::move(f.doc);
}

std::string read_file(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw ParseError(path + ": cannot open the file: " + std::strerror(errno));
  std::string text;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
    text.append(buf, n);
    if (text.size() > kMaxFileBytes) {
      std::fclose(f);
      throw ParseError(path + ": larger than " + std::to_string(kMaxFileBytes) + " bytes: not a configuration file");
    }
  }
  // fopen succeeds on a directory; the read is what fails (EISDIR).
  const int err = std::ferror(f) ? errno : 0;
  std::fclose(f);
  if (err) throw ParseError(path + ": cannot read the file: " + std::strerror(err));
  return text;
}

Document parse_file(const std::string& path) { return parse(read_file(path), path); }

}  // namespace clutchctl::toml_doc
