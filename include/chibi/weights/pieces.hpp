#pragma once
/// @file weights/pieces.hpp
/// @brief Loose pieces: the connected components of a mesh that no bone passes through (separate
/// eyes, teeth, nails, a hat, a weapon, a wing). Their bone weights mean little (the heat of
/// Baran and Popovic 2007 reaches a vertex only where it sees a bone), so Eq. 13 alone lets them
/// drop, stay behind or stretch. chibi binds each one to the surface it touches or is nearest to
/// and moves it rigidly with that surface, scaled with it.
///
///     auto pieces = chibi::find_loose_pieces(mesh, skeleton);   // once, on the input
///     chibi::follow_loose_pieces(pieces, mesh.V, result.V);      // after every solve
///
/// Which pieces are loose: every component but the largest (by vertices) whose generalized
/// winding number (geometry/winding.hpp) is below 1/2 at every joint and at eight points along
/// every bone. The largest component is always driven, so a one-piece mesh has no loose piece.
/// Loose components that touch each other (a vertex of one within the longer of their mean
/// edge lengths of a vertex of the other: a tail in segments, a hat and its band) are one piece.
///
/// What a piece follows: its contact vertices are those within a quarter of its bounding-box
/// diagonal of its smallest distance to the driven surface (the back of an eye in its socket, the
/// grip of a sword, the rim of a hat); the anchors are the corners of the driven triangles
/// closest to them, grown by rings of the driven mesh until they span half the piece's
/// bounding-box diagonal (a length, so the patch is the same at any resolution).
///
/// How it follows: the uniform scale about the anchors' centroid and the translation that map
/// the anchors' input positions best onto their output positions in the least-squares sense are
/// applied to the piece's input positions. There is no rotation: the SD deformation changes
/// proportions, not the pose, and a rotation fitted to a small, non-rigidly squashed patch is
/// unreliable (it turned the separate tail of frankie.obj by 90 degrees). Anchors that all
/// coincide give a translation by their mean displacement.

#include "chibi/error.hpp"
#include "chibi/geometry/aabb.hpp"
#include "chibi/geometry/union_find.hpp"
#include "chibi/geometry/winding.hpp"
#include "chibi/mesh/topology.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/skeleton.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace chibi {

/// @brief A loose piece and the driven vertices it follows.
struct LoosePiece {
  std::vector<int> vertices;  ///< the piece's vertices
  std::vector<int> anchors;   ///< vertices of the bone-driven surface it moves with
};

namespace detail {

/// Whether the component with faces `faces` (rows of F) contains any of the points (|winding| > 1/2).
template <class Scalar>
bool component_contains_any(const Positions<Scalar>& V, const Triangles& F, const std::vector<int>& faces,
                            const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int f : faces)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = V.row(F(f, k)).transpose().template cast<double>();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  for (const auto& q : points) {
    if ((q.array() < lo.array()).any() || (q.array() > hi.array()).any()) continue;
    double w = 0;
    for (int f : faces)
      w += geometry::triangle_winding(q, V.row(F(f, 0)).transpose().template cast<double>(),
                                      V.row(F(f, 1)).transpose().template cast<double>(),
                                      V.row(F(f, 2)).transpose().template cast<double>());
    if (std::abs(w) > 0.5) return true;
  }
  return false;
}

}  // namespace detail

/// @brief The loose pieces of a mesh for a skeleton (see the file comment).
/// @param[in] mesh a valid mesh (in-range indices, finite positions)
/// @param[in] skeleton its skeleton, in the mesh's coordinates
/// @return the loose pieces; empty for a one-piece mesh
template <class Scalar>
std::vector<LoosePiece> find_loose_pieces(const MeshData<Scalar>& mesh, const Skeleton<Scalar>& skeleton) {
  const auto n = static_cast<std::size_t>(mesh.V.rows());
  int count = 0;
  const std::vector<int> comp = connected_components(mesh.F, n, &count);
  if (count <= 1) return {};
  std::vector<std::vector<int>> faces(static_cast<std::size_t>(count));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    faces[static_cast<std::size_t>(comp[static_cast<std::size_t>(mesh.F(f, 0))])].push_back(static_cast<int>(f));
  std::vector<int> size(static_cast<std::size_t>(count), 0);
  for (int c : comp) ++size[static_cast<std::size_t>(c)];
  const int largest = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  // the points a driven piece holds: the joints and 8 points along each bone
  std::vector<Eigen::Vector3d> points;
  for (const auto& j : skeleton.joints) {
    const Eigen::Vector3d b = j.position.template cast<double>();
    points.push_back(b);
    if (j.parent < 0 || j.parent >= static_cast<int>(skeleton.joints.size())) continue;
    const Eigen::Vector3d a = skeleton.joints[static_cast<std::size_t>(j.parent)].position.template cast<double>();
    for (int k = 0; k < 8; ++k) points.push_back(a + (k + 0.5) / 8.0 * (b - a));
  }
  std::vector<char> driven(static_cast<std::size_t>(count), 0);
  bool any_loose = false;
  for (int c = 0; c < count; ++c) {
    const auto& fc = faces[static_cast<std::size_t>(c)];
    driven[static_cast<std::size_t>(c)] =
        c == largest || (!fc.empty() && detail::component_contains_any(mesh.V, mesh.F, fc, points));
    any_loose = any_loose || (!driven[static_cast<std::size_t>(c)] && !fc.empty());
  }
  if (!any_loose) return {};
  // the driven surface, its vertex-face incidence and a closest-point tree
  Triangles FD(mesh.F.rows(), 3);
  Eigen::Index m = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    if (driven[static_cast<std::size_t>(comp[static_cast<std::size_t>(mesh.F(f, 0))])]) FD.row(m++) = mesh.F.row(f);
  FD.conservativeResize(m, 3);
  std::vector<std::vector<int>> incident(n);
  for (Eigen::Index f = 0; f < FD.rows(); ++f)
    for (int k = 0; k < 3; ++k) incident[static_cast<std::size_t>(FD(f, k))].push_back(static_cast<int>(f));
  const geometry::TriangleTree<Scalar> tree(mesh.V, FD);

  // loose components that touch are one piece
  std::vector<std::vector<int>> members(static_cast<std::size_t>(count));
  for (std::size_t v = 0; v < n; ++v)
    if (!driven[static_cast<std::size_t>(comp[v])])
      members[static_cast<std::size_t>(comp[v])].push_back(static_cast<int>(v));
  std::vector<int> loose;
  std::vector<Scalar> edge(static_cast<std::size_t>(count), Scalar(0));
  std::vector<Vec3<Scalar>> blo(static_cast<std::size_t>(count)), bhi(static_cast<std::size_t>(count));
  for (int c = 0; c < count; ++c) {
    const auto& fc = faces[static_cast<std::size_t>(c)];
    if (driven[static_cast<std::size_t>(c)] || fc.empty()) continue;
    loose.push_back(c);
    Scalar sum = 0;
    for (int f : fc)
      for (int k = 0; k < 3; ++k) sum += (mesh.V.row(mesh.F(f, k)) - mesh.V.row(mesh.F(f, (k + 1) % 3))).norm();
    edge[static_cast<std::size_t>(c)] = sum / Scalar(3 * fc.size());
    const auto& mc = members[static_cast<std::size_t>(c)];
    blo[static_cast<std::size_t>(c)] = bhi[static_cast<std::size_t>(c)] = mesh.V.row(mc[0]).transpose();
    for (int v : mc) {
      blo[static_cast<std::size_t>(c)] = blo[static_cast<std::size_t>(c)].cwiseMin(mesh.V.row(v).transpose());
      bhi[static_cast<std::size_t>(c)] = bhi[static_cast<std::size_t>(c)].cwiseMax(mesh.V.row(v).transpose());
    }
  }
  geometry::UnionFind groups(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < loose.size(); ++i)
    for (std::size_t j = i + 1; j < loose.size(); ++j) {
      const auto a = static_cast<std::size_t>(loose[i]), b = static_cast<std::size_t>(loose[j]);
      const Scalar tol = std::max(edge[a], edge[b]);
      if (((blo[a].array() - tol) > bhi[b].array()).any() || ((blo[b].array() - tol) > bhi[a].array()).any()) continue;
      bool touch = false;
      for (int u : members[a]) {
        for (int w : members[b])
          if ((mesh.V.row(u) - mesh.V.row(w)).squaredNorm() <= tol * tol) {
            touch = true;
            break;
          }
        if (touch) break;
      }
      if (touch) groups.unite(loose[i], loose[j]);
    }

  std::vector<LoosePiece> out;
  std::vector<char> mark(n, 0);
  for (int c : loose) {
    if (groups.find(c) != c) continue;
    LoosePiece piece;
    for (int d : loose)
      if (groups.find(d) == c)
        piece.vertices.insert(piece.vertices.end(), members[static_cast<std::size_t>(d)].begin(),
                              members[static_cast<std::size_t>(d)].end());
    std::sort(piece.vertices.begin(), piece.vertices.end());
    Vec3<Scalar> lo = mesh.V.row(piece.vertices[0]).transpose(), hi = lo;
    std::vector<Scalar> dist(piece.vertices.size());
    std::vector<int> closest(piece.vertices.size());
    Scalar dmin = std::numeric_limits<Scalar>::infinity();
    for (std::size_t i = 0; i < piece.vertices.size(); ++i) {
      const Vec3<Scalar> p = mesh.V.row(piece.vertices[i]).transpose();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
      const auto q = tree.closest_point(p);
      dist[i] = std::sqrt(q.squared_distance);
      closest[i] = q.face;
      dmin = std::min(dmin, dist[i]);
    }
    const Scalar reach = dmin + Scalar(0.25) * (hi - lo).norm();
    std::vector<int> ring;
    for (std::size_t i = 0; i < piece.vertices.size(); ++i) {
      if (closest[i] < 0 || !(dist[i] <= reach)) continue;
      for (int k = 0; k < 3; ++k) {
        const int a = FD(closest[i], k);
        if (!mark[static_cast<std::size_t>(a)]) {
          mark[static_cast<std::size_t>(a)] = 1;
          piece.anchors.push_back(a);
        }
      }
    }
    // grow by rings of the driven mesh until the anchors span half the piece's size (a length,
    // so the same surface patch at any resolution), with at least 4 of them
    const Scalar span = Scalar(0.5) * (hi - lo).norm();
    auto anchor_span = [&]() {
      Vec3<Scalar> alo = mesh.V.row(piece.anchors[0]).transpose(), ahi = alo;
      for (int a : piece.anchors) {
        alo = alo.cwiseMin(mesh.V.row(a).transpose());
        ahi = ahi.cwiseMax(mesh.V.row(a).transpose());
      }
      return (ahi - alo).norm();
    };
    for (int round = 0; round < 256 && !piece.anchors.empty() && (piece.anchors.size() < 4 || anchor_span() < span);
         ++round) {
      ring.clear();
      for (int a : piece.anchors)
        for (int f : incident[static_cast<std::size_t>(a)])
          for (int k = 0; k < 3; ++k) {
            const int b = FD(f, k);
            if (!mark[static_cast<std::size_t>(b)]) {
              mark[static_cast<std::size_t>(b)] = 1;
              ring.push_back(b);
            }
          }
      if (ring.empty()) break;
      piece.anchors.insert(piece.anchors.end(), ring.begin(), ring.end());
    }
    for (int a : piece.anchors) mark[static_cast<std::size_t>(a)] = 0;
    std::sort(piece.anchors.begin(), piece.anchors.end());
    out.push_back(std::move(piece));
  }
  return out;
}

/// @brief Moves each loose piece with its anchors: V(piece) = c' + s (rest(piece) - c), with c, c'
///        the anchors' centroids before and after and s their least-squares scale (file comment).
/// @param[in] pieces from find_loose_pieces on the mesh whose input positions are `rest`
/// @param[in] rest #V by 3 input positions
/// @param[in,out] V #V by 3 output positions; the pieces' rows are replaced
/// @throws chibi::Error (invalid_argument) when rest and V differ in size or an index is out of range
template <class Scalar>
void follow_loose_pieces(const std::vector<LoosePiece>& pieces, const Positions<Scalar>& rest, Positions<Scalar>& V) {
  if (rest.rows() != V.rows())
    detail::fail(ErrorCode::invalid_argument, "follow_loose_pieces", "the input has ", rest.rows(),
                 " vertices but the output ", V.rows());
  const Eigen::Index n = V.rows();
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const LoosePiece& piece = pieces[p];
    for (const auto* list : {&piece.vertices, &piece.anchors})
      for (int v : *list)
        if (v < 0 || v >= n)
          detail::fail(ErrorCode::invalid_argument, "follow_loose_pieces", "piece ", p, " names vertex ", v, " of ", n);
    if (piece.anchors.empty()) continue;
    const auto k = static_cast<Eigen::Index>(piece.anchors.size());
    Eigen::Matrix<Scalar, 3, Eigen::Dynamic> src(3, k), dst(3, k);
    for (Eigen::Index i = 0; i < k; ++i) {
      src.col(i) = rest.row(piece.anchors[static_cast<std::size_t>(i)]).transpose();
      dst.col(i) = V.row(piece.anchors[static_cast<std::size_t>(i)]).transpose();
    }
    const Vec3<Scalar> ms = src.rowwise().mean(), md = dst.rowwise().mean();
    const Eigen::Matrix<Scalar, 3, Eigen::Dynamic> cs = src.colwise() - ms, cd = dst.colwise() - md;
    const Scalar spread = cs.squaredNorm();
    // least-squares scale of the centred anchors (no rotation: see the file comment)
    Scalar scale = spread > Scalar(0) ? (cs.array() * cd.array()).sum() / spread : Scalar(1);
    if (!std::isfinite(scale) || !(scale > Scalar(0))) scale = Scalar(1);
    for (int v : piece.vertices) {
      const Vec3<Scalar> x = rest.row(v).transpose();
      V.row(v) = (md + scale * (x - ms)).transpose();
    }
  }
}

}  // namespace chibi
