#pragma once
/// @file io/number.hpp
/// @brief chibi's one number parser and formatter: locale-independent and exact (a parsed
/// decimal is the nearest float or double; a formatted number is the shortest text that reads
/// back to the same bits). Used by the mesh and skeleton readers, chibify and chibi-bench.
///
/// Decisions: std::from_chars / std::to_chars where the standard library has them for floating
/// point. Where it lacks floating from_chars (libc++ before LLVM 20, i.e. Apple's and
/// Emscripten's), Debian's libfast-float-dev is used when present, else strtod_l / strtof_l in
/// the "C" locale (correctly rounded on glibc, musl and Apple's libc).

#include <charconv>
#include <type_traits>
#include <cmath>
#include <string>
#include <string_view>
#include <system_error>

#if defined(_LIBCPP_VERSION) && !defined(CHIBI_HAVE_FLOAT_FROM_CHARS)
#if __has_include(<fast_float/fast_float.h>)
#include <fast_float/fast_float.h>
#define CHIBI_FAST_FLOAT 1
#else
#include <cerrno>
#include <clocale>
#include <cstdlib>
#include <locale.h>
#include <string>
#if __has_include(<xlocale.h>)
#include <xlocale.h>
#endif
#define CHIBI_STRTOD_L 1
#endif
#endif

namespace chibi::io {

/// @brief std::from_chars for float and double (general format), on every standard library.
/// @return as std::from_chars: ptr past the number, ec = errc() or invalid_argument or
///         result_out_of_range (x is then unchanged for invalid input).
template <class Real>
std::from_chars_result from_chars_real(const char* first, const char* last, Real& x) {
  static_assert(std::is_same_v<Real, float> || std::is_same_v<Real, double>, "chibi: float or double");
#if defined(CHIBI_FAST_FLOAT)
  const auto r = fast_float::from_chars(first, last, x);
  return {r.ptr, r.ec};
#elif defined(CHIBI_STRTOD_L)
  // strtod needs a terminated string and accepts more than from_chars (hex, leading spaces,
  // "inf"/"nan" spellings, a '+' sign): copy the token and check its first character.
  if (first == last || !((*first >= '0' && *first <= '9') || *first == '-' || *first == '.' || *first == 'i' ||
                         *first == 'I' || *first == 'n' || *first == 'N'))
    return {first, std::errc::invalid_argument};
  const std::string token(first, last);
  if (token.find_first_of("xXpP") != std::string::npos && token.find_first_of("nN") == std::string::npos)
    return {first, std::errc::invalid_argument};
  static const locale_t c_locale = newlocale(LC_ALL_MASK, "C", static_cast<locale_t>(nullptr));
  char* end = nullptr;
  errno = 0;
  const Real v = std::is_same_v<Real, float> ? static_cast<Real>(strtof_l(token.c_str(), &end, c_locale))
                                             : static_cast<Real>(strtod_l(token.c_str(), &end, c_locale));
  if (end == token.c_str()) return {first, std::errc::invalid_argument};
  const char* ptr = first + (end - token.c_str());
  if (errno == ERANGE && (std::isinf(v) || v == Real(0))) return {ptr, std::errc::result_out_of_range};
  x = v;
  return {ptr, std::errc()};
#else
  return std::from_chars(first, last, x, std::chars_format::general);
#endif
}

/// @brief Parses a whole token as a finite number (a leading '+' is accepted).
/// @return false if the text is empty, has anything after the number, or is not finite.
template <class Real>
bool parse_number(std::string_view text, Real& out) {
  const char* b = text.data();
  const char* e = text.data() + text.size();
  if (b != e && *b == '+') {
    ++b;
    if (b != e && (*b == '+' || *b == '-')) return false;
  }
  Real v = 0;
  const auto r = from_chars_real(b, e, v);
  if (r.ec != std::errc() || r.ptr != e || !std::isfinite(v)) return false;
  out = v;
  return true;
}

/// @brief Parses a whole token as an integer (a leading '+' is accepted).
inline bool parse_integer(std::string_view text, long long& out) {
  const char* b = text.data();
  const char* e = text.data() + text.size();
  if (b != e && *b == '+' && b + 1 != e && b[1] != '-') ++b;
  const auto r = std::from_chars(b, e, out, 10);
  return r.ec == std::errc() && r.ptr == e && b != e;
}

/// @brief Appends the shortest decimal text that reads back as exactly x.
template <class Number>
void append_number(std::string& out, Number x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

/// @brief The shortest decimal text that reads back as exactly x.
template <class Number>
std::string format_number(Number x) {
  std::string s;
  append_number(s, x);
  return s;
}

}  // namespace chibi::io
