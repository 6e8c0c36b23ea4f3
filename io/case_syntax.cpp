// Reading a case's text: the characters that must not reach toml++ 3.3.0 (found by fuzzing),
// then toml++ itself (Loader::parse), errors as `file:line:col: <syntax>: ...`.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>

#include "io/case_internal.h"

namespace ferro::case_detail {

namespace {

// The code points toml++ 3.3.0's whitespace classifier (is_non_ascii_horizontal_whitespace)
// sends to __builtin_unreachable, wherever its lexer looks at them: U+00A1-U+0499,
// U+2C5E-U+2FFF, U+3001-U+3057 and U+FB26-U+FEFE (child tables with no case; found by fuzzing).
// They are refused anywhere in a case file, strings included; in a string, write them as \uXXXX
// escapes. Returns {line, col, code point} of the first, or line 0.
bool toml_classifier_undefined(uint32_t c) {
  // The classifier's own arithmetic: 64 child ranges of 0x3FA code points from U+00A0; a child
  // whose bit is clear in its mask and has no case (all but 5 and 7) is undefined behaviour,
  // except for the three code points it tests first.
  if (c < 0xA0 || c > 0xFEFF || c == 0xA0 || c == 0x3000 || c == 0xFEFF) return false;
  const uint64_t child = (c - 0xA0u) / 0x3FAu;
  if ((1ull << child) & 0x7FFFFFFFFFFFF75Eull) return false;
  return child != 5 && child != 7;
}

}  // namespace

BadChar unreadable_code_point(const std::string& text) {
  int line = 1, col = 1;
  for (size_t i = 0; i < text.size();) {
    const unsigned char c0 = static_cast<unsigned char>(text[i]);
    uint32_t cp = c0;
    size_t len = 1;
    if (c0 >= 0xC0 && c0 < 0xE0 && i + 1 < text.size())
      cp = ((c0 & 0x1Fu) << 6) | (static_cast<unsigned char>(text[i + 1]) & 0x3Fu), len = 2;
    else if (c0 >= 0xE0 && c0 < 0xF0 && i + 2 < text.size())
      cp = ((c0 & 0x0Fu) << 12) | ((static_cast<unsigned char>(text[i + 1]) & 0x3Fu) << 6) |
           (static_cast<unsigned char>(text[i + 2]) & 0x3Fu),
      len = 3;
    if (toml_classifier_undefined(cp)) return {line, col, cp};
    if (c0 == '\n')
      ++line, col = 1;
    else
      ++col;
    i += len;
  }
  return {};
}

// toml++ 3.3.0 reaches __builtin_unreachable (undefined behaviour) on some non-ASCII code
// points outside strings: found by fuzzing (U+0499 in a table header, in its whitespace
// classifier). TOML 1.0 allows non-ASCII only inside strings and comments, so such input is
// rejected here, before toml++ sees it. Returns the 1-based line and column (code points) of
// the first offending byte, or line 0 if there is none.
std::pair<int, int> non_ascii_outside_strings(const std::string& text) {
  enum { Code, Comment, Basic, Literal, MlBasic, MlLiteral } st = Code;
  int line = 1, col = 1;
  bool escaped = false;
  // A quote opens a string only where TOML allows one (a key or a value starts): after '=',
  // '[', ',', '{', '.' or at the start of a line. Elsewhere (malformed input) toml++ does not
  // read a string either, and a non-ASCII character after it must be caught here too.
  char prev = '\n';  // last non-blank character in Code state
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(text[i]);
    const auto at = [&](const char* q) { return text.compare(i, 3, q) == 0; };
    const bool opens = std::strchr("=[,{.\n", prev) != nullptr;
    size_t skip = 0;  // extra bytes of a three-quote delimiter
    switch (st) {
      case Code:
        if (ch == '#')
          st = Comment;
        else if (opens && at("\"\"\""))
          st = MlBasic, skip = 2;
        else if (opens && at("'''"))
          st = MlLiteral, skip = 2;
        else if (opens && ch == '"')
          st = Basic;
        else if (opens && ch == '\'')
          st = Literal;
        else if (ch >= 0x80)
          return {line, col};
        if (ch != ' ' && ch != '\t' && ch != '\r') prev = static_cast<char>(ch);
        break;
      case Comment:
        if (ch == '\n') st = Code, prev = '\n';
        break;
      case Basic:
        if (escaped)
          escaped = false;
        else if (ch == '\\')
          escaped = true;
        else if (ch == '"' || ch == '\n')
          st = Code, prev = ch == '"' ? 'q' : '\n';
        break;
      case Literal:
        if (ch == '\'' || ch == '\n') st = Code, prev = ch == '\'' ? 'q' : '\n';
        break;
      case MlBasic:
        if (escaped)
          escaped = false;
        else if (ch == '\\')
          escaped = true;
        else if (at("\"\"\""))
          st = Code, skip = 2, prev = 'q';
        break;
      case MlLiteral:
        if (at("'''")) st = Code, skip = 2, prev = 'q';
        break;
    }
    for (size_t k = 0; k <= skip && i < text.size(); ++k, ++i) {
      const unsigned char c = static_cast<unsigned char>(text[i]);
      if (c == '\n')
        ++line, col = 1;
      else if ((c & 0xC0) != 0x80)
        ++col;
    }
    --i;
  }
  return {0, 0};
}

toml::table Loader::parse(const std::string& text) {
  if (const BadChar b = unreadable_code_point(text); b.line) {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "character U+%04X cannot be read (the TOML library, toml++ 3.3.0, misreads "
                  "U+00A1-U+0499, U+2C5E-U+3057 and U+FB26-U+FEFE); in a string write it as "
                  "\\u%04X",
                  b.cp, b.cp);
    throw CaseError(file_, b.line, b.col, "<syntax>", msg);
  }
  const auto [bad_line, bad_col] = non_ascii_outside_strings(text);
  if (bad_line)
    throw CaseError(file_, bad_line, bad_col, "<syntax>",
                    "non-ASCII character outside a string or comment (TOML allows them only "
                    "inside quotes and after #)");
  try {
    return toml::parse(text, std::string_view(file_));
  } catch (const toml::parse_error& e) {
    throw CaseError(file_, std::max<int>(1, e.source().begin.line),
                    std::max<int>(1, e.source().begin.column), "<syntax>",
                    std::string(e.description()));
  }
}

}  // namespace ferro::case_detail
