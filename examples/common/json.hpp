#pragma once
/// @file examples/common/json.hpp
/// @brief The examples' one JSON writer (chibify's --report, chibi-bench's --json).
///
/// Objects, arrays, strings, numbers, booleans and null, written in order. Strings are escaped
/// ('"', '\\', control characters; bytes that are not valid UTF-8 become U+FFFD). Numbers go
/// through chibi's own formatter, chibi::io::append_number: the shortest text that reads back to
/// the same bits, the same in every locale. A non-finite number is written as null. Containers
/// less than `wrap_depth` deep put each member on its own indented line, deeper ones stay on one.
///
///     examples::JsonWriter js;
///     js.begin_object().field("vertices", 4690).key("warnings").begin_array().value("a \"b\"");
///     js.end_array().end_object();
///     js.str();  // "{\n  \"vertices\": 4690,\n  \"warnings\": [\"a \\\"b\\\"\"]\n}\n"
///
/// The writer does not check the nesting: keys belong inside objects, and every begin_* needs its end_*.

#include <chibi/io/number.hpp>

#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace examples {

class JsonWriter {
 public:
  explicit JsonWriter(int wrap_depth = 1) : wrap_depth_(wrap_depth) {}

  JsonWriter& begin_object() { return open('{'); }
  JsonWriter& end_object() { return close('}'); }
  JsonWriter& begin_array() { return open('['); }
  JsonWriter& end_array() { return close(']'); }

  /// @brief The key of the next member of the current object.
  JsonWriter& key(std::string_view k) {
    separate();
    quote(k);
    out_ += ": ";
    after_key_ = true;
    return *this;
  }

  JsonWriter& value(std::string_view s) {
    separate();
    quote(s);
    return *this;
  }
  JsonWriter& value(const char* s) { return value(std::string_view(s)); }
  JsonWriter& value(const std::string& s) { return value(std::string_view(s)); }
  JsonWriter& value(bool b) { return literal(b ? "true" : "false"); }
  JsonWriter& null() { return literal("null"); }
  /// @brief A value that is JSON text already (e.g. a member copied from another document), as is.
  JsonWriter& raw(std::string_view json) {
    separate();
    out_ += json;
    return *this;
  }
  template <class T, std::enable_if_t<std::is_arithmetic_v<T> && !std::is_same_v<T, bool>, int> = 0>
  JsonWriter& value(T x) {
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(x)) return null();
    }
    separate();
    chibi::io::append_number(out_, x);
    return *this;
  }

  /// @brief key(k).value(v)
  template <class T>
  JsonWriter& field(std::string_view k, const T& v) {
    return key(k).value(v);
  }

  /// @brief The text so far; a finished document ends with a newline.
  const std::string& str() const { return out_; }

 private:
  struct Level {
    bool wrap, empty;
  };
  std::string out_;
  std::vector<Level> stack_;
  int wrap_depth_;
  bool after_key_ = false;

  JsonWriter& literal(const char* text) {
    separate();
    out_ += text;
    return *this;
  }

  void newline(std::size_t depth) { out_.append(1, '\n').append(2 * depth, ' '); }

  // Before a value or key: nothing after a key, else a comma after a sibling and the line break.
  void separate() {
    if (after_key_ || stack_.empty()) {
      after_key_ = false;
      return;
    }
    Level& l = stack_.back();
    if (!l.empty) out_ += l.wrap ? "," : ", ";
    if (l.wrap) newline(stack_.size());
    l.empty = false;
  }

  JsonWriter& open(char c) {
    separate();
    out_ += c;
    stack_.push_back({static_cast<int>(stack_.size()) < wrap_depth_, true});
    return *this;
  }

  JsonWriter& close(char c) {
    const Level l = stack_.back();
    stack_.pop_back();
    if (l.wrap && !l.empty) newline(stack_.size());
    out_ += c;
    if (stack_.empty()) out_ += '\n';
    return *this;
  }

  // Length of the valid UTF-8 sequence at s[i]; 0 if it is not one (overlong, surrogate, truncated).
  static std::size_t utf8_length(std::string_view s, std::size_t i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) return 1;
    const std::size_t n = c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3 : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
    if (n == 0 || i + n > s.size()) return 0;
    unsigned long cp = c & (0x7fu >> n);
    for (std::size_t k = 1; k < n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xc0) != 0x80) return 0;
      cp = (cp << 6) | (d & 0x3fu);
    }
    if (n == 3 && (cp < 0x800 || (cp >= 0xd800 && cp <= 0xdfff))) return 0;
    if (n == 4 && (cp < 0x10000 || cp > 0x10ffff)) return 0;
    return n;
  }

  void quote(std::string_view s) {
    static const char* hex = "0123456789abcdef";
    out_ += '"';
    for (std::size_t i = 0; i < s.size();) {
      const std::size_t n = utf8_length(s, i);
      const auto c = static_cast<unsigned char>(s[i]);
      if (n == 0)
        out_ += "\\ufffd";
      else if (n > 1)
        out_.append(s.substr(i, n));
      else if (c == '"' || c == '\\')
        out_.append(1, '\\').append(1, static_cast<char>(c));
      else if (c == '\n')
        out_ += "\\n";
      else if (c == '\t')
        out_ += "\\t";
      else if (c == '\r')
        out_ += "\\r";
      else if (c < 0x20)
        out_.append("\\u00").append(1, hex[c >> 4]).append(1, hex[c & 15]);
      else
        out_ += static_cast<char>(c);
      i += n == 0 ? 1 : n;
    }
    out_ += '"';
  }
};

}  // namespace examples
