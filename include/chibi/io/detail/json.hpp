#pragma once
/// @file io/detail/json.hpp
/// @brief A small strict JSON parser (RFC 8259) and compact writer for chibi's glTF reader and
/// writer: the standard library only. Objects keep their members in file order; every value keeps
/// the byte offset where it starts, for messages, and a number its literal text as read.
///
/// Strict: no comments, no trailing commas, no leading zeros, no NaN/Infinity, no control
/// characters in strings, no lone surrogates, no duplicate keys, nothing after the value (but
/// whitespace). Bounded: nesting deeper than `max_depth` (64 by default) is refused, so the
/// recursion is bounded whatever the input; every read checks the end of the text first. A number
/// too large for a double is refused; one too small becomes 0.
///
/// Writer (write, to_text): compact (no whitespace), members in order. A number read by the parser
/// is written as its literal (so an integer beyond 2^53 or a `1.0` comes back as given); one made
/// in code is written as an integer when it is one below 2^53 in magnitude, else as the shortest
/// text that reads back to the same double (std::to_chars: at most max_digits10 digits); NaN and
/// infinities are refused, as JSON has no text for them. Strings: `"` and `\` escaped, control
/// characters as \b \f \n \r \t or \u00XX, everything else as UTF-8; a string that is not valid
/// UTF-8 has its non-ASCII bytes written as '_' (the glTF JSON must be UTF-8). So for a document
/// the parser read from valid UTF-8, parse(to_text(v)) is v (offsets aside).

#include "chibi/error.hpp"
#include "chibi/io/number.hpp"

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace chibi::detail::io::json {

/// One JSON value.
struct Value {
  enum class Type { null, boolean, number, string, array, object };
  Type type = Type::null;
  bool boolean = false;
  double number = 0;
  std::string string;        ///< a string's value; a number's literal text as read ("" for one made in code)
  std::vector<Value> items;  ///< array
  std::vector<std::pair<std::string, Value>> members;  ///< object, in file order
  std::size_t offset = 0;                              ///< byte offset of the value in the text

  bool is_number() const { return type == Type::number; }
  bool is_string() const { return type == Type::string; }
  bool is_array() const { return type == Type::array; }
  bool is_object() const { return type == Type::object; }
  bool is_boolean() const { return type == Type::boolean; }
  /// The member named key of an object, or nullptr (also for a value that is not an object).
  const Value* find(std::string_view key) const {
    for (const auto& m : members)
      if (m.first == key) return &m.second;
    return nullptr;
  }
};

/// "object", "array", ...: for messages.
inline const char* type_name(Value::Type t) {
  switch (t) {
    case Value::Type::null:
      return "null";
    case Value::Type::boolean:
      return "a boolean";
    case Value::Type::number:
      return "a number";
    case Value::Type::string:
      return "a string";
    case Value::Type::array:
      return "an array";
    case Value::Type::object:
      return "an object";
  }
  return "a value";
}

/// The parser; use parse().
class Parser {
 public:
  Parser(std::string_view text, const char* fn, std::string source, std::size_t max_depth)
      : s_(text), fn_(fn), source_(std::move(source)), max_depth_(max_depth) {}

  Value document() {
    if (s_.size() >= 3 && s_.substr(0, 3) == "\xEF\xBB\xBF") i_ = 3;  // a byte order mark
    Value v = value(0);
    ws();
    if (i_ != s_.size()) error("unexpected text after the JSON value");
    return v;
  }

 private:
  std::string_view s_;
  const char* fn_;
  std::string source_;
  std::size_t max_depth_;
  std::size_t i_ = 0;

  [[noreturn]] void error(const std::string& what) const {
    fail(ErrorCode::parse_error, fn_, "bad JSON at byte ", i_, ": ", what, " (", source_, ")");
  }
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  bool at(char c) const { return i_ < s_.size() && s_[i_] == c; }
  void expect(char c, const char* what) {
    ws();
    if (!at(c)) error(i_ < s_.size() ? std::string("expected ") + what : std::string("the text ends early"));
    ++i_;
  }
  void literal(std::string_view word) {
    if (s_.substr(i_, word.size()) != word) error("unknown literal");
    i_ += word.size();
  }

  Value value(std::size_t depth) {
    ws();
    if (i_ >= s_.size()) error("the text ends early, a value was expected");
    Value v;
    v.offset = i_;
    const char c = s_[i_];
    if (c == '{' || c == '[') {
      if (depth >= max_depth_) error("nested deeper than " + std::to_string(max_depth_) + " levels");
      ++i_;
      ws();
      const char close = c == '{' ? '}' : ']';
      v.type = c == '{' ? Value::Type::object : Value::Type::array;
      if (at(close)) {
        ++i_;
        return v;
      }
      for (;;) {
        if (c == '{') {
          ws();
          if (!at('"')) error("expected a member name (a string)");
          std::string key = string_literal();
          for (const auto& m : v.members)
            if (m.first == key) error("the key \"" + key.substr(0, 40) + "\" appears twice in an object");
          expect(':', "':' after a member name");
          v.members.emplace_back(std::move(key), value(depth + 1));
        } else {
          v.items.push_back(value(depth + 1));
        }
        ws();
        if (at(',')) {
          ++i_;
          continue;
        }
        if (at(close)) {
          ++i_;
          return v;
        }
        error(i_ >= s_.size() ? std::string("the text ends early") : std::string("expected ',' or '") + close + "'");
      }
    }
    if (c == '"') {
      v.type = Value::Type::string;
      v.string = string_literal();
    } else if (c == 't' || c == 'f') {
      v.type = Value::Type::boolean;
      v.boolean = c == 't';
      literal(c == 't' ? "true" : "false");
    } else if (c == 'n') {
      literal("null");
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      v.type = Value::Type::number;
      v.number = number();
      v.string.assign(s_.data() + v.offset, i_ - v.offset);
    } else {
      error("unexpected character");
    }
    return v;
  }

  static bool digit(char c) { return c >= '0' && c <= '9'; }

  double number() {
    const std::size_t b = i_;
    if (at('-')) ++i_;
    if (at('0')) {
      ++i_;
    } else if (i_ < s_.size() && digit(s_[i_])) {
      while (i_ < s_.size() && digit(s_[i_])) ++i_;
    } else {
      error("a number needs a digit");
    }
    if (at('.')) {
      ++i_;
      if (!(i_ < s_.size() && digit(s_[i_]))) error("a number needs a digit after '.'");
      while (i_ < s_.size() && digit(s_[i_])) ++i_;
    }
    bool negative_exponent = false;
    if (at('e') || at('E')) {
      ++i_;
      if (at('+') || at('-')) negative_exponent = s_[i_++] == '-';
      if (!(i_ < s_.size() && digit(s_[i_]))) error("a number needs a digit in its exponent");
      while (i_ < s_.size() && digit(s_[i_])) ++i_;
    }
    double x = 0;
    const auto r = chibi::io::from_chars_real(s_.data() + b, s_.data() + i_, x);
    if (r.ec == std::errc::result_out_of_range && negative_exponent) return s_[b] == '-' ? -0.0 : 0.0;
    if (r.ec != std::errc() || r.ptr != s_.data() + i_ || !std::isfinite(x)) error("a number out of range");
    return x;
  }

  unsigned hex4() {
    if (s_.size() - i_ < 4) error("the text ends inside a \\u escape");
    unsigned u = 0;
    for (int k = 0; k < 4; ++k) {
      const char h = s_[i_++];
      u <<= 4;
      if (h >= '0' && h <= '9')
        u |= static_cast<unsigned>(h - '0');
      else if (h >= 'a' && h <= 'f')
        u |= static_cast<unsigned>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F')
        u |= static_cast<unsigned>(h - 'A' + 10);
      else
        error("a \\u escape needs 4 hexadecimal digits");
    }
    return u;
  }

  static void utf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  std::string string_literal() {
    ++i_;  // the opening quote
    std::string out;
    for (;;) {
      if (i_ >= s_.size()) error("the text ends inside a string");
      const auto c = static_cast<unsigned char>(s_[i_]);
      if (c == '"') {
        ++i_;
        return out;
      }
      if (c < 0x20) error("a control character inside a string");
      if (c != '\\') {
        out += static_cast<char>(c);
        ++i_;
        continue;
      }
      ++i_;
      if (i_ >= s_.size()) error("the text ends inside a string");
      const char e = s_[i_++];
      switch (e) {
        case '"':
        case '\\':
        case '/':
          out += e;
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          unsigned cp = hex4();
          if (cp >= 0xDC00 && cp <= 0xDFFF) error("a lone low surrogate in a \\u escape");
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (!(s_.size() - i_ >= 2 && s_[i_] == '\\' && s_[i_ + 1] == 'u'))
              error("a high surrogate without its low surrogate");
            i_ += 2;
            const unsigned lo = hex4();
            if (!(lo >= 0xDC00 && lo <= 0xDFFF)) error("a high surrogate without its low surrogate");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          utf8(out, cp);
          break;
        }
        default:
          --i_;
          error("an unknown escape in a string");
      }
    }
  }
};

/// Parses a whole JSON text.
/// @param[in] fn the function named in messages; source the file named in them
/// @throws chibi::Error (parse_error) naming the byte offset and what is wrong.
inline Value parse(std::string_view text, const char* fn, const std::string& source, std::size_t max_depth = 64) {
  return Parser(text, fn, source, max_depth).document();
}

// === the writer

/// Whether s is valid UTF-8 (glTF's JSON must be).
inline bool valid_utf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return false;
    i += n;
  }
  return true;
}

/// Appends s as a JSON string literal (see the file comment for the escapes).
inline void append_string(std::string& out, std::string_view s) {
  const bool utf8 = valid_utf8(s);
  out += '"';
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          static const char* hex = "0123456789abcdef";
          out += "\\u00";
          out += hex[c >> 4];
          out += hex[c & 15];
        } else {
          out += c >= 0x80 && !utf8 ? '_' : ch;
        }
    }
  }
  out += '"';
}

/// Appends x as a JSON number: an integer when it is one below 2^53 in magnitude, else the
/// shortest text that reads back to x.
/// @throws chibi::Error (invalid_argument) for NaN or an infinity, naming `fn`.
inline void append_number(std::string& out, double x, const char* fn = "json::write") {
  if (!std::isfinite(x)) fail(ErrorCode::invalid_argument, fn, "a number that is not finite has no JSON text");
  char buf[64];
  std::to_chars_result r{};
  if (x == std::floor(x) && std::abs(x) < 9007199254740992.0) {
    if (x == 0 && std::signbit(x)) {
      out += "-0";
      return;
    }
    r = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(x));
  } else {
    r = std::to_chars(buf, buf + sizeof buf, x);
  }
  out.append(buf, r.ptr);
}

/// Whether a number's `string` is its literal: it reads back to its value, bit for bit (a number
/// changed in code after it was read is written from its value).
inline bool literal_of(const Value& v) {
  if (v.string.empty() || !std::isfinite(v.number)) return false;
  double y = 0;
  const auto r = chibi::io::from_chars_real(v.string.data(), v.string.data() + v.string.size(), y);
  return r.ec == std::errc() && r.ptr == v.string.data() + v.string.size() && y == v.number &&
         std::signbit(y) == std::signbit(v.number);
}

/// Appends v as compact JSON text (see the file comment).
/// @throws chibi::Error (invalid_argument) for a non-finite number made in code; a value nested
///         deeper than max_depth (64) levels, naming `fn`.
inline void write(const Value& v, std::string& out, const char* fn = "json::write", std::size_t depth = 0,
                  std::size_t max_depth = 64) {
  switch (v.type) {
    case Value::Type::null:
      out += "null";
      return;
    case Value::Type::boolean:
      out += v.boolean ? "true" : "false";
      return;
    case Value::Type::number:
      if (literal_of(v))
        out += v.string;  // the literal as read (the parser checked its grammar)
      else
        append_number(out, v.number, fn);
      return;
    case Value::Type::string:
      append_string(out, v.string);
      return;
    case Value::Type::array:
    case Value::Type::object:
      break;
  }
  if (depth >= max_depth)
    fail(ErrorCode::invalid_argument, fn, "a JSON value nested deeper than ", max_depth, " levels");
  const bool object = v.type == Value::Type::object;
  out += object ? '{' : '[';
  const std::size_t n = object ? v.members.size() : v.items.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (k) out += ',';
    if (object) {
      append_string(out, v.members[k].first);
      out += ':';
    }
    write(object ? v.members[k].second : v.items[k], out, fn, depth + 1, max_depth);
  }
  out += object ? '}' : ']';
}

/// v as compact JSON text.
/// @throws as write.
inline std::string to_text(const Value& v, const char* fn = "json::write") {
  std::string out;
  write(v, out, fn);
  return out;
}

}  // namespace chibi::detail::io::json
