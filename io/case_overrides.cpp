// The `--set key=value` overrides: Loader::apply_override walks the dotted key through the
// schema and the parsed case, then parses the value as TOML (errors point into the --set text).
#include <algorithm>
#include <cctype>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "io/case_internal.h"

namespace ferro::case_detail {

// ---- --set key=value ----

namespace {

struct PathPart {
  std::string name;
  long long index = -1;  // >= 0: `name[index]`
};

bool bare_key_char(char ch) {
  return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
}

// A value toml++ cannot parse but that reads as a plain word: taken as a string
// (`kernel=wendland`).
bool bare_word(const std::string& v) {
  if (v.empty()) return false;
  for (char ch : v)
    if (std::isspace(static_cast<unsigned char>(ch)) ||
        std::iscntrl(static_cast<unsigned char>(ch)) || std::strchr("\"'[]{},=#", ch))
      return false;
  return true;
}

}  // namespace

void Loader::apply_override(toml::table& root, const std::string& ov) {
  const size_t eq = ov.find('=');
  auto fail_set = [&](int col, const std::string& key, const std::string& msg) {
    throw CaseError(kSetSource, 1, col, key, msg);
  };
  // Key: trimmed text before '='.
  std::string key = ov.substr(0, eq == std::string::npos ? ov.size() : eq);
  key.erase(0, key.find_first_not_of(" \t"));
  key.erase(key.find_last_not_of(" \t") + 1);
  if (eq == std::string::npos)
    fail_set(1, key.empty() ? "<set>" : key, "expected key=value (got \"" + ov + "\")");
  if (key.empty()) fail_set(1, "<set>", "missing key before '=' (got \"" + ov + "\")");

  // Split `a.b[2].c` into parts.
  std::vector<PathPart> parts;
  {
    size_t i = 0;
    auto malformed = [&]() {
      fail_set(1, key,
               "malformed key: expected a dotted path like fluid.spacing or fluid.block[0].min");
    };
    while (true) {
      PathPart part;
      while (i < key.size() && bare_key_char(key[i])) part.name += key[i++];
      if (part.name.empty()) malformed();
      if (i < key.size() && key[i] == '[') {
        size_t close = key.find(']', i);
        if (close == std::string::npos || close == i + 1) malformed();
        std::string digits = key.substr(i + 1, close - i - 1);
        if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos)
          malformed();
        part.index = std::stoll(digits);
        i = close + 1;
      }
      parts.push_back(part);
      if (i == key.size()) break;
      if (key[i] != '.') malformed();
      ++i;
    }
  }

  // Walk the schema and the table; create missing tables, check indices, before parsing the value.
  const Spec* spec = &schema();
  toml::table* t = &root;
  std::string walked;
  for (size_t pi = 0; pi + 1 < parts.size(); ++pi) {
    const PathPart& part = parts[pi];
    const Spec* s = find_spec(*spec, part.name);
    const std::string here = join(walked, part.name);
    if (!s) fail_set(1, here, unknown_key_message(*spec, part.name));
    if (s->kind == Kind::Value) fail_set(1, key, "'" + here + "' is a value, not a table");
    toml::node* n = t->get(part.name);
    if (s->kind == Kind::Table) {
      if (part.index >= 0) fail_set(1, key, "'" + here + "' is a table, not an array of tables");
      if (!n) {
        t->insert_or_assign(part.name, toml::table{});
        n = t->get(part.name);
        made_by_set_[n] = Pos{kSetSource, 1, 1};
      }
      if (!n->as_table()) fail(n, here, "must be a table (got " + describe(*n) + ")");
      t = n->as_table();
      walked = here;
    } else {  // TableArray
      if (part.index < 0)
        fail_set(1, key,
                 "'" + here + "' is an array of tables: address an element as " + here + "[N]");
      const size_t size = n && n->as_array() ? n->as_array()->size() : 0;
      if (n && !n->as_array())
        fail(n, here, "must be an array of tables (got " + describe(*n) + ")");
      const std::string elem = here + "[" + std::to_string(part.index) + "]";
      if (static_cast<size_t>(part.index) >= size)
        fail_set(1, elem,
                 "index " + std::to_string(part.index) + " out of range (the case has " +
                     std::to_string(size) + " " + here + " entr" + (size == 1 ? "y" : "ies") + ")");
      toml::node& e = (*n->as_array())[static_cast<size_t>(part.index)];
      if (!e.as_table()) fail(&e, elem, "must be a table (got " + describe(e) + ")");
      t = e.as_table();
      walked = elem;
    }
    spec = s;
  }
  const PathPart& last = parts.back();
  const Spec* s = find_spec(*spec, last.name);
  const std::string here = join(walked, last.name);
  if (!s) fail_set(1, here, unknown_key_message(*spec, last.name));
  if (last.index >= 0) {
    if (s->kind != Kind::TableArray) fail_set(1, key, "'" + here + "' is not an array of tables");
    toml::node* n = t->get(last.name);
    if (n && !n->as_array()) fail(n, here, "must be an array of tables (got " + describe(*n) + ")");
    const size_t size = n ? n->as_array()->size() : 0;
    if (static_cast<size_t>(last.index) >= size)
      fail_set(1, key,
               "index " + std::to_string(last.index) + " out of range (the case has " +
                   std::to_string(size) + " " + here + " entr" + (size == 1 ? "y" : "ies") + ")");
  }

  // Value: parse `v = <value>` padded so that the value sits at its column in the --set string.
  const std::string value = ov.substr(eq + 1);
  const int col = static_cast<int>(eq) + 2;  // 1-based column of the value
  if (value.find_first_not_of(" \t") == std::string::npos)
    fail_set(col, key, "missing value after '='");
  const size_t pad = eq + 1;  // characters before the value
  toml::table doc;
  try {
    // Non-ASCII outside quotes never reaches toml++ (see non_ascii_outside_strings): such a
    // value can only be a bare word, taken as a string below.
    if (non_ascii_outside_strings(value).first || unreadable_code_point(value).line)
      throw toml::parse_error("non-ASCII character outside a string",
                              toml::source_position{1, static_cast<toml::source_index>(col)});
    doc =
        toml::parse((pad >= 3 ? "v" + std::string(pad - 3, ' ') + "= " : std::string("v=")) + value,
                    std::string_view(kSetSource));
  } catch (const toml::parse_error& e) {
    const int err_col = std::max<int>(1, e.source().begin.column);
    const std::string err = std::string(e.description());
    if (!bare_word(value)) fail_set(err_col, key, err);
    // A plain word: the same value as a literal string, its quote at the value's column.
    try {
      doc = toml::parse("v" + std::string(pad >= 2 ? pad - 2 : 0, ' ') + "='" + value + "'",
                        std::string_view(kSetSource));
    } catch (const toml::parse_error&) {
      fail_set(err_col, key, err);  // not a valid string either (e.g. bad UTF-8)
    }
  }
  if (doc.size() != 1 || !doc.get("v"))
    fail_set(col, key, "the value must be a single TOML value (got \"" + value + "\")");
  toml::node* v = doc.get("v");
  if (last.index >= 0) {
    toml::array* arr = t->get(last.name)->as_array();
    arr->replace(arr->cbegin() + last.index, std::move(*v));
  } else {
    t->insert_or_assign(last.name, std::move(*v));
  }
}

}  // namespace ferro::case_detail
