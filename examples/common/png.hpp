#pragma once
/// @file examples/common/png.hpp
/// @brief Writes a chibi::render::Image as a PNG file, through stb_image_write (Debian: libstb-dev).
///
/// USE FROM ONE .cpp FILE ONLY. This header defines STB_IMAGE_WRITE_IMPLEMENTATION, so it
/// compiles stb_image_write's functions into the translation unit that includes it; including it
/// from two .cpp files of one program gives duplicate symbols at link time. (Other files can still
/// declare `void chibi::render::write_png(const std::filesystem::path&, const chibi::render::Image&);`
/// and call it.) Do not include stb_image_write.h yourself in that .cpp file.
///
/// The header is found as <stb_image_write.h> (include directory /usr/include/stb) or
/// <stb/stb_image_write.h> (the default /usr/include).

#include "chibi/error.hpp"
#include "chibi/io/file.hpp"
#include "chibi/render/image.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wall"
#pragma GCC diagnostic ignored "-Wextra"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wsign-compare"
#endif
#if __has_include(<stb_image_write.h>)
#include <stb_image_write.h>
#else
#include <stb/stb_image_write.h>
#endif
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace chibi::render {

/// @brief Encodes an image as PNG bytes in memory (zlib level 9).
/// @throws chibi::Error (io_error) if the image is empty or inconsistent or encoding fails.
inline std::vector<unsigned char> encode_png(const Image& img) {
  if (img.width <= 0 || img.height <= 0 ||
      img.rgb.size() != 3 * static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height))
    chibi::fail(ErrorCode::io_error, "write_png", "cannot encode a ", img.width, " by ", img.height,
                        " image holding ", img.rgb.size(), " bytes");
  std::vector<unsigned char> out;
  stbi_write_png_compression_level = 9;
  auto sink = [](void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<unsigned char>*>(ctx);
    const auto* p = static_cast<const unsigned char*>(data);
    v->insert(v->end(), p, p + size);
  };
  if (!stbi_write_png_to_func(sink, &out, img.width, img.height, 3, img.rgb.data(), 3 * img.width) || out.empty())
    chibi::fail(ErrorCode::io_error, "write_png", "PNG encoding of a ", img.width, " by ", img.height,
                        " image failed");
  return out;
}

/// @brief Writes an image as a PNG file with chibi's atomic writer (chibi/io/file.hpp).
/// @param[in] path the PNG file to write (its folder must exist)
/// @param[in] img  the picture
/// @throws chibi::Error (io_error) naming the path if the file cannot be written or renamed.
inline void write_png(const std::filesystem::path& path, const Image& img) {
  const std::vector<unsigned char> bytes = encode_png(img);
  chibi::io::write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), "write_png");
}

}  // namespace chibi::render
