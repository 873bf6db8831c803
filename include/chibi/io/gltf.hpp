#pragma once
/// @file io/gltf.hpp
/// @brief glTF 2.0 input and output (.glb and .gltf): read_gltf reads a scene's meshes (static or
/// skinned) into one surface; write_gltf writes a skinned character: the mesh, its skeleton as a
/// node hierarchy in its rest pose, and its bone weights. Optional header (chibi/chibi.hpp does
/// not include it); it needs nothing but the standard library and Eigen (the JSON parser is
/// chibi's own, io/detail/json.hpp).
///
/// What is read (read_gltf): the default scene (`scene`, else scenes[0], else every root node);
/// every primitive in triangles mode (mode 4; other modes are left out with a warning) of every
/// mesh node, transformed to the world by the node hierarchy (matrix or TRS; a mirroring
/// transform turns the winding); skinned primitives are placed by their skin as the nodes pose
/// them (joint world transform x inverse bind matrix x weights). Positions exactly equal after
/// that are welded into one vertex (UV seams and primitives split a glTF vertex; chibi needs one
/// connected surface); a triangle left with two corners at one vertex is dropped. Buffers: the
/// .glb binary chunk, base64 data URIs, and files relative to the glTF file (no scheme, no
/// absolute path: http(s) and file URIs are refused, nothing is fetched). Accessors: any
/// component type, normalized integers, byteStride, sparse; indices u8/u16/u32 or none.
/// Materials: base colour, metallic and roughness (factors and PNG/JPEG textures), normal (scale),
/// occlusion (strength) and emissive (factor) maps, each texture's sampler and KHR_texture_transform,
/// alphaMode, doubleSided, KHR_materials_unlit and KHR_materials_emissive_strength; a second UV set
/// is read as TEXCOORD_0 (a warning). Normals, tangents, colours, morph targets are not read
/// (normals and tangents are recomputed on output). Skins: one, or several over one joint tree (a
/// body and its clothes) merged over the union of their joints when they agree on the inverse bind
/// matrices of the joints they share. Animations: the channels on the skin's joints (translation,
/// rotation, scale; LINEAR, STEP, CUBICSPLINE), relative to the parent joint; a malformed clip or
/// channel is left out with a warning. `extras` of the asset, scene, first mesh node and mesh, each
/// material's first primitive, the skin, the joints and the materials are kept as JSON text; any
/// other extension is left out with one warning per extension naming where.
/// Extensions the file requires (extensionsRequired) other than KHR_mesh_quantization,
/// KHR_texture_transform, KHR_materials_unlit and KHR_materials_emissive_strength are refused
/// (Draco and meshopt compression among them).
///
/// What is written (one mesh, one skin, one scene):
/// - node 0 holds the mesh and the skin; nodes 1..#J are the skeleton's joints (in skeleton
///   order, named as the joints), each translated from its parent by the bone (no rotation, no
///   scale: the rest pose is the skeleton as given; with GltfOptions::joint_rotations each joint
///   keeps its given rotation and scale and its translation puts it at its position);
///   scene = [node 0, the root joint].
/// - the skin's joints are all joint nodes; inverse bind matrices are the inverse of each joint's
///   world transform (a translation by minus its position when there are no rotations).
/// - GltfOptions::animations: one animation per clip, one sampler per channel.
/// - weights: a bone (parent a -> child b, stored on b; chibi/skeleton/skeleton.hpp) turns about
///   a, so its weight goes to joint a's node; bones sharing a parent add up. JOINTS_0 / WEIGHTS_0
///   keep the 4 largest, renormalized (sum 1 in float); unused slots are joint 0, weight 0; a
///   vertex with no weight follows the root.
/// - attributes: POSITION (with min / max), NORMAL (area-weighted, unit), TEXCOORD_0 when the
///   surface has UVs (v flipped: glTF's origin is the image's top left, OBJ's its bottom left).
///   A vertex is split per distinct UV of its corners (a seam keeps its two UVs); the split copies
///   share position, normal and weights. Vertices no triangle uses are left out.
/// - one primitive per material used (triangles in file order), sharing the attributes; a
///   material is its GltfMaterial (an OBJ's: base colour Kd and texture map_Kd, metallic 0,
///   roughness 1, as an OBJ material has no metal); TANGENT (unit, w the bitangent's side, from the
///   UVs) when a material used has a normal map. Images are embedded, each once: a buffer view of
///   the binary chunk in .glb; in .gltf the one buffer (views and images) is a base64 data URI, so
///   a .gltf is one self-contained file (no paths, no network). Extensions written are listed in
///   extensionsUsed.
/// - GltfOptions::extras, joint_extras and each material's extras: written as given (checked JSON).
/// - a value that does not fit a float (JSON and the buffer hold floats) is refused.
/// - +Y up, as glTF requires: positions and joints are rotated from `GltfOptions::up` to +Y.
/// - little-endian binary, every buffer view 4-byte aligned, floats (32 bit) throughout.
///
/// Units are the mesh's.

#include "chibi/error.hpp"
#include "chibi/geometry/axis.hpp"
#include "chibi/io/detail/gltf.hpp"
#include "chibi/io/file.hpp"
#include "chibi/io/mesh_file.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/skeleton/skeleton.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products (the writer's +Y frame, normals)

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace chibi::io {

/// @brief How a texture is sampled: glTF's sampler numbers (0: not given, the viewer's choice).
struct GltfSampler {
  int mag_filter = 9729;  ///< 9728 NEAREST, 9729 LINEAR, 0 not given
  int min_filter = 9987;  ///< 9728, 9729, 9984-9987 (the mipmap ones), 0 not given
  int wrap_s = 10497;     ///< 33071 CLAMP_TO_EDGE, 33648 MIRRORED_REPEAT, 10497 REPEAT
  int wrap_t = 10497;
  bool operator==(const GltfSampler& o) const {
    return mag_filter == o.mag_filter && min_filter == o.min_filter && wrap_s == o.wrap_s && wrap_t == o.wrap_t;
  }
};

/// @brief One texture of a material: its image (PNG or JPEG bytes) and how it is sampled, on
/// TEXCOORD_0.
struct GltfTexture {
  std::string image;       ///< the image file's bytes ("" for none)
  std::string image_name;  ///< its file name, kept as the image's name
  GltfSampler sampler;     ///< chibi's default for an OBJ texture: linear, mipmapped, repeated
  double scale = 1;        ///< normalTexture.scale or occlusionTexture.strength (unused for the others)
  /// the texture reference's extensions as a JSON object text ("" none): KHR_texture_transform
  /// only (the UVs are written as read, so a transform still applies)
  std::string extensions;
  bool empty() const { return image.empty(); }
};

/// @brief A glTF material: base colour, metal and roughness, the normal, occlusion and emissive
/// maps, alpha and sidedness; with the extensions chibi can carry and its extras.
struct GltfMaterial {
  std::string name;
  std::array<double, 4> base_color{{1, 1, 1, 1}};  ///< linear RGBA in [0, 1]
  GltfTexture base_color_texture;                  ///< (OBJ: map_Kd)
  double metallic = 0, roughness = 1;              ///< metallicFactor, roughnessFactor (OBJ: 0, 1)
  GltfTexture metallic_roughness_texture;          ///< roughness in G, metal in B
  GltfTexture normal_texture;                      ///< tangent space; scale: normalTexture.scale
  GltfTexture occlusion_texture;                   ///< in R; scale: occlusionTexture.strength
  GltfTexture emissive_texture;
  std::array<double, 3> emissive{{0, 0, 0}};  ///< emissiveFactor, linear RGB in [0, 1]
  bool double_sided = true;                   ///< doubleSided (OBJ materials: true)
  std::string alpha_mode = "OPAQUE";          ///< OPAQUE, MASK or BLEND
  double alpha_cutoff = 0.5;                  ///< alphaCutoff (MASK)
  /// the material's extensions as a JSON object text ("" none): KHR_materials_unlit and
  /// KHR_materials_emissive_strength, the ones the output still satisfies
  std::string extensions;
  std::string extras;  ///< the material's extras, JSON text ("" none)
};

/// @brief The `extras` of a glTF file's objects (JSON texts, "" for none), passed from read_gltf
/// to write_gltf; materials and joints keep theirs in GltfMaterial::extras and GltfSkin::extras.
struct GltfExtras {
  std::string asset, scene;
  std::string mesh_node;                 ///< the first node holding a mesh read (the output's mesh node)
  std::string mesh;                      ///< the first mesh read (the output's one mesh)
  std::string skin;                      ///< the first skin used (the output's one skin)
  std::map<int, std::string> primitive;  ///< by material (-1: none): the first primitive's of that material
};

/// @brief What a glTF file carries beyond positions, triangles and the skin.
struct GltfSurface {
  TexCoords UV;                ///< #UV by 2 texture coordinates (OBJ convention: v up)
  std::vector<int> corner_uv;  ///< 3 * #F: the UV row of corner k of triangle f at 3f+k (-1 none); empty: no UVs
  std::vector<int> triangle_material;   ///< #F: index into materials (-1 none); empty: no materials
  std::vector<GltfMaterial> materials;  ///< referenced by triangle_material
};

/// @brief Where triangles of a read glTF came from: the node, mesh, primitive and material.
struct GltfPrimitiveRef {
  int node = -1, mesh = -1, primitive = -1;
  int material = -1;  ///< index into the file's materials (= GltfSurface::materials), -1 for none
};

/// @brief The skin of a read glTF: its joints as nodes of the file, and the weights.
struct GltfSkin {
  std::vector<std::string> names;     ///< #J node names ("node<k>" for a node without one)
  std::vector<int> parent;            ///< #J the nearest ancestor node that is a joint (index into names), -1 none
  std::vector<int> node;              ///< #J the node index in the file
  Positions<double> positions;        ///< #J by 3 joint positions in the world, as the nodes pose them
  Eigen::MatrixXd W;                  ///< #V by #J weights (rows sum to 1; 0 for a vertex no joint moves)
  std::vector<std::string> humanoid;  ///< #J the VRM humanoid bone of the joint ("hips", ...; "" none)
  std::vector<std::string> extras;    ///< #J the joint node's extras, JSON text ("" none); empty: none
  /// #J rest transform of each joint relative to its parent joint (the root's: to the world), as
  /// translation, rotation (x y z w) and scale; the node's own TRS with any node between the two
  /// joints (an armature above the root) folded in. Empty for a skin made by hand: translations
  /// only (positions), no rotation, unit scale.
  Positions<double> translation;
  Eigen::MatrixX4d rotation;
  Positions<double> scale;
};

/// @brief One animated property of one joint: a glTF animation channel and its sampler.
struct GltfChannel {
  int joint = -1;    ///< index into the skin's joints (GltfSkin::names; the written skeleton's joints)
  std::string path;  ///< "translation", "rotation" or "scale"
  std::string interpolation = "LINEAR";  ///< LINEAR, STEP or CUBICSPLINE
  std::vector<double> times;             ///< #K key times in seconds, strictly increasing
  /// #K by 3 (translation, scale) or 4 (rotation, x y z w) values, relative to the parent joint as
  /// GltfSkin::translation / rotation / scale; CUBICSPLINE: 3 #K rows (in-tangent, value,
  /// out-tangent of each key, as glTF stores them)
  Eigen::MatrixXd values;
};

/// @brief A glTF animation (a clip): its channels on the skin's joints.
struct GltfAnimation {
  std::string name;
  std::vector<GltfChannel> channels;
};

/// @brief What read_gltf gives: one welded surface, what it needs to be written back as glTF, and
/// the skin when every primitive read has the same one.
struct GltfModel {
  std::string source;                   ///< the path (or name) read
  Positions<double> V;                  ///< #V by 3 world positions (glTF: +Y up, metres)
  Triangles F;                          ///< #F by 3 triangles
  GltfSurface surface;                  ///< UVs per corner (OBJ convention) and the file's materials
  std::vector<int> triangle_primitive;  ///< #F: index into primitives
  std::vector<GltfPrimitiveRef> primitives;
  std::optional<GltfSkin> skin;                  ///< the joints and weights, when every primitive has the same skin
  std::vector<GltfAnimation> animations;         ///< the clips' channels on the skin's joints (none without a skin)
  GltfExtras extras;                             ///< the extras of the asset, scene, mesh node, mesh, primitives, skin
  std::vector<std::string> extensions_required;  ///< the file's extensionsRequired (those chibi reads)
  std::vector<std::string> warnings;             ///< what was left out, one line each, naming the file
};

/// @brief Options of the glTF writer.
struct GltfOptions {
  Axis up = Axis::pos_y;  ///< the up axis of the data given; rotated into +Y
  std::string mesh_name = "chibi";
  /// false: W is #V by #bones, a bone's weight goes to its parent joint's node (chibi's bones);
  /// true: W is #V by #joints, column j is joint j's node's weight (a glTF skin's own weights)
  bool weights_per_joint = false;
  /// #J by 4 rest rotation (x y z w) of each joint relative to its parent joint (the root's: in the
  /// frame of `up`); empty: none. Each joint's translation is then solved so that it stands at its
  /// skeleton position, and the inverse bind matrices undo the whole transform.
  Eigen::MatrixX4d joint_rotations;
  Positions<double> joint_scales;  ///< #J by 3 rest scale of each joint; empty: 1
  /// clips on the joints (GltfChannel::joint indexes the skeleton's joints), values relative to the
  /// parent joint as the rest rotations and scales (the root's in the frame of `up`)
  std::vector<GltfAnimation> animations;
  GltfExtras extras;                      ///< written on the asset, scene, mesh node, mesh, primitives, skin
  std::vector<std::string> joint_extras;  ///< #J (or empty) each joint node's extras, JSON text ("" none)
  /// extensions to list in extensionsRequired as well as extensionsUsed when the output uses them
  /// (e.g. a required KHR_texture_transform of the input)
  std::vector<std::string> extensions_required;
};

/// @brief The two glTF containers: binary .glb, JSON .gltf.
enum class GltfContainer { glb, gltf };

/// @brief True when the path's extension is .glb or .gltf (case-insensitive).
inline bool is_gltf_path(const std::filesystem::path& path) {
  const std::string ext = chibi::detail::io::lower(path.extension().string());
  return ext == ".glb" || ext == ".gltf";
}

/// @brief The container of a path's extension.
/// @throws chibi::Error (unsupported) for an extension other than .glb or .gltf, naming the path.
inline GltfContainer gltf_container_from_path(const std::filesystem::path& path) {
  const std::string ext = chibi::detail::io::lower(path.extension().string());
  if (ext == ".glb") return GltfContainer::glb;
  if (ext == ".gltf") return GltfContainer::gltf;
  chibi::detail::fail(ErrorCode::unsupported, "gltf_container_from_path", "'", path.string(),
                      "' is not a glTF file name (expected .glb or .gltf)");
}

/// @brief UVs and materials of a MeshFile for glTF: each triangle corner's UV from its polygon's
/// corner, and the OBJ's materials from its `mtllib` files (read beside the OBJ, MeshFile::source)
/// with their `Kd` and `map_Kd` textures (read and embedded).
///
/// A library, material or texture that cannot be read, or a texture that is not PNG or JPEG, is
/// left out with a warning (the material keeps its colour); nothing is fetched from a network.
/// @param[in] m what was read (any format; only OBJ has UVs and materials)
/// @param[out] warnings when not null, gets one line per thing left out, naming the file
inline GltfSurface gltf_surface(const MeshFile& m, std::vector<std::string>* warnings = nullptr) {
  namespace fs = std::filesystem;
  namespace g = chibi::detail::io::gltf;
  auto warn = [warnings](std::string w) {
    if (warnings) warnings->push_back(std::move(w));
  };
  GltfSurface s;
  const std::size_t nf = static_cast<std::size_t>(m.F.rows());
  // === UVs: triangle corner -> the polygon corner at the same vertex
  if (!m.corner_uv.empty() && m.UV.rows() > 0 && m.polygon_of_triangle.size() == nf) {
    s.UV = m.UV;
    s.corner_uv.assign(3 * nf, -1);
    for (std::size_t f = 0; f < nf; ++f) {
      const auto p = static_cast<std::size_t>(m.polygon_of_triangle[f]);
      for (int k = 0; k < 3; ++k)
        for (int c = m.polygon_start[p]; c < m.polygon_start[p + 1]; ++c)
          if (m.corner_vertex[static_cast<std::size_t>(c)] == m.F(static_cast<Eigen::Index>(f), k)) {
            s.corner_uv[3 * f + static_cast<std::size_t>(k)] = m.corner_uv[static_cast<std::size_t>(c)];
            break;
          }
    }
  }
  // === materials: usemtl names, looked up in the mtllib files
  if (m.obj.materials.empty() || m.obj.polygon_material.empty() || m.polygon_of_triangle.size() != nf) return s;
  const fs::path folder = fs::path(m.source).parent_path();
  std::vector<std::pair<g::MtlMaterial, fs::path>> library;  // material, the folder of its .mtl
  for (const std::string& lib : m.obj.material_libraries) {
    const fs::path path = folder / lib;
    try {
      for (auto& mat : g::parse_mtl(read_file(path, "gltf_surface"))) library.emplace_back(mat, path.parent_path());
    } catch (const Error& e) {
      warn(std::string("material library left out: ") + e.what());
    }
  }
  for (const std::string& name : m.obj.materials) {
    GltfMaterial out;
    out.name = name;
    auto it = std::find_if(library.begin(), library.end(), [&](const auto& l) { return l.first.name == name; });
    if (it == library.end()) {
      warn("material '" + name + "' of " + m.source + " is in no material library; written white");
      s.materials.push_back(std::move(out));
      continue;
    }
    const g::MtlMaterial& mat = it->first;
    if (mat.has_kd) out.base_color = {{mat.kd[0], mat.kd[1], mat.kd[2], 1}};
    if (!mat.map_kd.empty()) {
      std::string file = mat.map_kd;
      std::replace(file.begin(), file.end(), '\\', '/');
      const fs::path path = it->second / file;
      try {
        std::string bytes = read_file(path, "gltf_surface");
        if (*g::image_mime_type(bytes) == '\0') {
          warn("texture " + path.string() + " of material '" + name + "' is neither PNG nor JPEG; left out");
        } else {
          if (!mat.has_kd) out.base_color = {{1, 1, 1, 1}};  // the texture alone gives the colour
          out.base_color_texture.image = std::move(bytes);
          out.base_color_texture.image_name = path.filename().string();
        }
      } catch (const Error& e) {
        warn(std::string("texture of material '") + name + "' left out: " + e.what());
      }
    }
    s.materials.push_back(std::move(out));
  }
  s.triangle_material.resize(nf);
  for (std::size_t f = 0; f < nf; ++f)
    s.triangle_material[f] = m.obj.polygon_material[static_cast<std::size_t>(m.polygon_of_triangle[f])];
  return s;
}

}  // namespace chibi::io

#include "chibi/io/detail/gltf_read.hpp"
#include "chibi/io/detail/gltf_write.hpp"

namespace chibi::io {

/// @brief A skinned character as glTF 2.0 bytes (see the file comment for what is written).
/// @tparam DV, DW Eigen expressions (float or double)
/// @param[in] container glb (binary) or gltf (JSON with the buffer as a data URI)
/// @param[in] V #V by 3 positions, in the frame of `options.up`
/// @param[in] F #F by 3 triangles
/// @param[in] skeleton the rig in its rest pose, same frame as V
/// @param[in] W #V by #bones bone weights, column b for skeleton.bones()[b] (as Stylizer::weights());
///            #V by #joints with GltfOptions::weights_per_joint
/// @param[in] surface UVs and materials (gltf_surface), or empty
/// @throws chibi::InvalidInput (invalid_argument) for wrong shapes, non-finite values, indices out
///         of range, a skeleton that is not a tree, a surface whose sizes do not match F, a value
///         beyond a float's range, extras that are not JSON or extensions that are not an object.
template <class DV, class DF, class Scalar, class DW>
std::string write_gltf_string(GltfContainer container, const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F,
                              const Skeleton<Scalar>& skeleton, const Eigen::MatrixBase<DW>& W,
                              const GltfSurface& surface = {}, const GltfOptions& options = {}) {
  chibi::detail::io::gltf::Input in{Positions<double>(V.template cast<double>()), Triangles(F.template cast<int>()),
                                    skeleton.template cast<double>(), Eigen::MatrixXd(W.template cast<double>())};
  return chibi::detail::io::gltf::write(container, in, surface, options);
}

/// @brief Writes a skinned character as .glb or .gltf (by the path's extension), atomically.
/// @throws as write_gltf_string; chibi::Error (unsupported) for another extension, (io_error)
///         naming the path when it cannot be written (nothing partial is left).
template <class DV, class DF, class Scalar, class DW>
void write_gltf(const std::filesystem::path& path, const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F,
                const Skeleton<Scalar>& skeleton, const Eigen::MatrixBase<DW>& W, const GltfSurface& surface = {},
                const GltfOptions& options = {}) {
  const GltfContainer c = gltf_container_from_path(path);
  write_file_atomic(path, write_gltf_string(c, V, F, skeleton, W, surface, options), "write_gltf");
}

/// @brief Reads glTF 2.0 bytes (.glb or .gltf JSON, told apart by the first bytes) into one surface
/// (see the file comment for what is read).
/// @param[in] bytes the file's contents
/// @param[in] name the name used in messages and GltfModel::source
/// @param[in] folder where relative URIs (external .bin and images) are read from; empty: such
///            URIs are refused (a string has no folder)
/// @throws chibi::Error (parse_error) naming the file and the element, e.g. `accessors[3]: ...`,
///         for a truncated or malformed container, bad JSON, references or ranges out of bounds,
///         non-finite values, no triangles; (unsupported) for a required extension chibi does not
///         implement, a URI with a scheme (http, https, file, ...) or an absolute path, glTF 1;
///         (io_error) when an external file cannot be read.
inline GltfModel read_gltf_string(std::string bytes, const std::string& name = "(string)",
                                  const std::filesystem::path& folder = {}) {
  GltfModel m;
  m.source = name;
  chibi::detail::io::gltf::Reader reader(std::move(bytes), name, folder, !folder.empty(), m.warnings);
  chibi::detail::io::gltf::read_model(reader, m);
  return m;
}

/// @brief Reads a .glb or .gltf file; relative URIs are read beside it.
/// @throws as read_gltf_string; chibi::Error (io_error) when the file cannot be read.
inline GltfModel read_gltf(const std::filesystem::path& path) {
  std::filesystem::path folder = path.parent_path();
  if (folder.empty()) folder = ".";
  return read_gltf_string(read_file(path, "read_gltf"), path.string(), folder);
}

/// @brief A MeshFile of a read glTF (positions, triangles, UVs per corner), for the algorithms
/// and for writing it as OBJ, OFF, PLY or STL.
inline MeshFile gltf_mesh_file(const GltfModel& g) {
  MeshFile m = make_mesh_file(g.V, g.F);
  m.source = g.source;
  if (!g.surface.corner_uv.empty()) {
    m.UV = g.surface.UV;
    m.corner_uv = g.surface.corner_uv;
  }
  return m;
}

}  // namespace chibi::io
