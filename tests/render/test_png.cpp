// Tests of examples/common/png.hpp: PNG signature, round trip through stb_image, atomic write and errors.
// This is the one translation unit of test_render that includes png.hpp (it compiles stb_image_write).
#include "support/fixtures.hpp"

#include "chibi/render/image.hpp"
#include "common/png.hpp"

#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wall"
#pragma GCC diagnostic ignored "-Wextra"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#endif
#if __has_include(<stb_image.h>)
#include <stb_image.h>
#else
#include <stb/stb_image.h>
#endif
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

using chibi::render::Image;
using chibi::render::Rgb;

namespace {
Image test_pattern(int w, int h) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.set(x, y, {std::uint8_t(x * 7 + y), std::uint8_t(255 - y * 3), std::uint8_t((x * y) % 251)});
  return img;
}
std::vector<unsigned char> read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("png: written files carry the PNG signature and read back to the same pixels") {
  const auto dir = chibi_test::temp_dir("render_png");
  const Image img = test_pattern(37, 23);  // odd sizes: no row padding assumptions
  const auto path = dir / "pattern.png";
  chibi::render::write_png(path, img);
  const auto bytes = read_bytes(path);
  REQUIRE(bytes.size() > 8);
  const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (int i = 0; i < 8; ++i) CHECK(bytes[std::size_t(i)] == sig[i]);
  int w = 0, h = 0, n = 0;
  unsigned char* px = stbi_load(path.string().c_str(), &w, &h, &n, 3);
  REQUIRE(px != nullptr);
  CHECK(w == 37);
  CHECK(h == 23);
  CHECK(n == 3);
  const std::vector<std::uint8_t> back(px, px + 3 * 37 * 23);
  stbi_image_free(px);
  CHECK(back == img.rgb);
  CHECK_FALSE(std::filesystem::exists(dir / "pattern.png.tmp"));
  // overwriting an existing file replaces it
  const Image flat(5, 4, Rgb{10, 20, 30});
  chibi::render::write_png(path, flat);
  px = stbi_load(path.string().c_str(), &w, &h, &n, 3);
  REQUIRE(px != nullptr);
  CHECK(w == 5);
  CHECK(px[0] == 10);
  CHECK(px[1] == 20);
  CHECK(px[2] == 30);
  stbi_image_free(px);
  // a flat picture compresses well (level 9)
  CHECK(read_bytes(path).size() < 200);
  std::filesystem::remove_all(dir);
}

TEST_CASE("png: failures throw chibi::Error(io_error) naming the path") {
  const auto dir = chibi_test::temp_dir("render_png_err");
  const auto bad = dir / "no_such_folder" / "x.png";
  try {
    chibi::render::write_png(bad, test_pattern(4, 4));
    FAIL("no throw");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::io_error);
    CHECK_MESSAGE(std::string(e.what()).find(bad.string()) != std::string::npos, e.what());
  }
  // an empty image cannot be encoded
  CHECK_THROWS_AS(chibi::render::write_png(dir / "empty.png", Image()), chibi::Error);
  CHECK_FALSE(std::filesystem::exists(dir / "empty.png"));
  // the target is a directory: the rename fails, the temporary is removed
  std::filesystem::create_directories(dir / "adir");
  CHECK_THROWS_AS(chibi::render::write_png(dir / "adir", test_pattern(4, 4)), chibi::Error);
  CHECK_FALSE(std::filesystem::exists(dir / "adir.tmp"));
  std::filesystem::remove_all(dir);
}
