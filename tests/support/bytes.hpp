#pragma once
/// @file tests/support/bytes.hpp
/// @brief Building binary test files by hand (glTF buffers): a value's bytes appended
/// (little-endian hosts) and base64, written here rather than taken from chibi's reader.
#include <cstddef>
#include <cstring>
#include <string>

namespace chibi_test {

/// @brief Appends v's bytes to s (the host's order: little-endian, as glTF).
template <class T>
void put(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}

/// @brief RFC 4648 base64 with padding.
inline std::string base64(const std::string& in) {
  const char* d = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < in.size(); i += 3) {
    unsigned t = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) t |= static_cast<unsigned char>(in[i + 1]) << 8;
    if (i + 2 < in.size()) t |= static_cast<unsigned char>(in[i + 2]);
    out += d[(t >> 18) & 63];
    out += d[(t >> 12) & 63];
    out += i + 1 < in.size() ? d[(t >> 6) & 63] : '=';
    out += i + 2 < in.size() ? d[t & 63] : '=';
  }
  return out;
}

}  // namespace chibi_test
