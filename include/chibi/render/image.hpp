#pragma once
/// @file render/image.hpp
/// @brief RGB images and the colours of chibi's preview pictures (not part of the core library).
///
/// An Image is 8-bit RGB, 3 bytes per pixel, rows stored top to bottom (row 0 is the top of the
/// picture), pixel (x, y) at byte 3 * (y * width + x). Pixel (x, y) covers the square
/// [x, x + 1) x [y, y + 1) of continuous pixel coordinates; its centre is (x + 0.5, y + 0.5).
///
/// Colour legend of the previews (also see label_color and weight_color):
///   background          (235, 235, 235) light neutral grey        background_color
///   mesh material       (175, 188, 208) light blue-grey, shaded    default_mesh_color
///   outline             ( 45,  45,  50) near black                 outline_color
///   marked vertices     (230,  20, 190) magenta                    marked_color
///   bones by label      head red, neck orange, body gold, shoulder green, hand blue,
///                       feet purple, other teal                    label_color(BoneLabel)
///   joints              white dots with a near-black rim           joint_color / joint_rim_color
///   weights 0 -> 1      indigo -> blue -> green -> yellow -> red   weight_color(w)
///
/// The core library never includes chibi/render/*.

#include "chibi/error.hpp"
#include "chibi/skeleton/skeleton.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace chibi::render {

/// @brief An 8-bit RGB colour.
struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb& a, const Rgb& b) { return a.r == b.r && a.g == b.g && a.b == b.b; }
  friend bool operator!=(const Rgb& a, const Rgb& b) { return !(a == b); }
};

/// @brief The one background colour of every preview: light neutral grey (235, 235, 235).
inline constexpr Rgb background_color{235, 235, 235};
/// @brief Material colour of a mesh without per-vertex colours (before shading).
inline constexpr Rgb default_mesh_color{175, 188, 208};
/// @brief Colour of silhouette and depth-discontinuity outlines.
inline constexpr Rgb outline_color{45, 45, 50};
/// @brief Colour of marked (emphasis) vertices.
inline constexpr Rgb marked_color{230, 20, 190};
/// @brief Fill colour of joint dots.
inline constexpr Rgb joint_color{255, 255, 255};
/// @brief Rim colour of joint dots.
inline constexpr Rgb joint_rim_color{30, 30, 35};
/// @brief Colour of the ground line under the feet.
inline constexpr Rgb ground_color{200, 200, 200};
/// @brief Colour of the separators between the items of a preview.
inline constexpr Rgb separator_color{170, 170, 175};

/// @brief Colour of a skeleton bone by its label (the legend in the file comment).
inline Rgb label_color(BoneLabel label) noexcept {
  switch (label) {
    case BoneLabel::head:
      return {220, 40, 40};  // red
    case BoneLabel::neck:
      return {245, 140, 20};  // orange
    case BoneLabel::body:
      return {215, 175, 0};  // gold
    case BoneLabel::shoulder:
      return {40, 165, 60};  // green
    case BoneLabel::hand:
      return {30, 105, 230};  // blue
    case BoneLabel::feet:
      return {145, 55, 200};  // purple
    case BoneLabel::other:
      return {0, 160, 165};  // teal
  }
  return {0, 160, 165};
}

/// @brief Colour map for a weight w in [0, 1]: piecewise linear through indigo (0), blue (0.25),
/// green (0.5), yellow (0.75) and red (1). Values outside [0, 1] are clamped; NaN maps to black.
inline Rgb weight_color(double w) noexcept {
  if (std::isnan(w)) return {0, 0, 0};
  static constexpr double stops[5][3] = {{45, 35, 140}, {30, 130, 220}, {50, 185, 110}, {245, 200, 40}, {215, 40, 35}};
  const double t = std::clamp(w, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const double f = t - i;
  auto mix = [&](int c) {
    return static_cast<std::uint8_t>(std::lround(stops[i][c] + f * (stops[i + 1][c] - stops[i][c])));
  };
  return {mix(0), mix(1), mix(2)};
}

/// @brief Per-vertex colours of one weight column (e.g. `W.col(b)` of bone b).
/// @param[in] w #V weights (any Eigen vector expression)
/// @return #V colours, weight_color of each entry
template <class Derived>
std::vector<Rgb> weight_colors(const Eigen::MatrixBase<Derived>& w) {
  std::vector<Rgb> c(static_cast<std::size_t>(w.size()));
  for (Eigen::Index i = 0; i < w.size(); ++i)
    c[static_cast<std::size_t>(i)] = weight_color(static_cast<double>(w.derived().coeff(i)));
  return c;
}

/// @brief An 8-bit RGB image, rows top to bottom (see the file comment).
struct Image {
  int width = 0;                  ///< pixels per row
  int height = 0;                 ///< rows
  std::vector<std::uint8_t> rgb;  ///< 3 * width * height bytes, row 0 at the top

  Image() = default;
  /// @brief A width by height image filled with one colour.
  /// @throws chibi::InvalidInput (invalid_argument) if a size is negative or above 32768.
  Image(int w, int h, Rgb fill = background_color) : width(w), height(h) {
    if (w < 0 || h < 0 || w > 32768 || h > 32768)
      detail::fail(ErrorCode::invalid_argument, "render::Image", "image size ", w, " by ", h,
                   " is out of range (expected 0..32768 each)");
    rgb.assign(3 * static_cast<std::size_t>(w) * static_cast<std::size_t>(h), fill.r);
    if (fill.g != fill.r || fill.b != fill.r)
      for (std::size_t i = 0; i < rgb.size(); i += 3) {
        rgb[i + 1] = fill.g;
        rgb[i + 2] = fill.b;
      }
  }
  /// @brief True when (x, y) is a pixel of the image.
  bool contains(int x, int y) const noexcept { return x >= 0 && y >= 0 && x < width && y < height; }
  /// @brief Byte offset of pixel (x, y); @pre contains(x, y).
  std::size_t offset(int x, int y) const noexcept {
    return 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x));
  }
  /// @brief Colour of pixel (x, y); @pre contains(x, y).
  Rgb at(int x, int y) const noexcept {
    const std::size_t o = offset(x, y);
    return {rgb[o], rgb[o + 1], rgb[o + 2]};
  }
  /// @brief Sets pixel (x, y); does nothing outside the image.
  void set(int x, int y, Rgb c) noexcept {
    if (!contains(x, y)) return;
    const std::size_t o = offset(x, y);
    rgb[o] = c.r;
    rgb[o + 1] = c.g;
    rgb[o + 2] = c.b;
  }
  /// @brief Number of pixels of the rectangle [x0, x1) x [y0, y1) (clipped) whose colour differs from c.
  std::size_t count_not(Rgb c, int x0, int y0, int x1, int y1) const noexcept {
    std::size_t n = 0;
    for (int y = std::max(0, y0); y < std::min(height, y1); ++y)
      for (int x = std::max(0, x0); x < std::min(width, x1); ++x) n += at(x, y) != c ? 1 : 0;
    return n;
  }
  friend bool operator==(const Image& a, const Image& b) {
    return a.width == b.width && a.height == b.height && a.rgb == b.rgb;
  }
  friend bool operator!=(const Image& a, const Image& b) { return !(a == b); }
};

/// @brief Box-filter reduction of src by an integer factor, written into dst at (x0, y0).
/// Block (x, y) of factor by factor source pixels becomes pixel (x0 + x, y0 + y) of dst, the rounded
/// mean of the block; blocks falling outside dst and a source remainder that is not a whole block
/// are dropped.
/// @throws chibi::InvalidInput (invalid_argument) if factor is not in 1..16.
inline void downsample_into(const Image& src, int factor, Image& dst, int x0, int y0) {
  if (factor < 1 || factor > 16)
    detail::fail(ErrorCode::invalid_argument, "render::downsample", "factor ", factor, " (expected 1..16)");
  const int w = src.width / factor, h = src.height / factor;
  const int xa = std::max(0, -x0), xb = std::min(w, dst.width - x0);
  if (xa >= xb) return;
  const unsigned n = static_cast<unsigned>(factor * factor);
  const std::size_t f3 = 3 * static_cast<std::size_t>(factor);
  const std::size_t src_bytes = 3 * static_cast<std::size_t>(xb - xa) * static_cast<std::size_t>(factor);
  std::vector<unsigned> col(src_bytes);         // per source byte: the sum over the block's rows
  std::vector<std::uint8_t> mean(255 * n + 1);  // block sum -> rounded mean, without a division per byte
  for (unsigned sum = 0; sum < mean.size(); ++sum) mean[sum] = static_cast<std::uint8_t>((sum + n / 2) / n);
  for (int y = std::max(0, -y0); y < h && y0 + y < dst.height; ++y) {
    std::fill(col.begin(), col.end(), 0u);
    for (int dy = 0; dy < factor; ++dy) {
      const std::uint8_t* row = src.rgb.data() + src.offset(xa * factor, y * factor + dy);
      for (std::size_t i = 0; i < src_bytes; ++i) col[i] += row[i];
    }
    std::uint8_t* out = dst.rgb.data() + dst.offset(x0 + xa, y0 + y);
    const unsigned* c = col.data();
    for (int x = xa; x < xb; ++x, out += 3, c += f3) {
      unsigned r = 0, g = 0, b = 0;
      for (std::size_t k = 0; k < f3; k += 3) {
        r += c[k];
        g += c[k + 1];
        b += c[k + 2];
      }
      out[0] = mean[r];
      out[1] = mean[g];
      out[2] = mean[b];
    }
  }
}

/// @brief Box-filter reduction by an integer factor (anti-aliasing of a supersampled picture).
/// @param[in] img source image; its size need not be a multiple of factor (the remainder is dropped)
/// @param[in] factor 1..16
/// @return an img.width / factor by img.height / factor image; each pixel the rounded mean of its block
/// @throws chibi::InvalidInput (invalid_argument) if factor is not in 1..16.
inline Image downsample(const Image& img, int factor) {
  if (factor < 1 || factor > 16)
    detail::fail(ErrorCode::invalid_argument, "render::downsample", "factor ", factor, " (expected 1..16)");
  if (factor == 1) return img;
  Image out(img.width / factor, img.height / factor);
  downsample_into(img, factor, out, 0, 0);
  return out;
}

}  // namespace chibi::render
