// What a glTF input passes to chibi's glTF output (issue 13): the JSON writer (compact, escapes,
// numbers as read); extras of the asset, scene, mesh node, mesh, primitives, skin, joints and
// materials, with the extensions the output satisfies (and the others named in a warning);
// normal, occlusion, emissive and metallic-roughness textures with their samplers, and the
// tangents a normal map needs; several skins over one joint tree merged into one.
#include "support/bytes.hpp"

#include <chibi/io/detail/json.hpp>
#include <chibi/io/gltf.hpp>
#include <chibi/samples/samples.hpp>

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace json = chibi::detail::io::json;

namespace {

/// Two JSON values are the same (type, value, members in order), offsets and literals aside.
bool same(const json::Value& a, const json::Value& b) {
  if (a.type != b.type) return false;
  switch (a.type) {
    case json::Value::Type::null:
      return true;
    case json::Value::Type::boolean:
      return a.boolean == b.boolean;
    case json::Value::Type::number:
      return a.number == b.number && std::signbit(a.number) == std::signbit(b.number);
    case json::Value::Type::string:
      return a.string == b.string;
    case json::Value::Type::array:
      if (a.items.size() != b.items.size()) return false;
      for (std::size_t k = 0; k < a.items.size(); ++k)
        if (!same(a.items[k], b.items[k])) return false;
      return true;
    case json::Value::Type::object:
      if (a.members.size() != b.members.size()) return false;
      for (std::size_t k = 0; k < a.members.size(); ++k)
        if (a.members[k].first != b.members[k].first || !same(a.members[k].second, b.members[k].second)) return false;
      return true;
  }
  return false;
}

json::Value parse(const std::string& s) { return json::parse(s, "test", "test.json"); }

json::Value number(double x) {
  json::Value v;
  v.type = json::Value::Type::number;
  v.number = x;
  return v;
}

/// The .gltf JSON's member `key` of an object (added when missing).
json::Value& member(json::Value& obj, const std::string& key) {
  for (auto& m : obj.members)
    if (m.first == key) return m.second;
  obj.members.emplace_back(key, json::Value{});
  obj.members.back().second.type = json::Value::Type::object;
  return obj.members.back().second;
}

void set(json::Value& obj, const std::string& key, const std::string& text) { member(obj, key) = parse(text); }

std::string all(const std::vector<std::string>& w) {
  std::string s;
  for (const auto& x : w) s += x + "\n";
  return s;
}

/// A tiny PNG's bytes (the signature and made-up chunks: chibi only sniffs the signature).
std::string png(const std::string& tag) { return std::string("\x89PNG\r\n\x1a\n", 8) + "IHDR" + tag; }

}  // namespace

TEST_CASE("glTF pass-through: the JSON writer is compact, escapes strings and writes numbers as read") {
  // nested objects, escapes (a 2-byte and a 4-byte character, a control character, \/), large
  // integers, -0, 1.0 and 1E5 kept as written, a number too small for a double (0)
  const std::string text =
      " { \"a\" : [ 1 , 2.5 , \"\\u00e9\\ud83d\\ude00\\u0001\\n\\t\\\"\\\\\\/\" ] , \"b\" : { \"c\" : null , "
      "\"d\" : true , \"e\" : false , \"f\" : { } , \"g\" : [ ] } , \"big\" : 12345678901234567890 , "
      "\"neg\" : -0 , \"one\" : 1.0 , \"e5\" : 1E5 , \"tiny\" : 1e-400 } ";
  const json::Value v = parse(text);
  const std::string out = json::to_text(v);
  CHECK(out ==
        "{\"a\":[1,2.5,\"\xC3\xA9\xF0\x9F\x98\x80\\u0001\\n\\t\\\"\\\\/\"],\"b\":{\"c\":null,\"d\":true,\"e\":false,"
        "\"f\":{},\"g\":[]},\"big\":12345678901234567890,\"neg\":-0,\"one\":1.0,\"e5\":1E5,\"tiny\":0}");
  CHECK(same(parse(out), v));
  CHECK(json::to_text(parse(out)) == out);  // a fixed point
  // numbers made in code: integers below 2^53 as integers, others the shortest text that reads back
  CHECK(json::to_text(number(3)) == "3");
  CHECK(json::to_text(number(-42)) == "-42");
  CHECK(json::to_text(number(-0.0)) == "-0");
  CHECK(json::to_text(number(9007199254740991.0)) == "9007199254740991");
  CHECK(json::to_text(number(0.1)) == "0.1");
  CHECK(json::to_text(number(1e300)) == "1e+300");
  for (const double x : {0.1, 1.0 / 3, 2.0 / 3 * 1e-300, 123456.789e10, std::numeric_limits<double>::denorm_min(),
                         std::numeric_limits<double>::max(), 9007199254740993.0 * 4})
    CHECK(parse(json::to_text(number(x))).number == x);
  json::Value changed = v;  // a number changed after reading is written from its value
  changed.members[0].second.items[0].number = 7;
  CHECK(json::to_text(changed).rfind("{\"a\":[7,", 0) == 0);
  // NaN and infinities have no JSON text
  for (const double x : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    try {
      (void)json::to_text(number(x));
      FAIL("no exception");
    } catch (const chibi::Error& e) {
      CHECK(e.code() == chibi::ErrorCode::invalid_argument);
      CHECK(std::string(e.what()).find("not finite") != std::string::npos);
    }
  }
  // a string that is not UTF-8 (made in code) is written with '_' for its non-ASCII bytes
  json::Value bad;
  bad.type = json::Value::Type::string;
  bad.string = "a\xff\xc3";
  CHECK(json::to_text(bad) == "\"a__\"");
}

TEST_CASE("glTF pass-through: extras and the extensions the output satisfies go from read_gltf to write_gltf") {
  const auto s = chibi::samples::human<double>();
  const auto& skel = s.skeleton;
  const auto nb = static_cast<Eigen::Index>(skel.bones().size());
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(s.mesh.V.rows(), nb);
  for (Eigen::Index i = 0; i < W.rows(); ++i) W(i, i % nb) = 1;
  chibi::io::GltfSurface surface;
  surface.materials.resize(2);
  surface.materials[0].name = "skin";
  surface.materials[1].name = "cloth";
  surface.triangle_material.resize(static_cast<std::size_t>(s.mesh.F.rows()));
  for (std::size_t f = 0; f < surface.triangle_material.size(); ++f) surface.triangle_material[f] = f % 2 ? 1 : 0;
  const std::string plain =
      chibi::io::write_gltf_string(chibi::io::GltfContainer::gltf, s.mesh.V, s.mesh.F, skel, W, surface);
  // extras everywhere (nested objects, unicode escapes, large integers, numbers as written),
  // extensions chibi carries (unlit, emissive strength) and some it cannot (named)
  const std::string E =
      "{\"n\":{\"deep\":[1,{\"x\":\"\\u00e9\\ud83d\\ude00\\u0001\"}]},\"big\":12345678901234567890,"
      "\"f\":0.1,\"neg\":-0.0,\"e\":1E5}";
  const std::string E_out =
      "{\"n\":{\"deep\":[1,{\"x\":\"\xC3\xA9\xF0\x9F\x98\x80\\u0001\"}]},"
      "\"big\":12345678901234567890,\"f\":0.1,\"neg\":-0.0,\"e\":1E5}";
  json::Value doc = parse(plain);
  set(member(doc, "asset"), "extras", "{\"author\":\"\\u5f20\",\"id\":9007199254740993}");
  set(member(doc, "scenes").items[0], "extras", "[1,2,{\"s\":\"scene\"}]");
  set(doc, "extensions", "{\"VRMC_vrm\":{\"specVersion\":\"1.0\"}}");
  auto& nodes = member(doc, "nodes").items;
  set(nodes[0], "extras", "{\"mesh node\":true}");
  set(nodes[1], "extras", E);                           // the root joint (pelvis)
  set(nodes[5], "extras", "\"a string is JSON too\"");  // another joint
  set(nodes[5], "extensions", "{\"VRMC_node_constraint\":{\"constraint\":{}}}");
  set(nodes[6], "extensions", "{\"VRMC_node_constraint\":{\"constraint\":{}}}");
  set(member(doc, "skins").items[0], "extras", "{\"skin\":-1.5e-7}");
  auto& mesh = member(doc, "meshes").items[0];
  set(mesh, "extras", "{\"targetNames\":[\"smile\"]}");
  set(member(mesh, "primitives").items[0], "extras", "{\"p\":0}");
  set(member(mesh, "primitives").items[1], "extras", "{\"p\":1}");
  auto& mats = member(doc, "materials").items;
  set(mats[0], "extras", E);
  set(mats[0], "extensions",
      "{\"KHR_materials_emissive_strength\":{\"emissiveStrength\":4.5},\"VRMC_materials_mtoon\":{\"specVersion\":"
      "\"1.0\"}}");
  set(mats[1], "extensions", "{\"KHR_materials_unlit\":{}}");
  const auto in = chibi::io::read_gltf_string(json::to_text(doc), "extras.gltf");
  // === read: each as compact JSON text, numbers as written
  CHECK(in.extras.asset == "{\"author\":\"\xE5\xBC\xA0\",\"id\":9007199254740993}");
  CHECK(in.extras.scene == "[1,2,{\"s\":\"scene\"}]");
  CHECK(in.extras.mesh_node == "{\"mesh node\":true}");
  CHECK(in.extras.mesh == "{\"targetNames\":[\"smile\"]}");
  CHECK(in.extras.skin == "{\"skin\":-1.5e-7}");
  REQUIRE(in.extras.primitive.size() == 2);
  CHECK(in.extras.primitive.at(0) == "{\"p\":0}");
  CHECK(in.extras.primitive.at(1) == "{\"p\":1}");
  REQUIRE(in.skin);
  REQUIRE(in.skin->extras.size() == skel.joints.size());
  CHECK(in.skin->extras[0] == E_out);
  CHECK(in.skin->extras[4] == "\"a string is JSON too\"");
  CHECK(in.skin->extras[1].empty());
  REQUIRE(in.surface.materials.size() == 2);
  CHECK(in.surface.materials[0].extras == E_out);
  CHECK(in.surface.materials[0].extensions == "{\"KHR_materials_emissive_strength\":{\"emissiveStrength\":4.5}}");
  CHECK(in.surface.materials[1].extensions == "{\"KHR_materials_unlit\":{}}");
  // the ones left out, one warning each, naming where and how many more
  const std::string w = all(in.warnings);
  CAPTURE(w);
  CHECK(in.warnings.size() == 3);
  CHECK(w.find("'VRMC_node_constraint' is left out (on nodes[5] and 1 more)") != std::string::npos);
  CHECK(w.find("'VRMC_materials_mtoon' is left out (on materials[0])") != std::string::npos);
  CHECK(w.find("'VRMC_vrm' is left out (on the file)") != std::string::npos);

  // === written with what was read, and read again: the same texts
  chibi::io::GltfOptions o;
  o.weights_per_joint = true;
  o.extras = in.extras;
  o.joint_extras = in.skin->extras;
  chibi::Skeleton<double> joints;
  for (std::size_t j = 0; j < in.skin->names.size(); ++j)
    joints.add(in.skin->names[j], in.skin->positions.row(static_cast<Eigen::Index>(j)).transpose(), in.skin->parent[j],
               chibi::BoneLabel::other);
  for (const auto c : {chibi::io::GltfContainer::glb, chibi::io::GltfContainer::gltf}) {
    const std::string bytes = chibi::io::write_gltf_string(c, in.V, in.F, joints, in.skin->W, in.surface, o);
    const auto back = chibi::io::read_gltf_string(bytes, "back.glb");
    CHECK(back.warnings.empty());
    CHECK(back.extras.asset == in.extras.asset);
    CHECK(back.extras.scene == in.extras.scene);
    CHECK(back.extras.mesh_node == in.extras.mesh_node);
    CHECK(back.extras.mesh == in.extras.mesh);
    CHECK(back.extras.skin == in.extras.skin);
    CHECK(back.extras.primitive == in.extras.primitive);
    REQUIRE(back.skin);
    CHECK(back.skin->extras == in.skin->extras);
    REQUIRE(back.surface.materials.size() == 2);
    for (std::size_t k = 0; k < 2; ++k) {
      CHECK(back.surface.materials[k].extras == in.surface.materials[k].extras);
      CHECK(back.surface.materials[k].extensions == in.surface.materials[k].extensions);
    }
    if (c == chibi::io::GltfContainer::gltf) {  // the extensions written are declared
      const json::Value out = parse(bytes);
      const json::Value* used = out.find("extensionsUsed");
      REQUIRE(used);
      CHECK(json::to_text(*used) == "[\"KHR_materials_emissive_strength\",\"KHR_materials_unlit\"]");
      CHECK_FALSE(out.find("extensionsRequired"));
      CHECK_FALSE(out.find("extensions"));
    }
  }
  // extras that are not JSON, or extensions that are not an object, are refused by name
  for (int k = 0; k < 3; ++k) {
    chibi::io::GltfOptions bad = o;
    auto surf = in.surface;
    if (k == 0) bad.extras.mesh = "{\"a\":}";
    if (k == 1) bad.joint_extras[2] = "nan";
    if (k == 2) surf.materials[1].extensions = "[1]";
    try {
      (void)chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, in.V, in.F, joints, in.skin->W, surf, bad);
      FAIL("no exception");
    } catch (const chibi::Error& e) {
      CHECK(e.code() == chibi::ErrorCode::invalid_argument);
      const std::string msg = e.what();
      CHECK(msg.find(k == 0   ? "the mesh's extras is not JSON"
                     : k == 1 ? "joint 2 '"
                              : "materials[1] extensions is not a JSON object") != std::string::npos);
    }
  }
}

TEST_CASE("glTF pass-through: a value beyond a float's range is refused, not written as inf") {
  const auto s = chibi::samples::human<double>();
  const auto nb = static_cast<Eigen::Index>(s.skeleton.bones().size());
  const Eigen::MatrixXd W = Eigen::MatrixXd::Constant(s.mesh.V.rows(), nb, 1.0 / static_cast<double>(nb));
  for (int k = 0; k < 2; ++k) {
    auto V = s.mesh.V;
    auto skel = s.skeleton;
    if (k == 0) V(3, 1) = 1e39;
    if (k == 1) skel.joints[2].position.x() = -1e39;
    try {
      (void)chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, V, s.mesh.F, skel, W);
      FAIL("no exception");
    } catch (const chibi::Error& e) {
      CHECK(e.code() == chibi::ErrorCode::invalid_argument);
      CHECK(std::string(e.what()).find("does not fit a 32-bit float") != std::string::npos);
    }
  }
}

TEST_CASE("glTF pass-through: normal, occlusion, emissive and metallic-roughness textures, samplers, tangents") {
  const auto s = chibi::samples::human<double>();
  const auto& V = s.mesh.V;
  const auto& F = s.mesh.F;
  const auto nb = static_cast<Eigen::Index>(s.skeleton.bones().size());
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(V.rows(), nb);
  W.col(0).setOnes();
  // UVs: u along +x, v along +y (a projection from the front: the tangent follows +x)
  chibi::io::GltfSurface surface;
  surface.UV.resize(V.rows(), 2);
  const double x0 = V.col(0).minCoeff(), y0 = V.col(1).minCoeff();
  const double span = std::max(V.col(0).maxCoeff() - x0, V.col(1).maxCoeff() - y0);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    surface.UV(i, 0) = (V(i, 0) - x0) / span;
    surface.UV(i, 1) = (V(i, 1) - y0) / span;
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) surface.corner_uv.push_back(F(f, k));
  surface.triangle_material.assign(static_cast<std::size_t>(F.rows()), 0);
  surface.materials.resize(1);
  surface.materials[0].name = "pbr";
  auto& mat = surface.materials[0];
  const std::string orm = png("orm");  // occlusion and metal-roughness in one image, as exporters do
  mat.base_color_texture.image = png("base");
  mat.metallic_roughness_texture.image = orm;
  mat.occlusion_texture.image = orm;
  mat.occlusion_texture.scale = 0.75;
  mat.normal_texture.image = png("normal");
  mat.normal_texture.scale = 0.5;
  mat.normal_texture.sampler = {9728, 9728, 33071, 33648};
  mat.emissive_texture.image = png("emissive");
  mat.emissive_texture.extensions = "{\"KHR_texture_transform\":{\"offset\":[0.5,0],\"scale\":[2,2]}}";
  mat.emissive = {{1, 0.5, 0}};
  chibi::io::GltfOptions o;
  o.extensions_required = {"KHR_texture_transform"};
  const std::string text =
      chibi::io::write_gltf_string(chibi::io::GltfContainer::gltf, V, F, s.skeleton, W, surface, o);
  const json::Value doc = parse(text);
  // === the JSON: four images (the shared one once), two samplers, declared extensions
  CHECK(doc.find("images")->items.size() == 4);
  CHECK(json::to_text(*doc.find("samplers")) ==
        "[{\"magFilter\":9729,\"minFilter\":9987,\"wrapS\":10497,\"wrapT\":10497},"
        "{\"magFilter\":9728,\"minFilter\":9728,\"wrapS\":33071,\"wrapT\":33648}]");
  CHECK(json::to_text(*doc.find("extensionsUsed")) == "[\"KHR_texture_transform\"]");
  CHECK(json::to_text(*doc.find("extensionsRequired")) == "[\"KHR_texture_transform\"]");
  const json::Value& m0 = doc.find("materials")->items[0];
  CHECK(json::to_text(*m0.find("normalTexture")) == "{\"index\":2,\"scale\":0.5}");
  CHECK(json::to_text(*m0.find("occlusionTexture")) == "{\"index\":1,\"strength\":0.75}");
  CHECK(json::to_text(*m0.find("emissiveFactor")) == "[1,0.5,0]");
  CHECK(json::to_text(*m0.find("pbrMetallicRoughness")->find("metallicRoughnessTexture")) == "{\"index\":1}");
  // === read back: the same bytes, scales, samplers, transform
  const auto m = chibi::io::read_gltf_string(text, "pbr.gltf");
  CHECK(m.warnings.empty());
  REQUIRE(m.surface.materials.size() == 1);
  const auto& b = m.surface.materials[0];
  CHECK(b.base_color_texture.image == mat.base_color_texture.image);
  CHECK(b.metallic_roughness_texture.image == orm);
  CHECK(b.occlusion_texture.image == orm);
  CHECK(b.occlusion_texture.scale == 0.75);
  CHECK(b.normal_texture.image == mat.normal_texture.image);
  CHECK(b.normal_texture.scale == 0.5);
  CHECK(b.normal_texture.sampler == mat.normal_texture.sampler);
  CHECK(b.base_color_texture.sampler == chibi::io::GltfSampler{});
  CHECK(b.emissive_texture.image == mat.emissive_texture.image);
  CHECK(b.emissive_texture.extensions == mat.emissive_texture.extensions);
  CHECK(b.emissive[0] == 1);
  CHECK(b.emissive[1] == 0.5);
  CHECK(m.extensions_required == std::vector<std::string>{"KHR_texture_transform"});
  // === TANGENT: unit, across the written normal, w = +-1; on this front projection along +x
  const json::Value& prim = doc.find("meshes")->items[0].find("primitives")->items[0];
  const json::Value* tan = prim.find("attributes")->find("TANGENT");
  REQUIRE(tan);
  auto floats = [&](const json::Value& acc_index, int n) {
    const auto& acc = doc.find("accessors")->items[static_cast<std::size_t>(acc_index.number)];
    const auto& view = doc.find("bufferViews")->items[static_cast<std::size_t>(acc.find("bufferView")->number)];
    const std::string uri = doc.find("buffers")->items[0].find("uri")->string;
    std::string bin;  // base64, decoded here
    const std::string digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    unsigned acc_bits = 0;
    int nbits = 0;
    for (const char c : uri.substr(uri.find(',') + 1)) {
      if (c == '=') break;
      acc_bits = (acc_bits << 6) | static_cast<unsigned>(digits.find(c));
      nbits += 6;
      if (nbits >= 8) {
        nbits -= 8;
        bin += static_cast<char>((acc_bits >> nbits) & 0xFF);
      }
    }
    const auto count = static_cast<std::size_t>(acc.find("count")->number);
    std::vector<float> out(count * static_cast<std::size_t>(n));
    std::memcpy(out.data(), bin.data() + static_cast<std::size_t>(view.find("byteOffset")->number), 4 * out.size());
    return out;
  };
  const std::vector<float> T = floats(*tan, 4), N = floats(*prim.find("attributes")->find("NORMAL"), 3);
  REQUIRE(T.size() / 4 == N.size() / 3);
  int checked = 0;
  for (std::size_t o = 0; o < N.size() / 3; ++o) {
    const Eigen::Vector3d t(T[4 * o], T[4 * o + 1], T[4 * o + 2]), n(N[3 * o], N[3 * o + 1], N[3 * o + 2]);
    CHECK(std::abs(t.norm() - 1) < 1e-6);
    CHECK(std::abs(t.dot(n)) < 1e-5);
    CHECK(std::abs(std::abs(T[4 * o + 3]) - 1) == 0);
    if (std::abs(n.z()) > 0.7) {  // facing front or back: +x projected on the tangent plane
      const Eigen::Vector3d x = (Eigen::Vector3d::UnitX() - n * n.x()).normalized();
      CHECK(t.dot(x) > 0.9);
      // the bitangent cross(n, t) w runs along +y (v up the image)
      CHECK(n.cross(t).dot(Eigen::Vector3d::UnitY()) * T[4 * o + 3] > 0.5);
      ++checked;
    }
  }
  CHECK(checked > 100);
  // without a normal map, no TANGENT
  mat.normal_texture.image.clear();
  const json::Value plain =
      parse(chibi::io::write_gltf_string(chibi::io::GltfContainer::gltf, V, F, s.skeleton, W, surface));
  CHECK_FALSE(plain.find("meshes")->items[0].find("primitives")->items[0].find("attributes")->find("TANGENT"));

  // === a second UV set is read as the first, with a warning; a sampler value glTF has not, left out
  json::Value two = doc;
  auto& tm = member(two, "materials").items[0];
  set(tm, "normalTexture", "{\"index\":2,\"texCoord\":1}");
  set(member(two, "samplers").items[1], "wrapS", "12345");
  set(member(member(member(tm, "pbrMetallicRoughness"), "baseColorTexture"), "extensions"), "KHR_texture_transform",
      "{\"texCoord\":1,\"rotation\":0.5}");
  const auto m2 = chibi::io::read_gltf_string(json::to_text(two), "uv1.gltf");
  const std::string w = all(m2.warnings);
  CAPTURE(w);
  CHECK(w.find("materials[0].normalTexture uses TEXCOORD_1 or later; read as TEXCOORD_0") != std::string::npos);
  CHECK(w.find("samplers[1].wrapS 12345 is not a glTF value; left out") != std::string::npos);
  CHECK(w.find("KHR_texture_transform.texCoord is not 0") != std::string::npos);
  CHECK(m2.surface.materials[0].normal_texture.sampler.wrap_s == 10497);
  CHECK(m2.surface.materials[0].base_color_texture.extensions == "{\"KHR_texture_transform\":{\"rotation\":0.5}}");
}

namespace {

/// A file with a joint tree root -> a -> b, root -> c and two skinned meshes: mesh 0 on
/// skins[0] = [root, a, b], mesh 1 on skins[1] = [c, a] (another subset, another order). Joint a
/// is turned 90 degrees about z, so the file is not in its bind pose and its meshes are placed by
/// their skins. `ibm_shift` moves a's inverse bind matrix in skins[1]; `far` makes c a root of
/// its own (two trees).
std::string two_skins(double ibm_shift = 0, bool far = false) {
  std::string bin;
  auto put = [&](float x) { chibi_test::put(bin, x); };
  // positions: mesh 0 (3 vertices), mesh 1 (3 vertices), as bound (bind pose)
  for (float x : {0.f, 0.5f, 0.f, 0.f, 1.5f, 0.f, 0.5f, 2.5f, 0.f}) put(x);                 // 0..35
  for (float x : {1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.2f, 0.5f}) put(x);                   // 36..71
  for (std::uint8_t j : {0, 0, 0, 0, 1, 0, 0, 0, 2, 1, 0, 0}) bin += static_cast<char>(j);  // 72..83 JOINTS mesh 0
  for (float w : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.75f, 0.25f, 0.f, 0.f}) put(w);  // 84..131
  for (std::uint8_t j : {0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0}) bin += static_cast<char>(j);  // 132..143 mesh 1
  for (float w : {1.f, 0.f, 0.f, 0.f, 0.5f, 0.5f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f}) put(w);    // 144..191
  auto ibm = [&](float x, float y, float z) {
    for (float v : {1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, -x, -y, -z, 1.f}) put(v);
  };
  ibm(0, 0, 0), ibm(0, 1, 0), ibm(0, 2, 0);                    // 192..383 skins[0]
  ibm(1, 0, 0), ibm(0, 1 + static_cast<float>(ibm_shift), 0);  // 384..511 skins[1]
  const std::string b64 = chibi_test::base64(bin);
  auto view = [](int off, int len) {
    return "{\"buffer\":0,\"byteOffset\":" + std::to_string(off) + ",\"byteLength\":" + std::to_string(len) + "}";
  };
  auto acc = [](int v, int ct, int n, const char* t) {
    return "{\"bufferView\":" + std::to_string(v) + ",\"componentType\":" + std::to_string(ct) +
           ",\"count\":" + std::to_string(n) + ",\"type\":\"" + t + "\"}";
  };
  const double r = std::sqrt(0.5);
  return std::string("{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":") +
         (far ? "[0,1,4,5]" : "[0,1,5]") +
         "}],\"nodes\":["
         "{\"mesh\":0,\"skin\":0},"
         "{\"name\":\"root\",\"children\":" +
         (far ? "[2]" : "[2,4]") +
         "},"
         "{\"name\":\"a\",\"translation\":[0,1,0],\"rotation\":[0,0," +
         std::to_string(r) + "," + std::to_string(r) +
         "],\"children\":[3]},"
         "{\"name\":\"b\",\"translation\":[0,1,0]},"
         "{\"name\":\"c\",\"translation\":[1,0,0]},"
         "{\"mesh\":1,\"skin\":1}],"
         "\"skins\":[{\"joints\":[1,2,3],\"inverseBindMatrices\":6},{\"joints\":[4,2],\"inverseBindMatrices\":7}],"
         "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"JOINTS_0\":2,\"WEIGHTS_0\":3}}]},"
         "{\"primitives\":[{\"attributes\":{\"POSITION\":1,\"JOINTS_0\":4,\"WEIGHTS_0\":5}}]}],"
         "\"accessors\":[" +
         acc(0, 5126, 3, "VEC3") + "," + acc(1, 5126, 3, "VEC3") + "," + acc(2, 5121, 3, "VEC4") + "," +
         acc(3, 5126, 3, "VEC4") + "," + acc(4, 5121, 3, "VEC4") + "," + acc(5, 5126, 3, "VEC4") + "," +
         acc(6, 5126, 3, "MAT4") + "," + acc(7, 5126, 2, "MAT4") + "],\"bufferViews\":[" + view(0, 36) + "," +
         view(36, 36) + "," + view(72, 12) + "," + view(84, 48) + "," + view(132, 12) + "," + view(144, 48) + "," +
         view(192, 192) + "," + view(384, 128) + "],\"buffers\":[{\"byteLength\":" + std::to_string(bin.size()) +
         ",\"uri\":\"data:application/octet-stream;base64," + b64 + "\"}]}";
}

}  // namespace

TEST_CASE("glTF pass-through: two skins over one joint tree are merged into one") {
  // === the expected posed positions, worked out by hand: a's and b's joint matrices are both the
  // turn of 90 degrees about z through a's bind position (0, 1, 0); root's and c's the identity
  auto turn_a = [](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return Eigen::Vector3d(0, 1, 0) +
           Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) * (p - Eigen::Vector3d(0, 1, 0));
  };
  const Eigen::Vector3d p0(0, 0.5, 0), p1(0, 1.5, 0), p2(0.5, 2.5, 0), q0(1, 0, 0), q1(1, 1, 0), q2(0, 1.2, 0.5);
  const std::vector<Eigen::Vector3d> expected = {p0,                           // root
                                                 turn_a(p1),                   // a
                                                 turn_a(p2),                   // b 0.75, a 0.25
                                                 q0,                           // c
                                                 0.5 * q1 + 0.5 * turn_a(q1),  // c 0.5, a 0.5
                                                 turn_a(q2)};                  // a
  const auto m = chibi::io::read_gltf_string(two_skins(), "two_skins.gltf");
  CAPTURE(all(m.warnings));
  REQUIRE(m.skin);
  const auto& sk = *m.skin;
  // the union of the joints: skins[0]'s in order, then c
  CHECK(sk.names == std::vector<std::string>{"root", "a", "b", "c"});
  CHECK(sk.parent == std::vector<int>{-1, 0, 1, 0});
  CHECK((sk.positions.row(2).transpose() - Eigen::Vector3d(-1, 1, 0)).norm() < 1e-6);
  CHECK((sk.positions.row(3).transpose() - Eigen::Vector3d(1, 0, 0)).norm() < 1e-6);
  // every vertex where its own skin puts it, with its weights on the union's joints by name
  const std::vector<std::vector<std::pair<int, double>>> weights = {
      {{0, 1}}, {{1, 1}}, {{2, 0.75}, {1, 0.25}}, {{3, 1}}, {{3, 0.5}, {1, 0.5}}, {{1, 1}}};
  REQUIRE(m.V.rows() == 6);
  for (std::size_t v = 0; v < 6; ++v) {
    CAPTURE(v);
    Eigen::Index found = -1;
    for (Eigen::Index i = 0; i < m.V.rows(); ++i)
      if ((m.V.row(i).transpose() - expected[v]).norm() < 1e-6) found = i;
    REQUIRE(found >= 0);
    Eigen::VectorXd w = Eigen::VectorXd::Zero(4);
    for (const auto& [j, x] : weights[v]) w[j] += x;
    CHECK((sk.W.row(found).transpose() - w).cwiseAbs().maxCoeff() < 1e-7);
  }
  // === written (one skin) and read back: the same positions in its bind pose, the same weights
  chibi::Skeleton<double> joints;
  for (std::size_t j = 0; j < sk.names.size(); ++j)
    joints.add(sk.names[j], sk.positions.row(static_cast<Eigen::Index>(j)).transpose(), sk.parent[j],
               chibi::BoneLabel::other);
  chibi::io::GltfOptions o;
  o.weights_per_joint = true;
  o.joint_rotations = sk.rotation;
  o.joint_scales = sk.scale;
  const auto back = chibi::io::read_gltf_string(
      chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, m.V, m.F, joints, sk.W, {}, o), "back.glb");
  CHECK(back.warnings.empty());
  REQUIRE(back.skin);
  CHECK(back.skin->names == sk.names);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    CHECK((back.V.row(i) - m.V.row(i)).norm() < 1e-6);
    CHECK((back.skin->W.row(i) - sk.W.row(i)).cwiseAbs().maxCoeff() < 1e-6);
  }
  // === skins that disagree on a joint's inverse bind matrix, or make two trees: not used, named
  const auto shifted = chibi::io::read_gltf_string(two_skins(0.01), "shifted.gltf");
  CHECK_FALSE(shifted.skin);
  const std::string w1 = all(shifted.warnings);
  CAPTURE(w1);
  CHECK(w1.find("skins (skins[0], skins[1]) cannot be merged into one: skins[1] gives nodes[2] 'a' an inverse bind "
                "matrix") != std::string::npos);
  const auto apart = chibi::io::read_gltf_string(two_skins(0, true), "apart.gltf");
  CHECK_FALSE(apart.skin);
  CHECK(all(apart.warnings).find("cannot be merged into one: their joints make 2 trees, not one") != std::string::npos);
  CHECK(chibi::io::read_gltf_string(two_skins(1e-6), "close.gltf").skin);  // within the tolerance
}
