#include "lib/io/json_text.h"

namespace plumb::io {

namespace {

// Index just past the string literal starting at text[begin] == '"'.
size_t SkipString(const std::string& text, size_t begin) {
  size_t i = begin + 1;
  while (i < text.size() && text[i] != '"') i += text[i] == '\\' ? 2 : 1;
  return i + 1;
}

}  // namespace

std::string PrettyJson(const nlohmann::ordered_json& value) {
  // JSON is UTF-8: bytes of a file name that are not (a non-UTF-8 name) become U+FFFD rather than
  // failing the whole report.
  const std::string text =
      value.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size());
  size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '"') {
      const size_t end = SkipString(text, i);
      out.append(text, i, end - i);
      i = end;
      continue;
    }
    if (c != '[') {
      out += c;
      ++i;
      continue;
    }
    // A flat array (no '[' or '{' before its ']') goes on one line.
    size_t j = i + 1;
    bool flat = true;
    while (j < text.size() && text[j] != ']') {
      if (text[j] == '"') {
        j = SkipString(text, j);
        continue;
      }
      if (text[j] == '[' || text[j] == '{') {
        flat = false;
        break;
      }
      ++j;
    }
    if (!flat || j >= text.size()) {
      out += c;
      ++i;
      continue;
    }
    out += '[';
    for (size_t k = i + 1; k < j;) {
      if (text[k] == '"') {
        const size_t end = SkipString(text, k);
        out.append(text, k, end - k);
        k = end;
      } else if (text[k] == '\n' || text[k] == ' ') {
        ++k;
      } else {
        out += text[k];
        if (text[k] == ',') out += ' ';
        ++k;
      }
    }
    out += ']';
    i = j + 1;
  }
  return out;
}

}  // namespace plumb::io
