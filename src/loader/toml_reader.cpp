#include "loader/toml_reader.h"

#include "core/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <climits>

namespace bendray {

namespace {

std::string formatNumber(double v) { return fmt::format("{}", v); }

// A region from an override value, or from a table or key that applying an override
// created (those have no source at all). Everything parsed from the scene file carries
// the file's name as its path.
bool fromOverride(const toml::source_region& region) {
  if (region.path) return *region.path == kOverrideSource;
  return region.begin.line == 0;
}

int lineOf(const toml::source_region& region) { return static_cast<int>(region.begin.line); }

// Levenshtein distance, for "did you mean" hints on misspelt keys.
std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0u : 1u)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string trim(std::string_view s) {
  std::size_t begin = 0, end = s.size();
  while (begin < end && std::isspace(static_cast<unsigned char>(s[begin]))) ++begin;
  while (end > begin && std::isspace(static_cast<unsigned char>(s[end - 1]))) --end;
  return std::string(s.substr(begin, end - begin));
}

bool isIndex(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::string joinPath(const std::vector<std::string>& path, std::size_t count) {
  std::string out;
  for (std::size_t i = 0; i < count; ++i) out += (i ? "." : "") + path[i];
  return out;
}

[[noreturn]] void overrideError(const Override& o, const std::string& message) {
  throw InputError(std::string(kOverrideSource), 0, o.key, message + " (in --set " + o.text + ")");
}

// The position `index` names in `array`, or an error naming the override.
std::size_t elementIndex(const toml::array& array, const std::string& index, const Override& o,
                         const std::string& arrayKey) {
  if (!isIndex(index))
    overrideError(
        o, fmt::format("'{}' is an array: expected an element index, found '{}'", arrayKey, index));
  std::size_t i = 0;
  const auto [ptr, ec] = std::from_chars(index.data(), index.data() + index.size(), i);
  if (ec != std::errc() || i >= array.size())
    overrideError(o, fmt::format("index {} out of range: '{}' has {} element{}", index, arrayKey,
                                 array.size(), array.size() == 1 ? "" : "s"));
  return i;
}

// The value of an override as a TOML node: TOML syntax if it parses, else a string.
toml::table parseOverrideValue(const std::string& value) {
  try {
    toml::table parsed = toml::parse("v = " + value, std::string(kOverrideSource));
    if (parsed.size() == 1 && parsed.contains("v")) return parsed;
  } catch (const toml::parse_error&) {
    // Not TOML: a bare word, taken as a string below.
  }
  toml::table bare;
  bare.insert("v", value);  // no source: reported as an override
  return bare;
}

}  // namespace

bool Range::contains(double v) const {
  if (loOpen ? !(v > lo) : !(v >= lo)) return false;
  if (hiOpen ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::describe() const {
  const bool hasLo = lo != -kInfinity, hasHi = hi != kInfinity;
  if (hasLo && hasHi)
    return fmt::format("in {}{}, {}{}", loOpen ? "(" : "[", formatNumber(lo), formatNumber(hi),
                       hiOpen ? ")" : "]");
  if (hasLo) return fmt::format("{} {}", loOpen ? ">" : ">=", formatNumber(lo));
  if (hasHi) return fmt::format("{} {}", hiOpen ? "<" : "<=", formatNumber(hi));
  return "(any finite value)";
}

const Override* TomlDocument::overrideFor(const std::string& key) const {
  // The last override wins, as in applying them.
  for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it) {
    if (it->key == key) return &*it;
    if (it->key.size() > key.size() && it->key.compare(0, key.size(), key) == 0 &&
        it->key[key.size()] == '.')
      return &*it;  // the error is about a table the override created
    if (key.size() > it->key.size() && key.compare(0, it->key.size(), it->key) == 0 &&
        key[it->key.size()] == '.')
      return &*it;  // the error is inside a table the override set
  }
  return nullptr;
}

void TomlDocument::fail(const toml::source_region& region, const std::string& key,
                        const std::string& message) const {
  if (fromOverride(region)) {
    const Override* o = overrideFor(key);
    if (!o) throw InputError(std::string(kOverrideSource), 0, key, message);
    // Name the override's own key when the error is about a table it created.
    const std::string& reported = o->key.size() > key.size() ? o->key : key;
    throw InputError(std::string(kOverrideSource), 0, reported,
                     message + " (in --set " + o->text + ")");
  }
  throw InputError(file_, lineOf(region), key, message);
}

void TomlDocument::failAtLine(int line, const std::string& key, const std::string& message) const {
  throw InputError(file_, line, key, message);
}

std::vector<Override> parseOverrides(const std::vector<std::string>& overrides) {
  std::vector<Override> out;
  for (const std::string& text : overrides) {
    const std::size_t eq = text.find('=');
    Override o;
    o.text = text;
    o.key = trim(std::string_view(text).substr(0, eq == std::string::npos ? text.size() : eq));
    if (eq == std::string::npos)
      throw InputError(std::string(kOverrideSource), 0, o.key,
                       "expected section.key=value, found '" + text + "' (no '=')");
    o.value = trim(std::string_view(text).substr(eq + 1));
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = o.key.find('.', start);
      o.path.push_back(
          o.key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
      if (o.path.back().empty())
        throw InputError(
            std::string(kOverrideSource), 0, o.key,
            "expected section.key=value with no empty key parts, found '" + text + "'");
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    out.push_back(std::move(o));
  }
  return out;
}

void applyOverrides(toml::table& root, const std::vector<Override>& overrides) {
  for (const Override& o : overrides) {
    toml::node* parent = &root;
    for (std::size_t i = 0; i + 1 < o.path.size(); ++i) {
      const std::string& part = o.path[i];
      const std::string soFar = joinPath(o.path, i);
      toml::node* child = nullptr;
      if (auto* table = parent->as_table()) {
        child = table->get(part);
        if (!child) {
          if (isIndex(o.path[i + 1]))
            overrideError(o, fmt::format("no array '{}' to take element {} of",
                                         joinPath(o.path, i + 1), o.path[i + 1]));
          child = table->insert(part, toml::table{}).first->second.as_table();
        }
      } else if (auto* array = parent->as_array()) {
        child = array->get(elementIndex(*array, part, o, soFar));
      } else {
        overrideError(o, fmt::format("'{}' is {}, not a table", soFar, describeNode(*parent)));
      }
      parent = child;
    }
    toml::table parsed = parseOverrideValue(o.value);
    toml::node& value = *parsed.get("v");
    const std::string& last = o.path.back();
    if (auto* table = parent->as_table()) {
      value.visit([&](auto&& v) { table->insert_or_assign(last, std::move(v)); });
    } else if (auto* array = parent->as_array()) {
      const std::size_t position =
          elementIndex(*array, last, o, joinPath(o.path, o.path.size() - 1));
      value.visit([&](auto&& v) {
        array->replace(array->cbegin() + static_cast<std::ptrdiff_t>(position), std::move(v));
      });
    } else {
      overrideError(o, fmt::format("'{}' is {}, not a table", joinPath(o.path, o.path.size() - 1),
                                   describeNode(*parent)));
    }
  }
}

std::string describeNode(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: {
      std::string s = node.as_string()->get();
      if (s.size() > 40) s = s.substr(0, 37) + "...";
      return "string \"" + s + "\"";
    }
    case toml::node_type::integer: return fmt::format("integer {}", node.as_integer()->get());
    case toml::node_type::floating_point:
      return fmt::format("float {}", node.as_floating_point()->get());
    case toml::node_type::boolean:
      return node.as_boolean()->get() ? "boolean true" : "boolean false";
    case toml::node_type::array: {
      const std::size_t n = node.as_array()->size();
      return fmt::format("an array of {} element{}", n, n == 1 ? "" : "s");
    }
    case toml::node_type::table: return "a table";
    case toml::node_type::date:
    case toml::node_type::time:
    case toml::node_type::date_time: return "a date/time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

TableReader::TableReader(const TomlDocument& doc, const toml::table* table, std::string prefix,
                         int line)
    : doc_(&doc), table_(table), prefix_(std::move(prefix)), line_(line) {}

std::string TableReader::keyName(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
}

void TableReader::allowOnly(std::initializer_list<std::string_view> allowed,
                            std::string_view what) const {
  allowOnly(std::vector<std::string_view>(allowed), what);
}

void TableReader::allowOnly(const std::vector<std::string_view>& allowed,
                            std::string_view what) const {
  if (!table_) return;
  for (auto&& [key, value] : *table_) {
    const std::string_view name = key.str();
    if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
    std::string list;
    std::string_view closest;
    std::size_t best = 3;  // suggest only names at most 2 edits away
    for (std::string_view a : allowed) {
      list += (list.empty() ? "" : ", ") + std::string(a);
      const std::size_t d = editDistance(name, a);
      if (d < best) best = d, closest = a;
    }
    std::string message = fmt::format("unknown key in {}; expected one of: {}", what, list);
    if (!closest.empty()) message += fmt::format(" (did you mean '{}'?)", closest);
    doc_->fail(key.source(), keyName(name), message);
  }
}

bool TableReader::has(std::string_view key) const { return node(key) != nullptr; }

const toml::node* TableReader::node(std::string_view key) const {
  return table_ ? table_->get(key) : nullptr;
}

void TableReader::fail(std::string_view key, const std::string& message) const {
  if (const toml::node* n = node(key)) failAt(*n, keyName(key), message);
  if (table_) doc_->fail(table_->source(), keyName(key), message);
  doc_->failAtLine(line_, keyName(key), message);
}

void TableReader::failAt(const toml::node& n, const std::string& fullKey,
                         const std::string& message) const {
  doc_->fail(n.source(), fullKey, message);
}

double TableReader::numberFrom(const toml::node& n, const std::string& fullKey,
                               const Range& range) const {
  double v = 0;
  if (const auto* i = n.as_integer()) {
    v = static_cast<double>(i->get());
  } else if (const auto* f = n.as_floating_point()) {
    v = f->get();
    if (!std::isfinite(v)) failAt(n, fullKey, "expected a finite number, found " + describeNode(n));
  } else {
    failAt(n, fullKey, "expected a number, found " + describeNode(n));
  }
  if (!range.contains(v))
    failAt(n, fullKey,
           fmt::format("expected a number {}, found {}", range.describe(), formatNumber(v)));
  return v;
}

double TableReader::number(std::string_view key, double fallback, const Range& range) const {
  const toml::node* n = node(key);
  return n ? numberFrom(*n, keyName(key), range) : fallback;
}

std::optional<double> TableReader::optionalNumber(std::string_view key, const Range& range) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  return numberFrom(*n, keyName(key), range);
}

std::int64_t TableReader::integer(std::string_view key, std::int64_t fallback, std::int64_t lo,
                                  std::int64_t hi) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  const auto* i = n->as_integer();
  if (!i) failAt(*n, keyName(key), "expected an integer, found " + describeNode(*n));
  const std::int64_t v = i->get();
  if (v < lo || v > hi) {
    const std::string range = (hi == INT_MAX || hi == INT64_MAX)
                                  ? fmt::format(">= {}", lo)
                                  : fmt::format("in [{}, {}]", lo, hi);
    failAt(*n, keyName(key), fmt::format("expected an integer {}, found {}", range, v));
  }
  return v;
}

std::string TableReader::string(std::string_view key, const std::string& fallback) const {
  return optionalString(key).value_or(fallback);
}

std::optional<std::string> TableReader::optionalString(std::string_view key) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const auto* s = n->as_string();
  if (!s) failAt(*n, keyName(key), "expected a string, found " + describeNode(*n));
  return s->get();
}

dvec3 TableReader::vector3(std::string_view key, const dvec3& fallback, const Range& range,
                           bool nonZero) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  const std::string fullKey = keyName(key);
  const auto* array = n->as_array();
  if (!array || array->size() != 3)
    failAt(*n, fullKey, "expected an array of 3 numbers, found " + describeNode(*n));
  dvec3 v;
  for (int c = 0; c < 3; ++c) {
    const toml::node& element = *array->get(static_cast<std::size_t>(c));
    if (!element.is_number())
      failAt(element, fullKey,
             fmt::format("expected an array of 3 numbers, found {} as element {}",
                         describeNode(element), c));
    v[c] = numberFrom(element, fullKey, Range::any());
    if (!range.contains(v[c]))
      failAt(element, fullKey,
             fmt::format("expected components {}, found {} as element {}", range.describe(),
                         formatNumber(v[c]), c));
  }
  if (nonZero && v == dvec3(0.0)) failAt(*n, fullKey, "expected a nonzero vector, found [0, 0, 0]");
  return v;
}

dvec3 TableReader::scalarOrVector3(std::string_view key, const dvec3& fallback,
                                   const Range& range) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  if (n->is_number()) return dvec3(numberFrom(*n, keyName(key), range));
  if (n->is_array()) return vector3(key, fallback, range);
  failAt(*n, keyName(key), "expected a number or an array of 3 numbers, found " + describeNode(*n));
}

TableReader TableReader::subTable(std::string_view key) const {
  const toml::node* n = node(key);
  if (!n) return TableReader(*doc_, nullptr, keyName(key), line_);
  const auto* table = n->as_table();
  if (!table) failAt(*n, keyName(key), "expected a table, found " + describeNode(*n));
  return TableReader(*doc_, table, keyName(key), lineOf(table->source()));
}

std::vector<TableReader> TableReader::tableArray(std::string_view key) const {
  std::vector<TableReader> out;
  const toml::node* n = node(key);
  if (!n) return out;
  const auto* array = n->as_array();
  if (!array)
    failAt(*n, keyName(key),
           fmt::format("expected an array of tables ([[{}]]), found {}", keyName(key),
                       describeNode(*n)));
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& element = *array->get(i);
    const std::string elementKey = fmt::format("{}.{}", keyName(key), i);
    const auto* table = element.as_table();
    if (!table) failAt(element, elementKey, "expected a table, found " + describeNode(element));
    out.emplace_back(*doc_, table, elementKey, lineOf(table->source()));
  }
  return out;
}

}  // namespace bendray
