#pragma once
/// @file render/raster.hpp
/// @brief A small headless software renderer: orthographic cameras, a z-buffer triangle
/// rasterizer with Lambert shading, an image-space outline pass, and overlays (bones, joints, dots).
///
/// Conventions. World units are the mesh's. A Camera maps a world point p to continuous pixel
/// coordinates (x to the right, y down) and a depth that grows towards the viewer:
///     x = cx + s (p - c) . right,   y = cy - s (p - c) . up,   depth = (p - c) . toward
/// with s = pixels_per_unit. The default character frame is up = +Y, front = +Z (the character
/// faces +Z, its left is up x front = +X). The front view looks at the character's face, along
/// -front (right = +X on screen); the side view looks from the character's left (+X) along -X
/// (the character faces the left of the picture).
///
/// Rasterization is exact: vertices are snapped to 1/256 pixel, edge functions are evaluated in
/// 64-bit integers and a top-left fill rule is used, so meshes have no cracks and no pixel is
/// covered twice by one surface; a pixel is covered when its centre is inside a triangle. Depth
/// ties keep the triangle drawn first. Everything is single-threaded and deterministic.
///
/// Shading is two-sided Lambert with a key light, a fill light and ambient light, the lights
/// fixed in camera space (so every view is lit alike): smooth (per-vertex normals, Gouraud) or flat
/// (face normals). Faces seen from behind are shaded with their normal reversed, so open meshes and
/// meshes with inverted orientation still look right.

#include "chibi/error.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/render/image.hpp"
#include "chibi/skeleton/skeleton.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

namespace chibi::render {

/// @brief The two standard views of a character (see the file comment).
enum class View { front, side };

/// @brief An orthographic camera (see the file comment for the projection).
struct Camera {
  Eigen::Vector3d right{1, 0, 0};   ///< world direction shown to the right
  Eigen::Vector3d up{0, 1, 0};      ///< world direction shown upwards
  Eigen::Vector3d toward{0, 0, 1};  ///< world direction pointing at the viewer (right x up)
  Eigen::Vector3d center{0, 0, 0};  ///< world point shown at pixel coordinates (cx, cy)
  double cx = 0, cy = 0;            ///< continuous pixel coordinates of center
  double pixels_per_unit = 1;       ///< scale: pixels per world unit (same on both axes)

  /// @brief (x, y, depth) of a world point: pixel coordinates and depth (larger = nearer).
  Eigen::Vector3d project(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - center;
    return {cx + pixels_per_unit * d.dot(right), cy - pixels_per_unit * d.dot(up), d.dot(toward)};
  }
};

/// @brief The camera basis of a standard view of a character standing along `up`, facing `front`.
/// @param[in] view   View::front (looks along -front) or View::side (looks from the character's
///                   left, up x front, towards its right)
/// @param[in] up     the character's up axis (need not be unit length)
/// @param[in] front  the direction the character faces (made orthogonal to up)
/// @return a camera with that basis, center 0, cx = cy = 0 and scale 1 (set those yourself)
/// @throws chibi::InvalidInput (invalid_argument) if up or front is zero, non-finite, or they are parallel.
inline Camera view_camera(View view, const Eigen::Vector3d& up = Eigen::Vector3d(0, 1, 0),
                          const Eigen::Vector3d& front = Eigen::Vector3d(0, 0, 1)) {
  const char* fn = "render::view_camera";
  if (!up.allFinite() || !front.allFinite() || !(up.norm() > 0) || !(front.norm() > 0))
    detail::fail(ErrorCode::invalid_argument, fn, "up (", up.transpose(), ") and front (", front.transpose(),
                 ") must be finite and non-zero");
  const Eigen::Vector3d u = up.normalized();
  Eigen::Vector3d f = front - front.dot(u) * u;
  if (!(f.norm() > 1e-9 * front.norm()))
    detail::fail(ErrorCode::invalid_argument, fn, "front (", front.transpose(), ") is parallel to up (", up.transpose(),
                 ")");
  f.normalize();
  Camera c;
  c.up = u;
  c.toward = view == View::front ? f : Eigen::Vector3d(u.cross(f));
  c.right = c.up.cross(c.toward);
  return c;
}

/// @brief An axis-aligned rectangle of pixels [x, x + width) x [y, y + height).
struct Rect {
  int x = 0, y = 0, width = 0, height = 0;
  /// @brief The intersection with another rectangle (empty if they do not overlap).
  Rect clip(const Rect& o) const {
    const int x0 = std::max(x, o.x), y0 = std::max(y, o.y);
    const int x1 = std::min(x + width, o.x + o.width), y1 = std::min(y + height, o.y + o.height);
    return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
  }
  bool empty() const { return width <= 0 || height <= 0; }
};

/// @brief A mesh ready to draw: positions, triangles, normals computed once, optional colours.
struct RenderMesh {
  Positions<double> V;      ///< #V by 3 positions
  Triangles F;              ///< #F by 3 triangles (indices validated)
  Positions<double> N;      ///< #V by 3 unit area-weighted vertex normals (zero for isolated vertices)
  std::vector<Rgb> colors;  ///< empty (use the material colour) or #V per-vertex colours
};

/// @brief Validates a mesh and precomputes what drawing it needs (normals).
/// @param[in] V #V by 3 positions (float or double, any layout)
/// @param[in] F #F by 3 triangle indices into V
/// @param[in] colors empty or #V per-vertex colours (they replace the material colour)
/// @throws chibi::InvalidInput (invalid_mesh) naming the vertex with a non-finite coordinate or the
///         face corner with an index out of range, (invalid_argument) if V or F does not have 3
///         columns or colors has neither 0 nor #V entries.
/// An empty mesh (no vertices or no faces) is valid and draws nothing.
template <class DV, class DF>
RenderMesh prepare_mesh(const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F, std::vector<Rgb> colors = {}) {
  const char* fn = "render::prepare_mesh";
  if (V.cols() != 3 || F.cols() != 3)
    detail::fail(ErrorCode::invalid_argument, fn, "V is ", V.rows(), " by ", V.cols(), " and F is ", F.rows(), " by ",
                 F.cols(), " (expected #V by 3 and #F by 3)");
  const Eigen::Index nv = V.rows(), nf = F.rows();
  if (!colors.empty() && static_cast<Eigen::Index>(colors.size()) != nv)
    detail::fail(ErrorCode::invalid_argument, fn, "got ", colors.size(), " vertex colours for ", nv,
                 " vertices (expected 0 or #V)");
  RenderMesh m;
  m.V = V.template cast<double>();
  for (Eigen::Index i = 0; i < nv; ++i)
    if (!m.V.row(i).allFinite())
      detail::fail(ErrorCode::invalid_mesh, fn, "vertex ", i, " has a non-finite coordinate (", m.V.row(i), ")");
  m.F.resize(nf, 3);
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const auto idx = F.derived().coeff(f, k);
      if (idx < 0 || static_cast<Eigen::Index>(idx) >= nv)
        detail::fail(ErrorCode::invalid_mesh, fn, "face ", f, " corner ", k, " references vertex ", idx,
                     " but the mesh has ", nv, " vertices");
      m.F(f, k) = static_cast<int>(idx);
    }
  m.N = Positions<double>::Zero(nv, 3);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a).transpose();  // length = twice the area: area weighting
    for (int k = 0; k < 3; ++k) m.N.row(m.F(f, k)) += n;
  }
  for (Eigen::Index i = 0; i < nv; ++i) {
    const double len = m.N.row(i).norm();
    if (len > 0) m.N.row(i) /= len;
  }
  m.colors = std::move(colors);
  return m;
}

/// @brief prepare_mesh for a MeshData.
template <class Scalar>
RenderMesh prepare_mesh(const MeshData<Scalar>& mesh, std::vector<Rgb> colors = {}) {
  return prepare_mesh(mesh.V, mesh.F, std::move(colors));
}

/// @brief Light setup; directions are in camera space (right, up, toward) and need not be unit.
struct Lighting {
  double ambient = 0.20;                        ///< constant term
  double key = 0.70;                            ///< key light intensity
  double fill = 0.30;                           ///< fill light intensity
  Eigen::Vector3d key_dir{-0.45, 0.60, 0.66};   ///< towards the key light: upper left, in front
  Eigen::Vector3d fill_dir{0.70, -0.10, 0.70};  ///< towards the fill light: right, slightly below
};

/// @brief Smooth (Gouraud, vertex normals) or flat (face normals) shading.
enum class Shading { smooth, flat };

/// @brief How a mesh is drawn.
struct MeshStyle {
  Rgb color = default_mesh_color;  ///< material colour when the mesh has no per-vertex colours
  Shading shading = Shading::smooth;
  Lighting light;
};

/// @brief How a skeleton overlay is drawn (sizes in pixels).
struct SkeletonStyle {
  double bone_width = 3.0;    ///< line thickness of bones; their colour is label_color(label)
  double joint_radius = 3.5;  ///< radius of joint dots (0: no dots)
  double joint_rim = 1.2;     ///< width of the dark rim of joint dots
  Rgb joint_fill = joint_color;
  Rgb joint_rim_fill = joint_rim_color;
};

/// @brief An image with a z-buffer, drawn into by meshes, outlines and overlays.
///
/// The depth buffer holds, per pixel, the depth of the nearest mesh surface (larger = nearer) or
/// -infinity where no mesh was drawn. Overlays (segments, dots) never write depth.
class Canvas {
 public:
  /// @brief A width by height canvas filled with the background colour and an empty z-buffer.
  /// @throws chibi::InvalidInput (invalid_argument) if a size is out of range (see Image).
  Canvas(int width, int height, Rgb background = background_color)
      : image_(width, height, background),
        depth_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), empty_depth()) {}

  int width() const { return image_.width; }
  int height() const { return image_.height; }
  /// @brief The whole canvas as a Rect.
  Rect bounds() const { return {0, 0, image_.width, image_.height}; }
  const Image& image() const { return image_; }
  Image& image() { return image_; }
  /// @brief Moves the image out (the canvas is left empty).
  Image take_image() {
    depth_.clear();
    return std::move(image_);
  }
  /// @brief Depth of pixel (x, y): -infinity where no surface was drawn; @pre inside the canvas.
  float depth(int x, int y) const { return depth_[index(x, y)]; }
  /// @brief True when a mesh surface covers pixel (x, y).
  bool covered(int x, int y) const { return image_.contains(x, y) && depth(x, y) != empty_depth(); }
  /// @brief The depth value of uncovered pixels.
  static constexpr float empty_depth() { return -std::numeric_limits<float>::infinity(); }

  /// @brief Clears the canvas to a colour and empties the z-buffer (keeps its memory).
  void clear(Rgb background = background_color) {
    if (background.r == background.g && background.g == background.b) {
      std::fill(image_.rgb.begin(), image_.rgb.end(), background.r);
    } else {
      for (std::size_t i = 0; i < image_.rgb.size(); i += 3) {
        image_.rgb[i] = background.r;
        image_.rgb[i + 1] = background.g;
        image_.rgb[i + 2] = background.b;
      }
    }
    std::fill(depth_.begin(), depth_.end(), empty_depth());
    drawn_ = Rect{};
  }

  /// @brief Fills a rectangle (clipped to the canvas) with a colour; depth is unchanged.
  void fill_rect(const Rect& r, Rgb c) {
    const Rect q = r.clip(bounds());
    for (int y = q.y; y < q.y + q.height; ++y)
      for (int x = q.x; x < q.x + q.width; ++x) image_.set(x, y, c);
  }

  /// @brief Draws a mesh with depth test into the pixels of clip.
  /// @param[in] cam   the camera
  /// @param[in] mesh  a prepared mesh (see prepare_mesh)
  /// @param[in] style material colour, shading and lights
  /// @param[in] clip  pixels that may be written (clipped to the canvas)
  /// Triangles with a vertex projected farther than 2^20 pixels from the origin are skipped, as
  /// are triangles of zero projected area.
  void draw_mesh(const Camera& cam, const RenderMesh& mesh, const MeshStyle& style, const Rect& clip) {
    const Rect box = clip.clip(bounds());
    const Eigen::Index nv = mesh.V.rows(), nf = mesh.F.rows();
    if (box.empty() || nv == 0 || nf == 0) return;
    constexpr double sub = 256.0;  // sub-pixel steps
    constexpr double guard = 1048576.0;
    // per-vertex work, once: projection, snapped coordinates, shaded colours (front and back)
    // scratch kept in the canvas, so drawing many meshes or views reuses the memory
    // one record per vertex, contiguous, so a triangle's corners cost few cache lines
    std::vector<ScreenVertex>& sv = scratch_;
    sv.resize(static_cast<std::size_t>(nv));
    const Eigen::Vector3d lk = to_world(cam, style.light.key_dir), lf = to_world(cam, style.light.fill_dir);
    auto intensity = [&](const Eigen::Vector3d& n) {
      return style.light.ambient + style.light.key * std::max(0.0, n.dot(lk)) +
             style.light.fill * std::max(0.0, n.dot(lf));
    };
    auto base = [&](Eigen::Index v) {
      const Rgb c = mesh.colors.empty() ? style.color : mesh.colors[static_cast<std::size_t>(v)];
      return Eigen::Vector3f(c.r, c.g, c.b);
    };
    const bool smooth = style.shading == Shading::smooth;
    for (Eigen::Index v = 0; v < nv; ++v) {
      ScreenVertex& q = sv[static_cast<std::size_t>(v)];
      const Eigen::Vector3d p = cam.project(mesh.V.row(v).transpose());
      q.ok = std::abs(p.x()) < guard && std::abs(p.y()) < guard;
      q.x = q.ok ? static_cast<std::int32_t>(std::floor(p.x() * sub + 0.5)) : 0;
      q.y = q.ok ? static_cast<std::int32_t>(std::floor(p.y() * sub + 0.5)) : 0;
      q.z = p.z();
      if (smooth) {
        Eigen::Vector3d n = mesh.N.row(v).transpose();
        if (!(n.squaredNorm() > 0)) n = cam.toward;
        q.front = base(v) * static_cast<float>(intensity(n));
        q.back = base(v) * static_cast<float>(intensity(-n));
      }
    }
    const int W = image_.width;
    const std::int64_t half = static_cast<std::int64_t>(sub / 2), step = static_cast<std::int64_t>(sub);
    for (Eigen::Index f = 0; f < nf; ++f) {
      std::array<std::size_t, 3> t{static_cast<std::size_t>(mesh.F(f, 0)), static_cast<std::size_t>(mesh.F(f, 1)),
                                   static_cast<std::size_t>(mesh.F(f, 2))};
      const ScreenVertex* q[3] = {&sv[t[0]], &sv[t[1]], &sv[t[2]]};
      if (!q[0]->ok || !q[1]->ok || !q[2]->ok) continue;
      std::int64_t area = (std::int64_t{q[1]->x} - q[0]->x) * (std::int64_t{q[2]->y} - q[0]->y) -
                          (std::int64_t{q[1]->y} - q[0]->y) * (std::int64_t{q[2]->x} - q[0]->x);
      if (area == 0) continue;
      // y points down on screen, so a triangle counter-clockwise seen from the viewer has area < 0
      const bool front_facing = area < 0;
      if (area < 0) {
        std::swap(t[1], t[2]);
        std::swap(q[1], q[2]);
        area = -area;
      }
      std::array<Eigen::Vector3f, 3> col;
      if (smooth) {
        for (int k = 0; k < 3; ++k) col[static_cast<std::size_t>(k)] = front_facing ? q[k]->front : q[k]->back;
      } else {
        const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
        Eigen::Vector3d fn = (b - a).cross(c - a);
        if (fn.norm() > 0) fn.normalize();
        const float I = static_cast<float>(intensity(front_facing ? fn : Eigen::Vector3d(-fn)));
        for (int k = 0; k < 3; ++k) col[static_cast<std::size_t>(k)] = base(static_cast<Eigen::Index>(t[k])) * I;
      }
      const std::int64_t x0 = q[0]->x, y0 = q[0]->y, x1 = q[1]->x, y1 = q[1]->y, x2 = q[2]->x, y2 = q[2]->y;
      // pixel i has its centre at i * 256 + 128 in snapped units
      // floor(n / 256) for |n| < 2^40 without a division: shift a positive offset copy
      auto floor_div = [](std::int64_t n) {
        return static_cast<int>(
            static_cast<std::int64_t>(static_cast<std::uint64_t>(n + (std::int64_t{1} << 40)) >> 8) -
            (std::int64_t{1} << 32));
      };
      auto first_pixel = [&](std::int64_t lo) { return floor_div(lo - half + step - 1); };
      auto last_pixel = [&](std::int64_t hi) { return floor_div(hi - half); };
      const int px0 = std::max(box.x, first_pixel(std::min({x0, x1, x2})));
      const int px1 = std::min(box.x + box.width - 1, last_pixel(std::max({x0, x1, x2})));
      const int py0 = std::max(box.y, first_pixel(std::min({y0, y1, y2})));
      const int py1 = std::min(box.y + box.height - 1, last_pixel(std::max({y0, y1, y2})));
      if (px0 > px1 || py0 > py1) continue;
      grow_drawn(px0, py0, px1, py1);
      // edge function of edge a -> b at p: (bx - ax)(py - ay) - (by - ay)(px - ax); > 0 inside.
      // Top-left rule: pixels exactly on a top or left edge belong to the triangle.
      auto top_left = [](std::int64_t dx, std::int64_t dy) { return dy < 0 || (dy == 0 && dx > 0); };
      const std::int64_t b0 = top_left(x2 - x1, y2 - y1) ? 0 : -1;  // edge opposite vertex 0
      const std::int64_t b1 = top_left(x0 - x2, y0 - y2) ? 0 : -1;
      const std::int64_t b2 = top_left(x1 - x0, y1 - y0) ? 0 : -1;
      const std::int64_t sx = static_cast<std::int64_t>(px0) * step + half,
                         sy = static_cast<std::int64_t>(py0) * step + half;
      std::int64_t r0 = (x2 - x1) * (sy - y1) - (y2 - y1) * (sx - x1);
      std::int64_t r1 = (x0 - x2) * (sy - y2) - (y0 - y2) * (sx - x2);
      std::int64_t r2 = (x1 - x0) * (sy - y0) - (y1 - y0) * (sx - x0);
      const std::int64_t dx0 = -(y2 - y1) * step, dx1 = -(y0 - y2) * step, dx2 = -(y1 - y0) * step;
      const std::int64_t dy0 = (x2 - x1) * step, dy1 = (x0 - x2) * step, dy2 = (x1 - x0) * step;
      const double inv = 1.0 / static_cast<double>(area);
      const double z0 = q[0]->z, z1 = q[1]->z, z2 = q[2]->z;
      for (int py = py0; py <= py1; ++py, r0 += dy0, r1 += dy1, r2 += dy2) {
        std::int64_t w0 = r0, w1 = r1, w2 = r2;
        for (int px = px0; px <= px1; ++px, w0 += dx0, w1 += dx1, w2 += dx2) {
          if (w0 + b0 < 0 || w1 + b1 < 0 || w2 + b2 < 0) continue;
          const double l0 = static_cast<double>(w0) * inv, l1 = static_cast<double>(w1) * inv;
          const double l2 = 1.0 - l0 - l1;
          const float z = static_cast<float>(l0 * z0 + l1 * z1 + l2 * z2);
          const std::size_t i =
              static_cast<std::size_t>(py) * static_cast<std::size_t>(W) + static_cast<std::size_t>(px);
          if (!(z > depth_[i])) continue;
          depth_[i] = z;
          const Eigen::Vector3f c =
              static_cast<float>(l0) * col[0] + static_cast<float>(l1) * col[1] + static_cast<float>(l2) * col[2];
          std::uint8_t* o = image_.rgb.data() + 3 * i;
          for (int k = 0; k < 3; ++k) o[k] = to_byte(c[k]);
        }
      }
    }
  }

  /// @brief Darkens the edges of the drawn surfaces in clip: a covered pixel is an edge when a
  /// pixel at distance 1..width along a row or column (inside clip) is empty or farther by more
  /// than depth_threshold. So outlines lie inside silhouettes and on the near side of depth jumps.
  /// @param[in] color outline colour
  /// @param[in] depth_threshold world units, > 0
  /// @param[in] width outline width in pixels, >= 1
  /// @param[in] clip pixels considered (clipped to the canvas)
  void draw_outline(Rgb color, double depth_threshold, int width, const Rect& clip) {
    const Rect box = clip.clip(bounds());
    const Rect scan = box.clip(drawn_);  // edges are covered pixels, all inside drawn_
    if (scan.empty()) return;
    const float thr = static_cast<float>(depth_threshold);
    const int bx0 = box.x, by0 = box.y, bx1 = box.x + box.width, by1 = box.y + box.height;
    // painting changes no depth, so edges can be painted as they are found
    const std::ptrdiff_t W = image_.width;
    for (int y = scan.y; y < scan.y + scan.height; ++y) {
      const float* row = depth_.data() + index(0, y);
      const bool rows_inside = y - width >= by0 && y + width < by1;
      for (int x = scan.x; x < scan.x + scan.width; ++x) {
        const float z = row[x];
        if (z == empty_depth()) continue;
        const float limit = z - thr;  // empty neighbours (-infinity) are always below it
        bool e = false;
        if (rows_inside && x - width >= bx0 && x + width < bx1) {
          for (int d = 1; d <= width; ++d)
            e |= (row[x - d] < limit) | (row[x + d] < limit) | (row[x - d * W] < limit) | (row[x + d * W] < limit);
        } else {
          for (int d = 1; d <= width; ++d) {
            if (x - d >= bx0) e |= row[x - d] < limit;
            if (x + d < bx1) e |= row[x + d] < limit;
            if (y - d >= by0) e |= row[x - d * W] < limit;
            if (y + d < by1) e |= row[x + d * W] < limit;
          }
        }
        if (e) image_.set(x, y, color);
      }
    }
  }

  /// @brief Draws an anti-aliased segment between two pixel positions (a capsule of the given width).
  /// @param[in] a, b  (x, y, depth) as returned by Camera::project
  /// @param[in] depth_bias  +infinity (default): drawn on top of everything; finite: drawn only
  ///            where the segment's depth + depth_bias >= the z-buffer (world units)
  void draw_segment_px(const Eigen::Vector3d& a, const Eigen::Vector3d& b, Rgb color, double width, const Rect& clip,
                       double depth_bias = std::numeric_limits<double>::infinity()) {
    if (!a.allFinite() || !b.allFinite() || !(width > 0)) return;
    const double r = 0.5 * width;
    const Rect box = clip.clip(bounds());
    const int x0 = std::max(box.x, static_cast<int>(std::floor(std::min(a.x(), b.x()) - r - 1)));
    const int x1 = std::min(box.x + box.width - 1, static_cast<int>(std::ceil(std::max(a.x(), b.x()) + r + 1)));
    const int y0 = std::max(box.y, static_cast<int>(std::floor(std::min(a.y(), b.y()) - r - 1)));
    const int y1 = std::min(box.y + box.height - 1, static_cast<int>(std::ceil(std::max(a.y(), b.y()) + r + 1)));
    const Eigen::Vector2d ab(b.x() - a.x(), b.y() - a.y());
    const double len2 = ab.squaredNorm();
    const bool test = std::isfinite(depth_bias);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2d p(x + 0.5 - a.x(), y + 0.5 - a.y());
        const double t = len2 > 0 ? std::clamp(p.dot(ab) / len2, 0.0, 1.0) : 0.0;
        const double d = (p - t * ab).norm();
        const double alpha = std::clamp(r + 0.5 - d, 0.0, 1.0);
        if (alpha <= 0) continue;
        if (test && a.z() + t * (b.z() - a.z()) + depth_bias < depth(x, y)) continue;
        blend(x, y, color, alpha);
      }
  }

  /// @brief Draws a world-space segment (e.g. a bone) through a camera; see draw_segment_px.
  void draw_segment(const Camera& cam, const Eigen::Vector3d& a, const Eigen::Vector3d& b, Rgb color, double width,
                    const Rect& clip, double depth_bias = std::numeric_limits<double>::infinity()) {
    draw_segment_px(cam.project(a), cam.project(b), color, width, clip, depth_bias);
  }

  /// @brief Draws an anti-aliased dot of the given radius (pixels) at a world point, with an
  /// optional rim (rim_width > 0) in rim_color; depth_bias as in draw_segment_px.
  void draw_dot(const Camera& cam, const Eigen::Vector3d& p, Rgb color, double radius, const Rect& clip,
                double depth_bias = std::numeric_limits<double>::infinity(), double rim_width = 0,
                Rgb rim_color = joint_rim_color) {
    const Eigen::Vector3d q = cam.project(p);
    if (rim_width > 0) {
      draw_segment_px(q, q, rim_color, 2 * radius, clip, depth_bias);
      draw_segment_px(q, q, color, 2 * std::max(0.0, radius - rim_width), clip, depth_bias);
    } else {
      draw_segment_px(q, q, color, 2 * radius, clip, depth_bias);
    }
  }

  /// @brief Draws a skeleton on top: bones coloured by label (far bones first), then joint dots.
  /// @throws chibi::InvalidInput (invalid_skeleton) if a joint position is non-finite or a parent
  ///         index is out of range (the skeleton need not pass Skeleton::validate otherwise).
  template <class Scalar>
  void draw_skeleton(const Camera& cam, const Skeleton<Scalar>& skel, const SkeletonStyle& style, const Rect& clip) {
    check_skeleton(skel, "render::Canvas::draw_skeleton");
    const std::size_t n = skel.joints.size();
    std::vector<Eigen::Vector3d> P(n);
    for (std::size_t j = 0; j < n; ++j) P[j] = cam.project(skel.joints[j].position.template cast<double>());
    std::vector<std::size_t> order;
    for (std::size_t j = 0; j < n; ++j)
      if (skel.joints[j].parent >= 0) order.push_back(j);
    auto mid = [&](std::size_t j) { return P[j].z() + P[static_cast<std::size_t>(skel.joints[j].parent)].z(); };
    std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return mid(i) < mid(j); });
    for (std::size_t j : order)
      draw_segment_px(P[static_cast<std::size_t>(skel.joints[j].parent)], P[j], label_color(skel.joints[j].label),
                      style.bone_width, clip);
    if (!(style.joint_radius > 0)) return;
    std::vector<std::size_t> jo(n);
    std::iota(jo.begin(), jo.end(), std::size_t{0});
    std::stable_sort(jo.begin(), jo.end(), [&](std::size_t i, std::size_t j) { return P[i].z() < P[j].z(); });
    for (std::size_t j : jo) {
      const Eigen::Vector3d& q = P[j];
      draw_segment_px(q, q, style.joint_rim_fill, 2 * style.joint_radius, clip);
      draw_segment_px(q, q, style.joint_fill, 2 * std::max(0.0, style.joint_radius - style.joint_rim), clip);
    }
  }

  /// @brief Checks what draw_skeleton needs: finite joints and parents in range.
  template <class Scalar>
  static void check_skeleton(const Skeleton<Scalar>& skel, const char* fn) {
    const int n = static_cast<int>(skel.joints.size());
    for (int j = 0; j < n; ++j) {
      const auto& jt = skel.joints[static_cast<std::size_t>(j)];
      if (!jt.position.allFinite())
        detail::fail(ErrorCode::invalid_skeleton, fn, "joint ", j, " '", jt.name, "' has a non-finite position");
      if (jt.parent < -1 || jt.parent >= n || jt.parent == j)
        detail::fail(ErrorCode::invalid_skeleton, fn, "joint ", j, " '", jt.name, "' has parent ", jt.parent,
                     " out of range (", n, " joints)");
    }
  }

 private:
  void grow_drawn(int x0, int y0, int x1, int y1) {
    if (drawn_.empty()) {
      drawn_ = {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
      return;
    }
    const int ax = std::min(drawn_.x, x0), ay = std::min(drawn_.y, y0);
    const int bx = std::max(drawn_.x + drawn_.width - 1, x1), by = std::max(drawn_.y + drawn_.height - 1, y1);
    drawn_ = {ax, ay, bx - ax + 1, by - ay + 1};
  }
  std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(image_.width) + static_cast<std::size_t>(x);
  }
  static Eigen::Vector3d to_world(const Camera& cam, const Eigen::Vector3d& d) {
    const Eigen::Vector3d w = d.x() * cam.right + d.y() * cam.up + d.z() * cam.toward;
    return w.norm() > 0 ? Eigen::Vector3d(w.normalized()) : w;
  }
  static std::uint8_t to_byte(float v) {
    return static_cast<std::uint8_t>(static_cast<int>(std::clamp(v, 0.0f, 255.0f) + 0.5f));
  }
  void blend(int x, int y, Rgb c, double alpha) {
    std::uint8_t* o = image_.rgb.data() + image_.offset(x, y);
    const std::uint8_t in[3] = {c.r, c.g, c.b};
    for (int k = 0; k < 3; ++k)
      o[k] = static_cast<std::uint8_t>(std::lround(o[k] + alpha * (static_cast<double>(in[k]) - o[k])));
  }

  Image image_;
  std::vector<float> depth_;
  struct ScreenVertex {
    std::int32_t x = 0, y = 0;    // snapped pixel coordinates (1/256 pixel)
    double z = 0;                 // depth
    Eigen::Vector3f front, back;  // shaded colour for front- and back-facing triangles (smooth)
    bool ok = false;              // inside the guard band
  };
  std::vector<ScreenVertex> scratch_;  // kept, so drawing many meshes or views reuses the memory
  Rect drawn_;                         // bounding box of the pixels draw_mesh may have covered since the last clear
};

}  // namespace chibi::render
