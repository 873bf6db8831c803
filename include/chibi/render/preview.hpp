#pragma once
/// @file render/preview.hpp
/// @brief The preview pictures of chibi: several meshes (e.g. before / after) side by side, each
/// seen from the front and from the side, all at one scale with their feet on one ground line.
///
/// Layout. Items are placed in a grid of `columns` items per row (default: all in one row); each
/// item takes two panels side by side, its front view then its side view (conventions in
/// render/raster.hpp: front = looking at the face along -front, side = from the character's left).
/// Every panel uses the same pixels-per-unit, the largest that fits every item in every view inside
/// the panel minus a margin; in each panel the item's lowest point (along up) lies on the ground
/// line `margin` pixels above the panel's bottom and its horizontal extent is centred. So a change
/// of proportions between items is a change of size in the picture. Default size: 512 by 512
/// pixels per item (1024 by 512 for a before / after pair: four 256 by 512 panels).
///
/// Each panel shows, in drawing order: a thin ground line, the mesh (z-buffer, Lambert shading,
/// per-vertex colours if given, marked vertices in marked_color), outlines, the skeleton on top
/// (bones in label_color of their label, joints as white dots; legend in render/image.hpp), and a
/// small dot on every visible marked vertex. Panels are rendered at `supersample` times the size
/// and box-filtered down (anti-aliasing).
///
/// Degenerate input: an empty item list or an item without vertices or triangles throws; a
/// non-finite vertex or joint, an index out of range, or a colour array of the wrong size throws
/// (messages name the item and the element). Triangles of zero area are simply not drawn.
/// Output is deterministic: the same input gives byte-identical images.

#include "chibi/error.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/render/image.hpp"
#include "chibi/render/raster.hpp"
#include "chibi/skeleton/skeleton.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

namespace chibi::render {

/// @brief One thing to show: a mesh, optionally coloured per vertex, with marked vertices and a skeleton.
struct PreviewItem {
  MeshData<double> mesh;                     ///< #V by 3 positions, #F by 3 triangles
  std::vector<Rgb> colors;                   ///< empty (material colour) or #V vertex colours
  std::vector<int> marked;                   ///< vertices shown in PreviewOptions::marked_color
  std::optional<Skeleton<double>> skeleton;  ///< drawn on top when present
};

/// @brief A PreviewItem holding a copy of a mesh (float or double).
template <class Scalar>
PreviewItem preview_item(const MeshData<Scalar>& mesh) {
  PreviewItem it;
  it.mesh.V = mesh.V.template cast<double>();
  it.mesh.F = mesh.F;
  return it;
}

/// @brief A PreviewItem holding a copy of a mesh and of a skeleton to draw over it.
template <class Scalar, class SkelScalar>
PreviewItem preview_item(const MeshData<Scalar>& mesh, const Skeleton<SkelScalar>& skeleton) {
  PreviewItem it = preview_item(mesh);
  it.skeleton = skeleton.template cast<double>();
  return it;
}

/// @brief A PreviewItem from Eigen matrices V (#V by 3) and F (#F by 3).
/// @throws chibi::InvalidInput (invalid_mesh) if V or F does not have 3 columns.
template <class DV, class DF>
PreviewItem preview_item(const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F) {
  if (V.cols() != 3 || F.cols() != 3)
    chibi::detail::fail(ErrorCode::invalid_mesh, "render::preview_item", "V is ", V.rows(), " by ", V.cols(),
                        " and F is ", F.rows(), " by ", F.cols(), " (expected #V by 3 and #F by 3)");
  PreviewItem it;
  it.mesh.V = V.template cast<double>();
  it.mesh.F = F.template cast<int>();
  return it;
}

/// @brief Options of preview(); sizes are in pixels of the final picture.
struct PreviewOptions {
  int width = 0;                   ///< picture width; 0: 512 per item column
  int height = 0;                  ///< picture height; 0: 512 per row of items
  int columns = 0;                 ///< items per row; 0: all items in one row
  Eigen::Vector3d up{0, 1, 0};     ///< the characters' up axis
  Eigen::Vector3d front{0, 0, 1};  ///< the direction the characters face
  int margin = 16;                 ///< free border inside every panel; the ground line is this far above the bottom
  int supersample = 2;             ///< render at this factor and box-filter down (1: no anti-aliasing)
  MeshStyle style;                 ///< material colour, shading (smooth or flat), lights
  bool outline = true;             ///< darken silhouettes and depth discontinuities
  Rgb outline_color = render::outline_color;
  double outline_depth = 6.0;  ///< a depth jump larger than this many pixel sizes is an edge
  bool ground_line = true;     ///< a thin line under the feet in every panel
  bool separators = true;      ///< a line between items
  SkeletonStyle skeleton;      ///< bone and joint sizes and colours
  Rgb marked_color = render::marked_color;
  double marked_radius = 2.0;  ///< dots on visible marked vertices (0: colour only)
  Rgb background = background_color;
  /// false: every panel has the same width (1/(2 columns) of the picture); true: panel widths follow
  /// what they show at the common scale (a T-pose's front view gets more room than its side
  /// view), so the characters come out larger. The scale stays one for all panels either way.
  bool fit_content = false;
};

/// @brief One panel of a preview: where it is, what it shows and its camera (final resolution).
struct PreviewPanel {
  Rect rect;         ///< the panel's pixels
  std::size_t item;  ///< index into the items
  View view;         ///< front or side
  Camera camera;     ///< maps the item's world coordinates to the picture's pixels
};

/// @brief The layout computed by preview_layout.
struct PreviewLayout {
  int width = 0, height = 0;         ///< picture size
  int columns = 1, rows = 1;         ///< items per row, rows of items
  double pixels_per_unit = 1;        ///< the one scale of every panel
  std::vector<PreviewPanel> panels;  ///< 2 per item: front then side, in item order
};

}  // namespace chibi::render

namespace chibi::detail {

/// @brief Validates one preview item, naming it in the message.
inline void check_preview_item(const render::PreviewItem& it, std::size_t i) {
  const char* fn = "render::preview";
  const auto& V = it.mesh.V;
  const auto& F = it.mesh.F;
  const Eigen::Index nv = V.rows();
  if (nv == 0 || F.rows() == 0)
    chibi::detail::fail(ErrorCode::invalid_mesh, fn, "item ", i, " has an empty mesh (", nv, " vertices, ", F.rows(),
                        " triangles)");
  for (Eigen::Index v = 0; v < nv; ++v)
    if (!V.row(v).allFinite())
      chibi::detail::fail(ErrorCode::invalid_mesh, fn, "item ", i, ": vertex ", v, " has a non-finite coordinate (",
                          V.row(v), ")");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= nv)
        chibi::detail::fail(ErrorCode::invalid_mesh, fn, "item ", i, ": face ", f, " corner ", k, " references vertex ",
                            F(f, k), " but the mesh has ", nv, " vertices");
  if (!it.colors.empty() && static_cast<Eigen::Index>(it.colors.size()) != nv)
    chibi::detail::fail(ErrorCode::invalid_argument, fn, "item ", i, " has ", it.colors.size(), " vertex colours for ",
                        nv, " vertices (expected 0 or #V)");
  for (std::size_t k = 0; k < it.marked.size(); ++k)
    if (it.marked[k] < 0 || it.marked[k] >= nv)
      chibi::detail::fail(ErrorCode::invalid_argument, fn, "item ", i, ": marked vertex ", it.marked[k], " (entry ", k,
                          ") is out of range (", nv, " vertices)");
  if (it.skeleton) render::Canvas::check_skeleton(*it.skeleton, fn);
}

}  // namespace chibi::detail

namespace chibi::render {

/// @brief Where every panel of a preview goes and the common scale (see the file comment).
/// @param[in] items the things to show (at least one)
/// @param[in] options sizes, axes, margin
/// @return the layout at the final resolution
/// @throws chibi::InvalidInput (invalid_argument) for no items, a negative size, columns < 0, a
///         margin that leaves no room, bad axes; (invalid_mesh, invalid_skeleton) for bad items.
inline PreviewLayout preview_layout(const std::vector<PreviewItem>& items, const PreviewOptions& options) {
  const char* fn = "render::preview";
  if (items.empty()) chibi::detail::fail(ErrorCode::invalid_argument, fn, "no items to show");
  for (std::size_t i = 0; i < items.size(); ++i) chibi::detail::check_preview_item(items[i], i);
  if (options.columns < 0 || options.width < 0 || options.height < 0 || options.margin < 0)
    chibi::detail::fail(ErrorCode::invalid_argument, fn, "width ", options.width, ", height ", options.height,
                        ", columns ", options.columns, " and margin ", options.margin, " must not be negative");
  const int n = static_cast<int>(items.size());
  const int cols = options.columns > 0 ? std::min(options.columns, n) : n;
  const int rows = (n + cols - 1) / cols;
  PreviewLayout L;
  L.columns = cols;
  L.rows = rows;
  L.width = options.width > 0 ? options.width : 512 * cols;
  L.height = options.height > 0 ? options.height : 512 * rows;
  const int pw = L.width / (2 * cols), ph = L.height / rows;
  const double aw = pw - 2.0 * options.margin, ah = ph - 2.0 * options.margin;
  if (!(aw >= 1 && ah >= 1))
    chibi::detail::fail(ErrorCode::invalid_argument, fn, "panels of ", pw, " by ", ph,
                        " pixels leave no room inside a margin of ", options.margin);
  const View views[2] = {View::front, View::side};
  Camera base[2] = {view_camera(View::front, options.up, options.front),
                    view_camera(View::side, options.up, options.front)};
  // extents along right and up of every item in every view (mesh and skeleton)
  struct Ext {
    double h0, h1, v0, v1;
  };
  std::vector<std::array<Ext, 2>> ext(items.size());
  double scale = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < items.size(); ++i)
    for (int k = 0; k < 2; ++k) {
      const double inf = std::numeric_limits<double>::infinity();
      Ext e{inf, -inf, inf, -inf};
      auto add = [&](const Eigen::Vector3d& p) {
        const double h = p.dot(base[k].right), v = p.dot(base[k].up);
        e.h0 = std::min(e.h0, h);
        e.h1 = std::max(e.h1, h);
        e.v0 = std::min(e.v0, v);
        e.v1 = std::max(e.v1, v);
      };
      for (Eigen::Index v = 0; v < items[i].mesh.V.rows(); ++v) add(items[i].mesh.V.row(v).transpose());
      if (items[i].skeleton)
        for (const auto& j : items[i].skeleton->joints) add(j.position);
      ext[i][static_cast<std::size_t>(k)] = e;
      if (e.h1 - e.h0 > 0) scale = std::min(scale, aw / (e.h1 - e.h0));
      if (e.v1 - e.v0 > 0) scale = std::min(scale, ah / (e.v1 - e.v0));
    }
  if (!std::isfinite(scale)) scale = 1;  // every item is a single point: nothing visible anyway
  L.pixels_per_unit = scale;
  // panel widths: equal, or (fit_content) proportional to the widest content of each panel column
  std::vector<int> px(static_cast<std::size_t>(2 * cols), pw);
  if (options.fit_content) {
    std::vector<double> w(static_cast<std::size_t>(2 * cols), 0.0);
    double vmax = 0;
    for (std::size_t i = 0; i < items.size(); ++i)
      for (int k = 0; k < 2; ++k) {
        const Ext& e = ext[i][static_cast<std::size_t>(k)];
        auto& wc = w[static_cast<std::size_t>(2 * (static_cast<int>(i) % cols) + k)];
        wc = std::max(wc, std::max(0.0, e.h1 - e.h0));
        vmax = std::max(vmax, e.v1 - e.v0);
      }
    double wsum = 0;
    for (double x : w) wsum += x;
    const double free_w = L.width - 2.0 * options.margin * 2 * cols;
    double s2 = std::numeric_limits<double>::infinity();
    if (wsum > 0 && free_w > 0) s2 = free_w / wsum;
    if (vmax > 0) s2 = std::min(s2, ah / vmax);
    if (std::isfinite(s2) && s2 > 0) {
      scale = s2;
      L.pixels_per_unit = scale;
      int used = 0;
      for (std::size_t c = 0; c < px.size(); ++c) {
        px[c] = static_cast<int>(std::floor(scale * w[c] + 2.0 * options.margin));
        used += px[c];
      }
      const int extra = std::max(0, L.width - used);  // leftover, shared equally
      for (std::size_t c = 0; c < px.size(); ++c)
        px[c] +=
            extra / static_cast<int>(px.size()) + (static_cast<int>(c) < extra % static_cast<int>(px.size()) ? 1 : 0);
    }
  }
  std::vector<int> x0(px.size() + 1, 0);
  for (std::size_t c = 0; c < px.size(); ++c) x0[c + 1] = x0[c] + px[c];
  for (std::size_t i = 0; i < items.size(); ++i) {
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    for (int k = 0; k < 2; ++k) {
      const auto col = static_cast<std::size_t>(2 * c + k);
      PreviewPanel p;
      p.rect = {x0[col], r * ph, px[col], ph};
      p.item = i;
      p.view = views[k];
      p.camera = base[k];
      const Ext& e = ext[i][static_cast<std::size_t>(k)];
      p.camera.center = 0.5 * (e.h0 + e.h1) * base[k].right + e.v0 * base[k].up;
      p.camera.cx = p.rect.x + 0.5 * px[col];
      p.camera.cy = p.rect.y + ph - options.margin;
      p.camera.pixels_per_unit = scale;
      L.panels.push_back(p);
    }
  }
  return L;
}

/// @brief Renders the preview picture of some items (see the file comment for the layout).
/// @param[in] items   meshes with optional vertex colours, marked vertices and skeletons
/// @param[in] options picture size, axes, style
/// @return a preview_layout(items, options).width by .height image
/// @throws as preview_layout; (invalid_argument) if supersample is not in 1..4.
inline Image preview(const std::vector<PreviewItem>& items, const PreviewOptions& options = {}) {
  const PreviewLayout L = preview_layout(items, options);
  const int ss = options.supersample;
  if (ss < 1 || ss > 4)
    chibi::detail::fail(ErrorCode::invalid_argument, "render::preview", "supersample ", ss, " (expected 1..4)");
  Image out(L.width, L.height, options.background);
  std::vector<RenderMesh> meshes;
  meshes.reserve(items.size());
  for (const PreviewItem& it : items) {
    std::vector<Rgb> colors = it.colors;
    if (!it.marked.empty()) {
      if (colors.empty()) colors.assign(static_cast<std::size_t>(it.mesh.V.rows()), options.style.color);
      for (int v : it.marked) colors[static_cast<std::size_t>(v)] = options.marked_color;
    }
    meshes.push_back(prepare_mesh(it.mesh.V, it.mesh.F, std::move(colors)));
  }
  SkeletonStyle sk = options.skeleton;
  sk.bone_width *= ss;
  sk.joint_radius *= ss;
  sk.joint_rim *= ss;
  // one supersampled panel canvas, reused while the panel size stays, then reduced into the picture
  int pw = L.panels[0].rect.width;
  const int ph = L.panels[0].rect.height;
  Canvas canvas(pw * ss, ph * ss, options.background);
  Rect all = canvas.bounds();
  for (const PreviewPanel& p : L.panels) {
    if (p.rect.width != pw) {
      pw = p.rect.width;
      canvas = Canvas(pw * ss, ph * ss, options.background);
      all = canvas.bounds();
    }
    canvas.clear(options.background);
    Camera cam = p.camera;
    cam.cx = (cam.cx - p.rect.x) * ss;
    cam.cy = (cam.cy - p.rect.y) * ss;
    cam.pixels_per_unit *= ss;
    const PreviewItem& it = items[p.item];
    if (options.ground_line) {
      const int m = options.margin;
      canvas.fill_rect({(m / 2) * ss, (ph - m) * ss, (pw - 2 * (m / 2)) * ss, ss}, ground_color);
    }
    canvas.draw_mesh(cam, meshes[p.item], options.style, all);
    if (options.outline) canvas.draw_outline(options.outline_color, options.outline_depth / L.pixels_per_unit, ss, all);
    if (it.skeleton) canvas.draw_skeleton(cam, *it.skeleton, sk, all);
    if (options.marked_radius > 0)
      for (int v : it.marked)
        canvas.draw_dot(cam, it.mesh.V.row(v).transpose(), options.marked_color, options.marked_radius * ss, all,
                        3.0 / L.pixels_per_unit);
    downsample_into(canvas.image(), ss, out, p.rect.x, p.rect.y);
  }
  if (options.separators && items.size() > 1) {
    auto fill = [&](int x0, int y0, int w, int h) {
      for (int y = std::max(0, y0); y < std::min(out.height, y0 + h); ++y)
        for (int x = std::max(0, x0); x < std::min(out.width, x0 + w); ++x) out.set(x, y, separator_color);
    };
    for (int c = 1; c < L.columns; ++c) fill(L.panels[static_cast<std::size_t>(2 * c)].rect.x - 1, 0, 2, L.rows * ph);
    for (int r = 1; r < L.rows; ++r) fill(0, r * ph - 1, L.width, 2);
  }
  return out;
}

}  // namespace chibi::render
