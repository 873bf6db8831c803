#pragma once
/// @file io/detail/gltf_write.hpp
/// @brief The glTF 2.0 writer behind chibi::io::write_gltf_string (chibi/io/gltf.hpp), on doubles:
/// checks, +Y up, the vertex split per UV, normals, skin weights, the buffer, the JSON, the
/// container. Included by chibi/io/gltf.hpp after its public types.

#include "chibi/error.hpp"
#include "chibi/geometry/axis.hpp"
#include "chibi/io/detail/gltf.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/skeleton.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace chibi::detail::io::gltf {

/// The character, in double.
struct Input {
  Positions<double> V;
  Triangles F;
  Skeleton<double> skeleton;
  Eigen::MatrixXd W;
};

// === checks

inline void check_input(const Input& in, const chibi::io::GltfSurface& s, bool per_joint) {
  const char* fn = "write_gltf";
  const Eigen::Index nv = in.V.rows(), nf = in.F.rows();
  if (nv == 0 || nf == 0)
    fail(ErrorCode::invalid_argument, fn, "the mesh is empty (", nv, " vertices, ", nf, " triangles)");
  if (!in.V.allFinite()) fail(ErrorCode::invalid_argument, fn, "a vertex position is not finite");
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      if (in.F(f, k) < 0 || in.F(f, k) >= nv)
        fail(ErrorCode::invalid_argument, fn, "triangle ", f, " corner ", k, " references vertex ", in.F(f, k),
             " but there are ", nv, " vertices");
  const auto& joints = in.skeleton.joints;
  const int nj = static_cast<int>(joints.size());
  if (nj == 0) fail(ErrorCode::invalid_argument, fn, "the skeleton has no joint");
  if (nj > 65535) fail(ErrorCode::invalid_argument, fn, "the skeleton has ", nj, " joints (at most 65535)");
  int roots = 0;
  for (int j = 0; j < nj; ++j) {
    const auto& jt = joints[static_cast<std::size_t>(j)];
    if (!jt.position.allFinite())
      fail(ErrorCode::invalid_argument, fn, "joint ", j, " '", jt.name, "' has a non-finite position");
    if (jt.parent < -1 || jt.parent >= nj)
      fail(ErrorCode::invalid_argument, fn, "joint ", j, " '", jt.name, "' has parent ", jt.parent, " but there are ",
           nj, " joints");
    roots += jt.parent < 0;
    int p = jt.parent;
    for (int steps = 0; p >= 0 && steps <= nj; ++steps) p = joints[static_cast<std::size_t>(p)].parent;
    if (p >= 0) fail(ErrorCode::invalid_argument, fn, "joint ", j, " '", jt.name, "' is on a cycle");
  }
  if (roots != 1) fail(ErrorCode::invalid_argument, fn, "the skeleton has ", roots, " roots (expected 1)");
  if (in.W.rows() != nv || in.W.cols() != (per_joint ? nj : nj - 1))
    fail(ErrorCode::invalid_argument, fn, "the weights are ", in.W.rows(), " by ", in.W.cols(), " (expected ",
         per_joint ? "#V by #joints: " : "#V by #bones: ", nv, " by ", per_joint ? nj : nj - 1, ")");
  if (!in.W.allFinite()) fail(ErrorCode::invalid_argument, fn, "a bone weight is not finite");
  if (!s.corner_uv.empty()) {
    if (s.corner_uv.size() != static_cast<std::size_t>(3 * nf))
      fail(ErrorCode::invalid_argument, fn, "corner_uv has ", s.corner_uv.size(),
           " entries (expected 3 * #F = ", 3 * nf, ")");
    for (std::size_t c = 0; c < s.corner_uv.size(); ++c)
      if (s.corner_uv[c] < -1 || s.corner_uv[c] >= s.UV.rows())
        fail(ErrorCode::invalid_argument, fn, "corner_uv[", c, "] = ", s.corner_uv[c], " but there are ", s.UV.rows(),
             " UVs");
    if (!s.UV.allFinite()) fail(ErrorCode::invalid_argument, fn, "a texture coordinate is not finite");
  }
  if (!s.triangle_material.empty()) {
    if (s.triangle_material.size() != static_cast<std::size_t>(nf))
      fail(ErrorCode::invalid_argument, fn, "triangle_material has ", s.triangle_material.size(),
           " entries (expected #F = ", nf, ")");
    for (std::size_t f = 0; f < s.triangle_material.size(); ++f)
      if (s.triangle_material[f] < -1 || s.triangle_material[f] >= static_cast<int>(s.materials.size()))
        fail(ErrorCode::invalid_argument, fn, "triangle ", f, " has material ", s.triangle_material[f],
             " but there are ", s.materials.size(), " materials");
  }
}

/// The rotation taking `up` to +Y (rows: a, up, a x up; the identity for +Y).
inline Eigen::Matrix3d to_y_up(Axis up) {
  const Eigen::Vector3d u = axis_vector<double>(up);
  const Eigen::Vector3d a = std::abs(u.x()) > 0.5 ? u.cross(Eigen::Vector3d::UnitZ()) : Eigen::Vector3d::UnitX();
  Eigen::Matrix3d R;
  R.row(0) = a.transpose();
  R.row(1) = u.transpose();
  R.row(2) = a.cross(u).transpose();
  return R;
}

/// Area-weighted unit vertex normals (+Y where the area is zero).
inline Positions<double> vertex_normals(const Positions<double>& V, const Triangles& F) {
  Positions<double> N = Positions<double>::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n;
  }
  for (Eigen::Index i = 0; i < N.rows(); ++i) {
    const double len = N.row(i).norm();
    if (len > 0 && std::isfinite(len))
      N.row(i) /= len;
    else
      N.row(i) = Eigen::RowVector3d(0, 1, 0);
  }
  return N;
}

/// Unit tangents (x y z, w = +-1 the bitangent's side) per output vertex for a normal map: per
/// triangle dP/du, with the bitangent dP/dv (OBJ's v, up the image: glTF's normal maps are green
/// up), summed at its corners, made orthogonal to the vertex normal. A vertex whose UVs give no
/// direction gets one across its normal. `uv` per output vertex (OBJ convention).
inline std::vector<std::array<float, 4>> vertex_tangents(const Positions<double>& V, const Positions<double>& N,
                                                         const std::vector<int>& out_vertex,
                                                         const std::vector<Eigen::Vector2d>& uv,
                                                         const std::vector<int>& out_index) {
  const std::size_t no = out_vertex.size();
  std::vector<Eigen::Vector3d> T(no, Eigen::Vector3d::Zero()), B(no, Eigen::Vector3d::Zero());
  for (std::size_t f = 0; f + 2 < out_index.size(); f += 3) {
    const auto a = static_cast<std::size_t>(out_index[f]), b = static_cast<std::size_t>(out_index[f + 1]),
               c = static_cast<std::size_t>(out_index[f + 2]);
    const Eigen::Vector3d pa = V.row(out_vertex[a]).transpose();
    const Eigen::Vector3d e1 = V.row(out_vertex[b]).transpose() - pa, e2 = V.row(out_vertex[c]).transpose() - pa;
    const Eigen::Vector2d d1 = uv[b] - uv[a], d2 = uv[c] - uv[a];
    const double det = d1.x() * d2.y() - d2.x() * d1.y();
    if (!(std::abs(det) > 1e-20)) continue;
    const Eigen::Vector3d t = (e1 * d2.y() - e2 * d1.y()) / det, bt = (e2 * d1.x() - e1 * d2.x()) / det;
    if (!t.allFinite() || !bt.allFinite()) continue;
    for (const std::size_t o : {a, b, c}) {
      T[o] += t;
      B[o] += bt;
    }
  }
  std::vector<std::array<float, 4>> out(no);
  for (std::size_t o = 0; o < no; ++o) {
    const Eigen::Vector3d n = N.row(out_vertex[o]).transpose();
    Eigen::Vector3d t = T[o] - n * n.dot(T[o]);
    if (!(t.norm() > 1e-12 * std::max(1.0, T[o].norm())) || !t.allFinite())
      t = n.unitOrthogonal();  // no UV direction here: any across the normal
    Eigen::Vector3f tf = t.normalized().cast<float>();
    tf /= tf.norm();
    const float w = n.cross(t).dot(B[o]) < 0 ? -1.0f : 1.0f;
    out[o] = {{tf.x(), tf.y(), tf.z(), w}};
  }
  return out;
}

/// A JSON text given to the writer (extras, extensions) re-written compactly; it must be JSON
/// (and, for `object`, an object).
/// @throws chibi::InvalidInput (invalid_argument) naming `what` otherwise.
inline std::string json_text(const std::string& text, const std::string& what, bool object = false) {
  json::Value v;
  try {
    v = json::parse(text, "write_gltf", what);
  } catch (const Error& e) {
    fail(ErrorCode::invalid_argument, "write_gltf", what, " is not JSON: ", e.what());
  }
  if (!valid_utf8(text)) fail(ErrorCode::invalid_argument, "write_gltf", what, " is not valid UTF-8");
  if (object && !v.is_object()) fail(ErrorCode::invalid_argument, "write_gltf", what, " is not a JSON object");
  return json::to_text(v, "write_gltf");
}

/// `,"extras":TEXT` for a non-empty extras text (checked), else "".
inline std::string extras_member(const std::string& text, const std::string& what) {
  return text.empty() ? std::string() : ",\"extras\":" + json_text(text, what + " extras");
}

/// `,"extensions":TEXT` for a non-empty extensions object text (checked), else ""; the names go
/// into `used`.
inline std::string extensions_member(const std::string& text, const std::string& what, std::vector<std::string>& used) {
  if (text.empty()) return {};
  const std::string t = json_text(text, what + " extensions", true);
  for (const auto& m : json::parse(t, "write_gltf", what).members)
    if (std::find(used.begin(), used.end(), m.first) == used.end()) used.push_back(m.first);
  return ",\"extensions\":" + t;
}

// === the JSON of accessors and views

struct Json {
  std::vector<std::string> views, accessors;
  Buffer buf;

  /// Starts a view at the next 4-byte boundary; finish_view closes it. @return its index
  std::size_t start_ = 0;
  void start_view() {
    buf.pad();
    start_ = buf.bytes.size();
  }
  int finish_view(int target) {
    std::string v = "{\"buffer\":0,\"byteOffset\":" + std::to_string(start_) +
                    ",\"byteLength\":" + std::to_string(buf.bytes.size() - start_);
    if (target) v += ",\"target\":" + std::to_string(target);
    views.push_back(v + "}");
    return static_cast<int>(views.size()) - 1;
  }
  int accessor(int view, int component, std::size_t count, const char* type, const std::string& extra = "") {
    accessors.push_back("{\"bufferView\":" + std::to_string(view) + ",\"componentType\":" + std::to_string(component) +
                        ",\"count\":" + std::to_string(count) + ",\"type\":\"" + type + "\"" + extra + "}");
    return static_cast<int>(accessors.size()) - 1;
  }
};

constexpr int kFloat = 5126, kUnsignedByte = 5121, kUnsignedShort = 5123, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// === joints with rest rotations, and clips

/// The parents-first order of a skeleton's joints.
inline std::vector<int> parents_first(const Skeleton<double>& s) {
  const std::size_t nj = s.joints.size();
  std::vector<int> order;
  std::vector<char> done(nj, 0);
  while (order.size() < nj)
    for (std::size_t j = 0; j < nj; ++j)
      if (!done[j] && (s.joints[j].parent < 0 || done[static_cast<std::size_t>(s.joints[j].parent)])) {
        done[j] = 1;
        order.push_back(static_cast<int>(j));
      }
  return order;
}

/// A joint's rotation (x y z w row, normalized; identity when `rot` is empty) and scale.
inline Eigen::Quaterniond joint_rotation(const Eigen::MatrixX4d& rot, std::size_t j) {
  if (rot.rows() == 0) return Eigen::Quaterniond::Identity();
  const auto r = static_cast<Eigen::Index>(j);
  return Eigen::Quaterniond(rot(r, 3), rot(r, 0), rot(r, 1), rot(r, 2)).normalized();
}
inline Eigen::Vector3d joint_scale(const Positions<double>& scale, std::size_t j) {
  return scale.rows() == 0 ? Eigen::Vector3d::Ones()
                           : Eigen::Vector3d(scale.row(static_cast<Eigen::Index>(j)).transpose());
}

/// Each joint's translation from its parent joint that puts it at its skeleton position when every
/// joint keeps its rotation and scale: t_j = (R_p S_p ... of the chain)^-1 (x_j - x_p); the root's
/// is its position. #J by 3.
inline Positions<double> joint_translations(const Skeleton<double>& s, const Eigen::MatrixX4d& rot,
                                            const Positions<double>& scale) {
  const std::size_t nj = s.joints.size();
  Positions<double> T(static_cast<Eigen::Index>(nj), 3);
  std::vector<Eigen::Matrix3d, Eigen::aligned_allocator<Eigen::Matrix3d>> linear(nj);  // world linear parts
  for (const int j : parents_first(s)) {
    const auto& jt = s.joints[static_cast<std::size_t>(j)];
    const Eigen::Matrix3d own = joint_rotation(rot, static_cast<std::size_t>(j)).toRotationMatrix() *
                                joint_scale(scale, static_cast<std::size_t>(j)).asDiagonal();
    Eigen::Vector3d t = jt.position;
    if (jt.parent >= 0) {
      const auto p = static_cast<std::size_t>(jt.parent);
      t = linear[p].fullPivLu().solve(Eigen::Vector3d(jt.position - s.joints[p].position));
      linear[static_cast<std::size_t>(j)] = linear[p] * own;
    } else {
      linear[static_cast<std::size_t>(j)] = own;
    }
    T.row(j) = t.transpose();
  }
  return T;
}

inline void check_rest_and_clips(const Input& in, const chibi::io::GltfOptions& o) {
  const char* fn = "write_gltf";
  const auto nj = static_cast<Eigen::Index>(in.skeleton.joints.size());
  if (o.joint_rotations.rows() != 0 && o.joint_rotations.rows() != nj)
    fail(ErrorCode::invalid_argument, fn, "joint_rotations has ", o.joint_rotations.rows(), " rows (expected 0 or ", nj,
         ")");
  if (o.joint_scales.rows() != 0 && o.joint_scales.rows() != nj)
    fail(ErrorCode::invalid_argument, fn, "joint_scales has ", o.joint_scales.rows(), " rows (expected 0 or ", nj, ")");
  for (Eigen::Index j = 0; j < o.joint_rotations.rows(); ++j)
    if (!o.joint_rotations.row(j).allFinite() || !(o.joint_rotations.row(j).norm() > 0))
      fail(ErrorCode::invalid_argument, fn, "joint ", j, " has a zero or non-finite rotation");
  for (Eigen::Index j = 0; j < o.joint_scales.rows(); ++j)
    if (!o.joint_scales.row(j).allFinite() || o.joint_scales.row(j).cwiseAbs().minCoeff() < 1e-12)
      fail(ErrorCode::invalid_argument, fn, "joint ", j, " has a zero or non-finite scale");
  for (std::size_t a = 0; a < o.animations.size(); ++a)
    for (std::size_t c = 0; c < o.animations[a].channels.size(); ++c) {
      const auto& ch = o.animations[a].channels[c];
      const std::string where = "animation " + std::to_string(a) + " channel " + std::to_string(c);
      if (ch.joint < 0 || ch.joint >= nj)
        fail(ErrorCode::invalid_argument, fn, where, " animates joint ", ch.joint, " but there are ", nj, " joints");
      const int nc = ch.path == "rotation" ? 4 : (ch.path == "translation" || ch.path == "scale") ? 3 : 0;
      if (nc == 0) fail(ErrorCode::invalid_argument, fn, where, " has path '", ch.path, "'");
      const bool cubic = ch.interpolation == "CUBICSPLINE";
      if (!cubic && ch.interpolation != "LINEAR" && ch.interpolation != "STEP")
        fail(ErrorCode::invalid_argument, fn, where, " has interpolation '", ch.interpolation, "'");
      if (ch.times.empty() || (cubic && ch.times.size() < 2))
        fail(ErrorCode::invalid_argument, fn, where, " has ", ch.times.size(), " keys");
      for (std::size_t k = 0; k < ch.times.size(); ++k)
        if (!std::isfinite(ch.times[k]) ||
            (k && !(static_cast<float>(ch.times[k]) > static_cast<float>(ch.times[k - 1]))))
          fail(ErrorCode::invalid_argument, fn, where, ": its key times do not increase (in float) at ", k);
      if (ch.values.cols() != nc || ch.values.rows() != static_cast<Eigen::Index>((cubic ? 3 : 1) * ch.times.size()))
        fail(ErrorCode::invalid_argument, fn, where, " has ", ch.values.rows(), " by ", ch.values.cols(),
             " values (expected ", (cubic ? 3 : 1) * ch.times.size(), " by ", nc, ")");
      if (!ch.values.allFinite()) fail(ErrorCode::invalid_argument, fn, where, " has a value that is not finite");
    }
}

// === the writer

inline std::string write(chibi::io::GltfContainer container, Input in, const chibi::io::GltfSurface& s,
                         const chibi::io::GltfOptions& options) {
  check_input(in, s, options.weights_per_joint);
  check_rest_and_clips(in, options);
  if (!options.joint_extras.empty() && options.joint_extras.size() != in.skeleton.joints.size())
    fail(ErrorCode::invalid_argument, "write_gltf", "joint_extras has ", options.joint_extras.size(),
         " entries (expected 0 or ", in.skeleton.joints.size(), ")");
  // === +Y up
  const Eigen::Matrix3d R = to_y_up(options.up);
  in.V = (in.V * R.transpose()).eval();
  for (auto& j : in.skeleton.joints) j.position = R * j.position;
  const auto& joints = in.skeleton.joints;
  const std::size_t nj = joints.size();
  const Eigen::Index nf = in.F.rows();

  // === vertex split: one output vertex per (vertex, UV) of the corners, in order of first use
  const bool has_uv = !s.corner_uv.empty();
  std::vector<std::vector<std::pair<int, int>>> split(static_cast<std::size_t>(in.V.rows()));  // (uv, out)
  std::vector<int> out_vertex, out_uv, out_index(static_cast<std::size_t>(3 * nf));
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = in.F(f, k), uv = has_uv ? s.corner_uv[static_cast<std::size_t>(3 * f + k)] : -1;
      auto& list = split[static_cast<std::size_t>(v)];
      int o = -1;
      for (const auto& [u, idx] : list)
        if (u == uv) o = idx;
      if (o < 0) {
        o = static_cast<int>(out_vertex.size());
        list.emplace_back(uv, o);
        out_vertex.push_back(v);
        out_uv.push_back(uv);
      }
      out_index[static_cast<std::size_t>(3 * f + k)] = o;
    }
  const std::size_t no = out_vertex.size();

  // === normals and weights per input vertex
  const Positions<double> N = vertex_normals(in.V, in.F);
  std::vector<int> bone_joint;  // the joint each weight column turns about: the bone's parent
  if (options.weights_per_joint)
    for (std::size_t j = 0; j < nj; ++j) bone_joint.push_back(static_cast<int>(j));
  else
    for (const auto& b : in.skeleton.bones()) bone_joint.push_back(b.parent);
  const int root = in.skeleton.root();
  std::vector<std::array<std::uint16_t, 4>> jw;
  std::vector<std::array<float, 4>> ww;
  skin_influences(in.W, bone_joint, root, jw, ww);

  // === buffer views and accessors
  Json js;
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  js.start_view();
  for (std::size_t o = 0; o < no; ++o)
    for (int k = 0; k < 3; ++k) {
      const float x = static_cast<float>(in.V(out_vertex[o], k));
      if (o == 0 || x < lo[k]) lo[k] = x;
      if (o == 0 || x > hi[k]) hi[k] = x;
      js.buf.f32(x);
    }
  const int position = js.accessor(js.finish_view(kArrayBuffer), kFloat, no, "VEC3",
                                   ",\"min\":" + json_numbers(lo, 3) + ",\"max\":" + json_numbers(hi, 3));
  js.start_view();
  for (std::size_t o = 0; o < no; ++o) {
    Eigen::Vector3f n = N.row(out_vertex[o]).transpose().cast<float>();
    n /= n.norm();
    for (int k = 0; k < 3; ++k) js.buf.f32(n[k]);
  }
  const int normal = js.accessor(js.finish_view(kArrayBuffer), kFloat, no, "VEC3");
  int texcoord = -1;
  if (has_uv) {
    js.start_view();
    for (std::size_t o = 0; o < no; ++o) {
      const int uv = out_uv[o];
      js.buf.f32(uv < 0 ? 0.0f : static_cast<float>(s.UV(uv, 0)));
      js.buf.f32(uv < 0 ? 0.0f : static_cast<float>(1.0 - s.UV(uv, 1)));
    }
    texcoord = js.accessor(js.finish_view(kArrayBuffer), kFloat, no, "VEC2");
  }
  // tangents when a material used has a normal map (written only with UVs)
  auto writes = [&](const chibi::io::GltfTexture& t) { return has_uv && *image_mime_type(t.image) != '\0'; };
  bool need_tangents = false;
  for (Eigen::Index f = 0; f < nf && !need_tangents; ++f) {
    const int m = s.triangle_material.empty() ? -1 : s.triangle_material[static_cast<std::size_t>(f)];
    need_tangents = m >= 0 && writes(s.materials[static_cast<std::size_t>(m)].normal_texture);
  }
  int tangent = -1;
  if (need_tangents) {
    std::vector<Eigen::Vector2d> uv(no, Eigen::Vector2d::Zero());
    for (std::size_t o = 0; o < no; ++o)
      if (out_uv[o] >= 0) uv[o] = s.UV.row(out_uv[o]).transpose();
    js.start_view();
    for (const auto& t : vertex_tangents(in.V, N, out_vertex, uv, out_index))
      for (const float x : t) js.buf.f32(x);
    tangent = js.accessor(js.finish_view(kArrayBuffer), kFloat, no, "VEC4");
  }
  const bool byte_joints = nj <= 256;
  js.start_view();
  for (std::size_t o = 0; o < no; ++o)
    for (const std::uint16_t j : jw[static_cast<std::size_t>(out_vertex[o])]) {
      if (byte_joints)
        js.buf.u8(static_cast<std::uint8_t>(j));
      else
        js.buf.u16(j);
    }
  const int joints0 =
      js.accessor(js.finish_view(kArrayBuffer), byte_joints ? kUnsignedByte : kUnsignedShort, no, "VEC4");
  js.start_view();
  for (std::size_t o = 0; o < no; ++o)
    for (const float w : ww[static_cast<std::size_t>(out_vertex[o])]) js.buf.f32(w);
  const int weights0 = js.accessor(js.finish_view(kArrayBuffer), kFloat, no, "VEC4");

  // the rest pose: each joint translated from its parent; its world position is the sum of the
  // (float) translations, and its inverse bind matrix the translation by minus that sum. With rest
  // rotations (GltfOptions::joint_rotations, joint_scales): each joint keeps its rotation and scale
  // (the root's turned to +Y), its translation is solved to put it at its position, and its inverse
  // bind matrix is the inverse of the world transform of the values written (in float).
  const bool has_rest = options.joint_rotations.rows() > 0 || options.joint_scales.rows() > 0;
  const Eigen::Quaterniond q_up(R);
  std::vector<std::array<float, 3>> translation(nj), scale(nj, {{1, 1, 1}});
  std::vector<std::array<float, 4>> rotation(nj, {{0, 0, 0, 1}});
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> world(nj, Eigen::Matrix4d::Identity());
  Eigen::MatrixX4d rot;
  if (has_rest) {
    rot.resize(static_cast<Eigen::Index>(nj), 4);
    for (std::size_t n = 0; n < nj; ++n) {
      Eigen::Quaterniond q = joint_rotation(options.joint_rotations, n);
      if (static_cast<int>(n) == root) q = q_up * q;
      rot.row(static_cast<Eigen::Index>(n)) << q.x(), q.y(), q.z(), q.w();
    }
  }
  const Positions<double> T =
      has_rest ? joint_translations(in.skeleton, rot, options.joint_scales) : Positions<double>();
  for (const int j : parents_first(in.skeleton)) {
    const auto u = static_cast<std::size_t>(j);
    const auto& jt = joints[u];
    const Eigen::Vector3d d = has_rest ? Eigen::Vector3d(T.row(j).transpose())
                              : jt.parent < 0
                                  ? jt.position
                                  : Eigen::Vector3d(jt.position - joints[static_cast<std::size_t>(jt.parent)].position);
    Eigen::Matrix4d L = Eigen::Matrix4d::Identity();
    for (int k = 0; k < 3; ++k) L(k, 3) = translation[u][static_cast<std::size_t>(k)] = static_cast<float>(d[k]);
    if (has_rest) {
      Eigen::Quaternionf qf = joint_rotation(rot, u).cast<float>();
      qf.normalize();
      rotation[u] = {{qf.x(), qf.y(), qf.z(), qf.w()}};
      const Eigen::Vector3d sc = joint_scale(options.joint_scales, u);
      Eigen::Vector3d sf;
      for (int k = 0; k < 3; ++k) sf[k] = scale[u][static_cast<std::size_t>(k)] = static_cast<float>(sc[k]);
      L.block<3, 3>(0, 0) = qf.cast<double>().toRotationMatrix() * sf.asDiagonal();
    }
    world[u] = jt.parent < 0 ? L : Eigen::Matrix4d(world[static_cast<std::size_t>(jt.parent)] * L);
  }
  js.start_view();
  for (std::size_t n = 0; n < nj; ++n) {
    Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
    if (has_rest) {
      inv = world[n].inverse();
      inv.row(3) << 0, 0, 0, 1;
    } else {
      inv.block<3, 1>(0, 3) = -world[n].block<3, 1>(0, 3);
    }
    for (int c = 0; c < 4; ++c)  // column-major 4x4
      for (int r = 0; r < 4; ++r) js.buf.f32(static_cast<float>(inv(r, c)));
  }
  const int ibm = js.accessor(js.finish_view(0), kFloat, nj, "MAT4");

  // === primitives: one per material used, in order of first use
  std::vector<int> prim_material;
  std::vector<std::vector<Eigen::Index>> prim_triangles;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const int m = s.triangle_material.empty() ? -1 : s.triangle_material[static_cast<std::size_t>(f)];
    std::size_t p = 0;
    while (p < prim_material.size() && prim_material[p] != m) ++p;
    if (p == prim_material.size()) {
      prim_material.push_back(m);
      prim_triangles.emplace_back();
    }
    prim_triangles[p].push_back(f);
  }
  const int index_type = no <= 65535 ? kUnsignedShort : kUnsignedInt;
  std::vector<int> prim_indices;
  for (const auto& tris : prim_triangles) {
    js.start_view();
    for (const Eigen::Index f : tris)
      for (int k = 0; k < 3; ++k) {
        const auto o = static_cast<std::uint32_t>(out_index[static_cast<std::size_t>(3 * f + k)]);
        if (index_type == kUnsignedShort)
          js.buf.u16(static_cast<std::uint16_t>(o));
        else
          js.buf.u32(o);
      }
    prim_indices.push_back(js.accessor(js.finish_view(kElementArrayBuffer), index_type, 3 * tris.size(), "SCALAR"));
  }

  // === animations: one sampler per channel (key times, values); the root's turned to +Y
  std::string animations;
  for (const auto& clip : options.animations) {
    std::string samplers, channels;
    for (std::size_t c = 0; c < clip.channels.size(); ++c) {
      const auto& ch = clip.channels[c];
      const bool cubic = ch.interpolation == "CUBICSPLINE", is_root = ch.joint == root;
      js.start_view();
      for (const double t : ch.times) js.buf.f32(static_cast<float>(t));
      const float t0 = static_cast<float>(ch.times.front()), t1 = static_cast<float>(ch.times.back());
      const int input = js.accessor(js.finish_view(0), kFloat, ch.times.size(), "SCALAR",
                                    ",\"min\":" + json_numbers(&t0, 1) + ",\"max\":" + json_numbers(&t1, 1));
      js.start_view();
      for (Eigen::Index e = 0; e < ch.values.rows(); ++e) {
        const bool value = !cubic || e % 3 == 1;
        if (ch.path == "rotation") {
          Eigen::Quaterniond q(ch.values(e, 3), ch.values(e, 0), ch.values(e, 1), ch.values(e, 2));
          if (value && !cubic) q.normalize();
          if (is_root) q = q_up * q;
          Eigen::Quaternionf qf = q.cast<float>();
          if (value && !cubic) qf.normalize();
          for (const float x : {qf.x(), qf.y(), qf.z(), qf.w()}) js.buf.f32(x);
        } else {
          Eigen::Vector3d v = ch.values.row(e).transpose();
          if (is_root && ch.path == "translation") v = R * v;
          for (int k = 0; k < 3; ++k) js.buf.f32(static_cast<float>(v[k]));
        }
      }
      const int output = js.accessor(js.finish_view(0), kFloat, static_cast<std::size_t>(ch.values.rows()),
                                     ch.path == "rotation" ? "VEC4" : "VEC3");
      samplers += std::string(c ? "," : "") + "{\"input\":" + std::to_string(input) + ",\"interpolation\":\"" +
                  ch.interpolation + "\",\"output\":" + std::to_string(output) + "}";
      channels += std::string(c ? "," : "") + "{\"sampler\":" + std::to_string(c) +
                  ",\"target\":{\"node\":" + std::to_string(1 + ch.joint) + ",\"path\":\"" + ch.path + "\"}}";
    }
    if (channels.empty()) continue;
    animations += std::string(animations.empty() ? "" : ",") + "{" +
                  (clip.name.empty() ? std::string() : "\"name\":" + json_string(clip.name) + ",") + "\"channels\":[" +
                  channels + "],\"samplers\":[" + samplers + "]}";
  }

  // === materials, textures, images (images in the buffer, each once; a texture only with UVs)
  std::string materials, textures, images, samplers;
  std::vector<std::string> used;  // extensionsUsed
  std::vector<std::string_view> image_bytes;
  std::vector<chibi::io::GltfSampler> sampler_list;
  std::vector<std::pair<int, int>> texture_list;  // (image, sampler)
  auto texture_info = [&](const chibi::io::GltfTexture& t, const char* key, const char* scale_key,
                          const std::string& what) -> std::string {
    if (!writes(t)) return {};
    std::size_t image = 0;
    while (image < image_bytes.size() && image_bytes[image] != t.image) ++image;
    if (image == image_bytes.size()) {
      js.start_view();
      js.buf.bytes += t.image;
      const int view = js.finish_view(0);
      image_bytes.emplace_back(t.image);
      images += std::string(images.empty() ? "" : ",") + "{\"bufferView\":" + std::to_string(view) +
                ",\"mimeType\":\"" + image_mime_type(t.image) + "\",\"name\":" + json_string(t.image_name) + "}";
    }
    std::size_t sampler = 0;
    while (sampler < sampler_list.size() && !(sampler_list[sampler] == t.sampler)) ++sampler;
    if (sampler == sampler_list.size()) {
      sampler_list.push_back(t.sampler);
      std::string sm;
      if (t.sampler.mag_filter) sm += ",\"magFilter\":" + std::to_string(t.sampler.mag_filter);
      if (t.sampler.min_filter) sm += ",\"minFilter\":" + std::to_string(t.sampler.min_filter);
      sm += ",\"wrapS\":" + std::to_string(t.sampler.wrap_s) + ",\"wrapT\":" + std::to_string(t.sampler.wrap_t);
      samplers += std::string(samplers.empty() ? "" : ",") + "{" + sm.substr(1) + "}";
    }
    const std::pair<int, int> key_pair(static_cast<int>(image), static_cast<int>(sampler));
    std::size_t texture = 0;
    while (texture < texture_list.size() && texture_list[texture] != key_pair) ++texture;
    if (texture == texture_list.size()) {
      texture_list.push_back(key_pair);
      textures += std::string(textures.empty() ? "" : ",") + "{\"sampler\":" + std::to_string(sampler) +
                  ",\"source\":" + std::to_string(image) + "}";
    }
    std::string info = std::string(",\"") + key + "\":{\"index\":" + std::to_string(texture);
    if (scale_key && std::isfinite(t.scale) && t.scale != 1)
      info += std::string(",\"") + scale_key + "\":" + json_number(static_cast<float>(t.scale));
    return info + extensions_member(t.extensions, what, used) + "}";
  };
  for (std::size_t m = 0; m < s.materials.size(); ++m) {
    const auto& mat = s.materials[m];
    const std::string what = "materials[" + std::to_string(m) + "]";
    float color[4], emissive[3];
    for (int k = 0; k < 4; ++k)
      color[k] = static_cast<float>(std::clamp(mat.base_color[static_cast<std::size_t>(k)], 0.0, 1.0));
    for (int k = 0; k < 3; ++k)
      emissive[k] = static_cast<float>(std::clamp(mat.emissive[static_cast<std::size_t>(k)], 0.0, 1.0));
    std::string pbr = "\"baseColorFactor\":" + json_numbers(color, 4) +
                      ",\"metallicFactor\":" + json_number(static_cast<float>(std::clamp(mat.metallic, 0.0, 1.0))) +
                      ",\"roughnessFactor\":" + json_number(static_cast<float>(std::clamp(mat.roughness, 0.0, 1.0)));
    pbr += texture_info(mat.base_color_texture, "baseColorTexture", nullptr, what + ".baseColorTexture");
    pbr += texture_info(mat.metallic_roughness_texture, "metallicRoughnessTexture", nullptr,
                        what + ".metallicRoughnessTexture");
    std::string maps = texture_info(mat.normal_texture, "normalTexture", "scale", what + ".normalTexture");
    maps += texture_info(mat.occlusion_texture, "occlusionTexture", "strength", what + ".occlusionTexture");
    maps += texture_info(mat.emissive_texture, "emissiveTexture", nullptr, what + ".emissiveTexture");
    if (emissive[0] != 0 || emissive[1] != 0 || emissive[2] != 0)
      maps += ",\"emissiveFactor\":" + json_numbers(emissive, 3);
    std::string alpha;
    if (mat.alpha_mode == "MASK" || mat.alpha_mode == "BLEND") alpha = ",\"alphaMode\":\"" + mat.alpha_mode + "\"";
    if (mat.alpha_mode == "MASK" && std::isfinite(mat.alpha_cutoff) && mat.alpha_cutoff >= 0 && mat.alpha_cutoff != 0.5)
      alpha += ",\"alphaCutoff\":" + json_number(static_cast<float>(mat.alpha_cutoff));
    materials += std::string(m ? "," : "") + "{\"name\":" + json_string(mat.name) + ",\"pbrMetallicRoughness\":{" +
                 pbr + "}" + maps + alpha + (mat.double_sided ? ",\"doubleSided\":true" : "") +
                 extensions_member(mat.extensions, what, used) + extras_member(mat.extras, what) + "}";
  }
  js.buf.pad();
  if (!js.buf.finite)
    fail(ErrorCode::invalid_argument, "write_gltf",
         "a value does not fit a 32-bit float (a position, joint transform, inverse bind matrix, texture "
         "coordinate or key over ",
         std::numeric_limits<float>::max(), " in magnitude)");

  // === the JSON
  const auto& ex = options.extras;
  std::string j =
      "{\"asset\":{\"version\":\"2.0\",\"generator\":\"chibi\"" + extras_member(ex.asset, "the asset's") + "},";
  if (!used.empty()) {
    std::string u, req;
    for (const auto& e : used) {
      u += (u.empty() ? "" : ",") + json_string(e);
      if (std::find(options.extensions_required.begin(), options.extensions_required.end(), e) !=
          options.extensions_required.end())
        req += (req.empty() ? "" : ",") + json_string(e);
    }
    j += "\"extensionsUsed\":[" + u + "],";
    if (!req.empty()) j += "\"extensionsRequired\":[" + req + "],";
  }
  j += "\"scene\":0,\"scenes\":[{\"nodes\":[0," + std::to_string(1 + root) + "]" +
       extras_member(ex.scene, "the scene's") + "}],\"nodes\":[";
  j += "{\"name\":" + json_string(options.mesh_name) + ",\"mesh\":0,\"skin\":0" +
       extras_member(ex.mesh_node, "the mesh node's") + "}";
  for (std::size_t n = 0; n < nj; ++n) {
    j += ",{\"name\":" + json_string(joints[n].name) + ",\"translation\":" + json_numbers(translation[n].data(), 3);
    if (rotation[n] != std::array<float, 4>{{0, 0, 0, 1}}) j += ",\"rotation\":" + json_numbers(rotation[n].data(), 4);
    if (scale[n] != std::array<float, 3>{{1, 1, 1}}) j += ",\"scale\":" + json_numbers(scale[n].data(), 3);
    std::string children;
    for (std::size_t c = 0; c < nj; ++c)
      if (joints[c].parent == static_cast<int>(n)) children += (children.empty() ? "" : ",") + std::to_string(1 + c);
    if (!children.empty()) j += ",\"children\":[" + children + "]";
    if (!options.joint_extras.empty())
      j += extras_member(options.joint_extras[n], "joint " + std::to_string(n) + " '" + joints[n].name + "'");
    j += "}";
  }
  j += "],\"skins\":[{\"inverseBindMatrices\":" + std::to_string(ibm) + ",\"skeleton\":" + std::to_string(1 + root) +
       ",\"joints\":[";
  for (std::size_t n = 0; n < nj; ++n) j += (n ? "," : "") + std::to_string(1 + n);
  j += "]" + extras_member(ex.skin, "the skin's") + "}],\"meshes\":[{\"name\":" + json_string(options.mesh_name) +
       ",\"primitives\":[";
  for (std::size_t p = 0; p < prim_material.size(); ++p) {
    j += std::string(p ? "," : "") + "{\"attributes\":{\"POSITION\":" + std::to_string(position) +
         ",\"NORMAL\":" + std::to_string(normal);
    if (tangent >= 0) j += ",\"TANGENT\":" + std::to_string(tangent);
    if (texcoord >= 0) j += ",\"TEXCOORD_0\":" + std::to_string(texcoord);
    j += ",\"JOINTS_0\":" + std::to_string(joints0) + ",\"WEIGHTS_0\":" + std::to_string(weights0) +
         "},\"indices\":" + std::to_string(prim_indices[p]) + ",\"mode\":4";
    if (prim_material[p] >= 0) j += ",\"material\":" + std::to_string(prim_material[p]);
    const auto pe = ex.primitive.find(prim_material[p]);
    if (pe != ex.primitive.end()) j += extras_member(pe->second, "primitive " + std::to_string(p) + "'s");
    j += "}";
  }
  j += "]" + extras_member(ex.mesh, "the mesh's") + "}]";
  if (!animations.empty()) j += ",\"animations\":[" + animations + "]";
  if (!materials.empty()) j += ",\"materials\":[" + materials + "]";
  if (!textures.empty())
    j += ",\"textures\":[" + textures + "],\"images\":[" + images + "],\"samplers\":[" + samplers + "]";
  j += ",\"accessors\":[";
  for (std::size_t a = 0; a < js.accessors.size(); ++a) j += (a ? "," : "") + js.accessors[a];
  j += "],\"bufferViews\":[";
  for (std::size_t v = 0; v < js.views.size(); ++v) j += (v ? "," : "") + js.views[v];
  j += "],\"buffers\":[{\"byteLength\":" + std::to_string(js.buf.bytes.size());
  if (container == chibi::io::GltfContainer::gltf)
    return j + ",\"uri\":\"data:application/octet-stream;base64," + base64(js.buf.bytes) + "\"}]}\n";
  j += "}]}";

  // === the .glb container: header, JSON chunk (padded with spaces), BIN chunk (padded with zeros)
  while (j.size() % 4) j += ' ';
  if (12 + 8 + j.size() + 8 + js.buf.bytes.size() > 0xFFFFFFFFull)
    fail(ErrorCode::unsupported, "write_gltf", "the .glb would be larger than 4 GiB");
  Buffer out;
  out.bytes = "glTF";
  out.u32(2);
  out.u32(static_cast<std::uint32_t>(12 + 8 + j.size() + 8 + js.buf.bytes.size()));
  out.u32(static_cast<std::uint32_t>(j.size()));
  out.u32(0x4E4F534A);  // JSON
  out.bytes += j;
  out.u32(static_cast<std::uint32_t>(js.buf.bytes.size()));
  out.u32(0x004E4942);  // BIN
  out.bytes += js.buf.bytes;
  return out.bytes;
}

}  // namespace chibi::detail::io::gltf
