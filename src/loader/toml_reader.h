// Typed, checked reading of a parsed TOML document (toml++), for the scene loader.
// Every failure is an InputError naming the file, line and dotted key ("camera.fov",
// "objects.2.radius"), what was expected and what was found. Values that came from
// `--set` overrides are reported with file "--set" and line 0.
#pragma once

#include "core/math.h"

#include <toml++/toml.h>

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace bendray {

// Source name given to values parsed from `--set` overrides.
inline constexpr std::string_view kOverrideSource = "--set";

// An interval of allowed values, for messages ("in (0, 180)") and checks.
struct Range {
  double lo = -kInfinity;
  double hi = kInfinity;
  bool loOpen = false;
  bool hiOpen = false;

  static Range any() { return {}; }
  static Range positive() { return {0, kInfinity, true, false}; }
  static Range nonNegative() { return {0, kInfinity, false, false}; }
  static Range atLeast(double lo) { return {lo, kInfinity, false, false}; }
  static Range open(double lo, double hi) { return {lo, hi, true, true}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range closedOpen(double lo, double hi) { return {lo, hi, false, true}; }
  static Range openClosed(double lo, double hi) { return {lo, hi, true, false}; }

  bool contains(double v) const;
  std::string describe() const;  // "in (0, 180)", "> 0", ">= 1", "any"
};

// One `--set section.key=value` string, split.
struct Override {
  std::string text;               // as given
  std::string key;                // "objects.0.radius"
  std::vector<std::string> path;  // {"objects", "0", "radius"}
  std::string value;              // "3"
};

// What every reader of one document shares: the file name and the overrides applied.
class TomlDocument {
 public:
  TomlDocument(std::string file, std::vector<Override> overrides)
      : file_(std::move(file)), overrides_(std::move(overrides)) {}

  const std::string& file() const { return file_; }
  const std::vector<Override>& overrides() const { return overrides_; }

  // Throws the InputError for `key` at the place `region` marks. A region from an
  // override (or a table an override created) is reported as file "--set", line 0, with
  // the override's own key and text.
  [[noreturn]] void fail(const toml::source_region& region, const std::string& key,
                         const std::string& message) const;
  // The same where no node exists (a missing key): at `line` of the scene file.
  [[noreturn]] void failAtLine(int line, const std::string& key, const std::string& message) const;

 private:
  const Override* overrideFor(const std::string& key) const;
  std::string file_;
  std::vector<Override> overrides_;
};

// Parses `--set` strings ("section.key=value"); malformed ones are InputErrors.
std::vector<Override> parseOverrides(const std::vector<std::string>& overrides);

// Applies overrides to a parsed document, creating missing tables. Values are parsed as
// TOML (`v = VALUE`); a value that is not valid TOML is taken as a bare string. Indices
// select elements of arrays (`objects.0.radius`).
void applyOverrides(toml::table& root, const std::vector<Override>& overrides);

// "found ..." text for a node: `string "abc"`, `integer 3`, `an array of 2 elements`.
std::string describeNode(const toml::node& node);

// A view of one TOML table (possibly absent: then every key reads as its default).
class TableReader {
 public:
  TableReader(const TomlDocument& doc, const toml::table* table, std::string prefix, int line);

  const std::string& prefix() const { return prefix_; }
  bool present() const { return table_ != nullptr; }
  int line() const { return line_; }
  const toml::table* table() const { return table_; }
  std::string keyName(std::string_view key) const;  // prefix + "." + key

  // Every key of the table must be one of `allowed` (else: unknown key, with the list).
  void allowOnly(std::initializer_list<std::string_view> allowed, std::string_view what) const;
  void allowOnly(const std::vector<std::string_view>& allowed, std::string_view what) const;

  bool has(std::string_view key) const;
  const toml::node* node(std::string_view key) const;

  // Numbers: an integer is fine where a float is expected; NaN and inf are not.
  double number(std::string_view key, double fallback, const Range& range = Range::any()) const;
  std::optional<double> optionalNumber(std::string_view key,
                                       const Range& range = Range::any()) const;
  std::int64_t integer(std::string_view key, std::int64_t fallback, std::int64_t lo,
                       std::int64_t hi) const;
  std::string string(std::string_view key, const std::string& fallback) const;
  std::optional<std::string> optionalString(std::string_view key) const;
  // A 3-vector of numbers, each component in `range`; nonZero rejects the zero vector.
  dvec3 vector3(std::string_view key, const dvec3& fallback, const Range& range = Range::any(),
                bool nonZero = false) const;
  // A number (all three components the same) or a 3-vector.
  dvec3 scalarOrVector3(std::string_view key, const dvec3& fallback, const Range& range) const;

  // One of the listed words.
  template <class E>
  E choice(std::string_view key, E fallback,
           std::initializer_list<std::pair<std::string_view, E>> options) const {
    const toml::node* n = node(key);
    if (!n) return fallback;
    std::string expected = "one of ";
    for (const auto& [word, value] : options)
      expected += (expected.size() > 7 ? ", \"" : "\"") + std::string(word) + "\"";
    if (const auto* s = n->as_string()) {
      for (const auto& [word, value] : options)
        if (s->get() == word) return value;
    }
    failAt(*n, keyName(key), "expected " + expected + ", found " + describeNode(*n));
  }

  // A sub-table (`[section]` or an inline table); absent gives an absent reader.
  TableReader subTable(std::string_view key) const;
  // An array of tables (`[[objects]]`, or an array of inline tables).
  std::vector<TableReader> tableArray(std::string_view key) const;

  [[noreturn]] void fail(std::string_view key, const std::string& message) const;
  [[noreturn]] void failAt(const toml::node& node, const std::string& fullKey,
                           const std::string& message) const;

  const TomlDocument& document() const { return *doc_; }

 private:
  double numberFrom(const toml::node& n, const std::string& fullKey, const Range& range) const;
  const TomlDocument* doc_;
  const toml::table* table_;
  std::string prefix_;
  int line_;
};

}  // namespace bendray
