// glTF 2.0 input (chibi/io/gltf.hpp, read_gltf): chibi's own .glb / .gltf read back (positions,
// triangles, UVs, materials, skin compared with what was written, computed here from the
// inputs); hand-made files for strides, normalized and sparse accessors, node transforms, a
// mirroring node, skipped primitives and external buffers; malformed files refused by name; the
// JSON parser's strictness.
#include "support/bytes.hpp"
#include "support/fixtures.hpp"

#include <chibi/io/detail/json.hpp>
#include <chibi/io/gltf.hpp>
#include <chibi/samples/samples.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <tuple>
#include <vector>

namespace fs = std::filesystem;

namespace {

using chibi_test::base64;
using chibi_test::put;

void expect_error(const std::string& bytes, std::vector<std::string> fragments,
                  chibi::ErrorCode code = chibi::ErrorCode::parse_error) {
  try {
    (void)chibi::io::read_gltf_string(bytes, "bad.gltf");
    FAIL("no exception; expected one with: " << fragments.front());
  } catch (const chibi::Error& e) {
    const std::string msg = e.what();
    CAPTURE(msg);
    CHECK(e.code() == code);
    CHECK(msg.rfind("chibi::read_gltf: ", 0) == 0);
    CHECK(msg.find("bad.gltf") != std::string::npos);
    for (const auto& f : fragments) CHECK_MESSAGE(msg.find(f) != std::string::npos, "missing: " << f);
  }
}

/// A .gltf with one buffer (a data URI) around the given JSON members.
std::string gltf_text(const std::string& bin, const std::string& members) {
  return "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"byteLength\":" + std::to_string(bin.size()) +
         ",\"uri\":\"data:application/octet-stream;base64," + base64(bin) + "\"}]," + members + "}";
}

/// One triangle: 3 float positions, u16 indices; members of a minimal file.
std::string one_triangle(const std::string& accessor_extra = "", const std::string& index_extra = "") {
  std::string bin;
  for (float x : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(bin, x);
  for (std::uint16_t i : {0, 1, 2}) put(bin, i);
  put(bin, std::uint16_t{0});
  return gltf_text(bin,
                   "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,"
                   "\"byteLength\":6}],\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,"
                   "\"type\":\"VEC3\"" +
                       accessor_extra + "},{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"" +
                       index_extra +
                       "}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
                       "\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]");
}

}  // namespace

TEST_CASE("glTF read: chibi's own .glb and .gltf give back the positions, triangles, UVs, materials and skin") {
  const auto s = chibi::samples::human<double>();
  const auto& V = s.mesh.V;
  const auto& F = s.mesh.F;
  const auto& skel = s.skeleton;
  const Eigen::Index nv = V.rows(), nf = F.rows();
  const auto bones = skel.bones();
  const auto nb = static_cast<Eigen::Index>(bones.size());
  // two bones per vertex, 0.7 and 0.3
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(nv, nb);
  for (Eigen::Index i = 0; i < nv; ++i) {
    W(i, i % nb) += 0.7;
    W(i, (i * 7 + 3) % nb) += 0.3;
  }
  // a UV per corner that differs between neighbouring triangles (seams everywhere), two materials
  chibi::io::GltfSurface surface;
  surface.UV.resize(3 * nf, 2);
  surface.corner_uv.resize(static_cast<std::size_t>(3 * nf));
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Index c = 3 * f + k;
      surface.UV(c, 0) = 0.25 + 0.5 * V(F(f, k), 0) + (f % 2) * 0.125;
      surface.UV(c, 1) = 0.1 + 0.8 * V(F(f, k), 1);
      surface.corner_uv[static_cast<std::size_t>(c)] = static_cast<int>(c);
    }
  const std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + "not really an image";
  surface.materials.resize(2);
  surface.materials[0].name = "skin";
  surface.materials[0].base_color_texture.image = png;
  surface.materials[0].base_color_texture.image_name = "skin.png";
  surface.materials[1].name = "cloth";
  surface.materials[1].base_color = {{0.25, 0.5, 0.75, 1}};
  surface.materials[1].double_sided = false;
  surface.materials[1].alpha_mode = "MASK";
  surface.materials[1].alpha_cutoff = 0.25;
  surface.materials[1].metallic = 0.5;
  surface.triangle_material.resize(static_cast<std::size_t>(nf));
  for (Eigen::Index f = 0; f < nf; ++f) surface.triangle_material[static_cast<std::size_t>(f)] = f < nf / 2 ? 0 : 1;

  for (const auto container : {chibi::io::GltfContainer::glb, chibi::io::GltfContainer::gltf}) {
    CAPTURE(static_cast<int>(container));
    const std::string bytes = chibi::io::write_gltf_string(container, V, F, skel, W, surface);
    const auto m = chibi::io::read_gltf_string(bytes, "human.glb");
    CHECK(m.warnings.empty());
    // triangles in order (material 0's come first in the file, as in the input); corners at the
    // input's positions, rounded to float as the file stores them
    REQUIRE(m.F.rows() == nf);
    for (Eigen::Index f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c)
          REQUIRE(m.V(m.F(f, k), c) == static_cast<double>(static_cast<float>(V(F(f, k), c))));
    // one vertex per distinct position: the UV copies are welded back
    std::set<std::tuple<float, float, float>> distinct;
    for (Eigen::Index i = 0; i < nv; ++i)
      distinct.emplace(static_cast<float>(V(i, 0)), static_cast<float>(V(i, 1)), static_cast<float>(V(i, 2)));
    CHECK(m.V.rows() == static_cast<Eigen::Index>(distinct.size()));
    // UVs per corner, in OBJ's convention (v up) as given
    REQUIRE(m.surface.corner_uv.size() == static_cast<std::size_t>(3 * nf));
    for (Eigen::Index c = 0; c < 3 * nf; ++c) {
      const int u = m.surface.corner_uv[static_cast<std::size_t>(c)];
      REQUIRE(u >= 0);
      CHECK(std::abs(m.surface.UV(u, 0) - surface.UV(c, 0)) < 1e-6);
      CHECK(std::abs(m.surface.UV(u, 1) - surface.UV(c, 1)) < 1e-6);
    }
    // materials and the primitive of each triangle
    REQUIRE(m.surface.materials.size() == 2);
    CHECK(m.surface.materials[0].name == "skin");
    CHECK(m.surface.materials[0].base_color_texture.image == png);
    CHECK(m.surface.materials[0].base_color_texture.image_name == "skin.png");
    CHECK(m.surface.materials[0].double_sided);
    CHECK(m.surface.materials[0].metallic == 0);
    CHECK(m.surface.materials[1].base_color_texture.image.empty());
    CHECK(std::abs(m.surface.materials[1].base_color[2] - 0.75) < 1e-7);
    CHECK_FALSE(m.surface.materials[1].double_sided);
    CHECK(m.surface.materials[1].alpha_mode == "MASK");
    CHECK(std::abs(m.surface.materials[1].alpha_cutoff - 0.25) < 1e-7);
    CHECK(std::abs(m.surface.materials[1].metallic - 0.5) < 1e-7);
    REQUIRE(m.surface.triangle_material.size() == static_cast<std::size_t>(nf));
    for (Eigen::Index f = 0; f < nf; ++f)
      CHECK(m.surface.triangle_material[static_cast<std::size_t>(f)] == (f < nf / 2 ? 0 : 1));
    REQUIRE(m.primitives.size() == 2);
    CHECK(m.primitives[1].primitive == 1);
    // the skin: joint names, hierarchy and positions; a bone's weight on its parent joint
    REQUIRE(m.skin);
    const auto& sk = *m.skin;
    REQUIRE(sk.names.size() == skel.joints.size());
    for (std::size_t j = 0; j < skel.joints.size(); ++j) {
      CHECK(sk.names[j] == skel.joints[j].name);
      CHECK(sk.parent[j] == skel.joints[j].parent);
      CHECK((sk.positions.row(static_cast<Eigen::Index>(j)).transpose() - skel.joints[j].position).norm() < 1e-6);
    }
    for (Eigen::Index f = 0; f < nf; f += 97)
      for (int k = 0; k < 3; ++k) {
        const Eigen::Index i = F(f, k);
        Eigen::VectorXd expected = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(skel.joints.size()));
        for (Eigen::Index b = 0; b < nb; ++b) expected[bones[static_cast<std::size_t>(b)].parent] += W(i, b);
        CHECK((sk.W.row(m.F(f, k)).transpose() - expected).cwiseAbs().maxCoeff() < 1e-6);
      }
  }
}

TEST_CASE("glTF read: strides, normalized UVs, sparse positions, node transforms, a mirror, skipped primitives") {
  std::string bin;
  // view 0: 4 interleaved positions, stride 16 (x y z and a pad float)
  const float quad[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : quad) {
    for (float x : p) put(bin, x);
    put(bin, -99.0f);
  }
  // view 1 (byte 64): u8 indices, a quad as two triangles, padded to 8
  for (std::uint8_t i : {0, 1, 2, 0, 2, 3, 0, 0}) put(bin, i);
  // view 2 (byte 72): normalized u16 UVs
  for (std::uint16_t u : {0, 0, 65535, 0, 65535, 65535, 0, 32768}) put(bin, u);
  // view 3 (byte 88): sparse indices (u16) and values (2 VEC3): vertices 1 and 2 of a zero triangle
  for (std::uint16_t i : {1, 2}) put(bin, i);
  for (float x : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(bin, x);
  const std::string text = gltf_text(
      bin,
      "\"bufferViews\":[{\"buffer\":0,\"byteLength\":64,\"byteStride\":16},{\"buffer\":0,\"byteOffset\":64,"
      "\"byteLength\":8},{\"buffer\":0,\"byteOffset\":72,\"byteLength\":16},{\"buffer\":0,\"byteOffset\":88,"
      "\"byteLength\":4},{\"buffer\":0,\"byteOffset\":92,\"byteLength\":24}],"
      "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"},"
      "{\"bufferView\":1,\"componentType\":5121,\"count\":6,\"type\":\"SCALAR\"},"
      "{\"bufferView\":2,\"componentType\":5123,\"normalized\":true,\"count\":4,\"type\":\"VEC2\"},"
      "{\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"sparse\":{\"count\":2,\"indices\":{\"bufferView\":3,"
      "\"componentType\":5123},\"values\":{\"bufferView\":4}}}],"
      "\"materials\":[{\"name\":\"m\\u00e9tal\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[1,0,0,1]}}],"
      "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":2},\"indices\":1,\"material\":0},"
      "{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":1}]},{\"primitives\":[{\"attributes\":{\"POSITION\":3}}]"
      "}],"
      "\"nodes\":[{\"translation\":[1,2,3],\"scale\":[2,2,2],\"children\":[1]},"
      "{\"rotation\":[0,0,0.7071067811865476,0.7071067811865476],\"mesh\":0},"
      "{\"matrix\":[-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1],\"mesh\":1},{\"mesh\":1}],"
      "\"scene\":0,\"scenes\":[{\"nodes\":[0,2]}]");
  const auto m = chibi::io::read_gltf_string(text, "hand.gltf");
  // the line primitive is left out with a warning; node 3 is not in the scene
  REQUIRE(m.warnings.size() == 1);
  CHECK(m.warnings[0].find("meshes[0].primitives[1]") != std::string::npos);
  CHECK(m.warnings[0].find("mode 1") != std::string::npos);
  REQUIRE(m.F.rows() == 3);
  REQUIRE(m.V.rows() == 7);
  // node 1 in the world: T(1,2,3) S(2) Rz(90): (x, y, 0) -> (1 - 2y, 2 + 2x, 3)
  auto corner = [&](Eigen::Index f, int k) { return Eigen::Vector3d(m.V.row(m.F(f, k)).transpose()); };
  const int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
  for (int f = 0; f < 2; ++f)
    for (int k = 0; k < 3; ++k) {
      const auto& q = quad[tri[f][k]];
      CHECK((corner(f, k) - Eigen::Vector3d(1 - 2.0 * q[1], 2 + 2.0 * q[0], 3)).norm() < 1e-12);
    }
  // the sparse triangle (0,0,0) (1,0,0) (0,1,0) mirrored in x and moved to z = 5: the winding turns
  CHECK((corner(2, 0) - Eigen::Vector3d(0, 0, 5)).norm() == 0);
  CHECK((corner(2, 1) - Eigen::Vector3d(0, 1, 5)).norm() == 0);
  CHECK((corner(2, 2) - Eigen::Vector3d(-1, 0, 5)).norm() == 0);
  // UVs: normalized u16, v flipped to OBJ's convention; the sparse triangle has none
  const int uv_of[4][2] = {{0, 0}, {65535, 0}, {65535, 65535}, {0, 32768}};
  for (int f = 0; f < 2; ++f)
    for (int k = 0; k < 3; ++k) {
      const int u = m.surface.corner_uv[static_cast<std::size_t>(3 * f + k)];
      REQUIRE(u >= 0);
      CHECK(m.surface.UV(u, 0) == doctest::Approx(uv_of[tri[f][k]][0] / 65535.0).epsilon(1e-12));
      CHECK(m.surface.UV(u, 1) == doctest::Approx(1 - uv_of[tri[f][k]][1] / 65535.0).epsilon(1e-12));
    }
  for (int k = 0; k < 3; ++k) CHECK(m.surface.corner_uv[static_cast<std::size_t>(6 + k)] == -1);
  REQUIRE(m.surface.materials.size() == 1);
  CHECK(m.surface.materials[0].name == "m\xc3\xa9tal");
  CHECK(m.surface.triangle_material == std::vector<int>{0, 0, -1});
  CHECK(m.triangle_primitive == std::vector<int>{0, 0, 1});
  CHECK(m.primitives[1].node == 2);
  CHECK(!m.skin);
}

TEST_CASE("glTF read: an external .bin beside the file; a string cannot name one") {
  const auto dir = chibi_test::temp_dir("gltf_external");
  std::string bin;
  for (float x : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(bin, x);
  std::ofstream(dir / "tri angle.bin", std::ios::binary) << bin;
  const std::string text =
      "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"byteLength\":36,\"uri\":\"tri%20angle.bin\"}],"
      "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],\"accessors\":[{\"bufferView\":0,\"componentType\":5126,"
      "\"count\":3,\"type\":\"VEC3\"}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}],"
      "\"nodes\":[{\"mesh\":0}]}";
  std::ofstream(dir / "t.gltf") << text;
  const auto m = chibi::io::read_gltf(dir / "t.gltf");
  CHECK(m.V.rows() == 3);
  CHECK(m.F.rows() == 1);
  CHECK(m.V(1, 0) == 1);
  expect_error(text, {"buffers[0]", "names a file"}, chibi::ErrorCode::unsupported);
  std::string http = text;
  http.replace(http.find("tri%20angle.bin"), 15, "https://example.com/t.bin");
  expect_error(http, {"buffers[0]", "not a relative file name"}, chibi::ErrorCode::unsupported);
  std::string missing = text;
  missing.replace(missing.find("tri%20angle.bin"), 15, "none.bin");
  std::ofstream(dir / "m.gltf") << missing;
  CHECK_THROWS_WITH_AS(chibi::io::read_gltf(dir / "m.gltf"), doctest::Contains("none.bin"), chibi::Error);
}

TEST_CASE("glTF read: malformed files are refused, naming the file and the element") {
  const auto s = chibi::samples::human<double>();
  const Eigen::MatrixXd W = Eigen::MatrixXd::Constant(s.mesh.V.rows(), 16, 1.0 / 16);
  const std::string glb =
      chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, s.mesh.V, s.mesh.F, s.skeleton, W);
  expect_error(glb.substr(0, glb.size() / 2), {"the GLB header", "truncated"});
  expect_error(glb.substr(0, 16), {"the GLB header", "at least 20"});
  std::string chunk = glb;  // a BIN chunk longer than the file
  const std::uint32_t jlen = chibi::detail::io::gltf::read_le(&chunk[12], 4);
  chunk[20 + jlen + 3] = '\x7f';
  expect_error(chunk, {"GLB chunk at byte", "passes the end"});
  expect_error("{\"asset\":{\"version\":\"2.0\"},}", {"bad JSON at byte 27"});
  expect_error("", {"bad JSON at byte 0"});
  expect_error("[" + std::string(100000, '['), {"nested deeper than 64"});
  expect_error("{\"asset\":{\"version\":\"1.0\"}}", {"asset.version", "only 2.x"}, chibi::ErrorCode::unsupported);
  expect_error("{\"nodes\":[]}", {"asset", "missing"});
  const std::string ok = one_triangle();
  CHECK(chibi::io::read_gltf_string(ok).F.rows() == 1);
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string t = ok;
    const auto at = t.find(from);
    REQUIRE(at != std::string::npos);
    return t.replace(at, from.size(), to);
  };
  {  // an image that cannot be had (a web address, a missing file) costs its texture only
    const auto m = chibi::io::read_gltf_string(
        edit("\"meshes\":",
             "\"images\":[{\"uri\":\"https://example.com/skin.png\"}],\"textures\":[{\"source\":0}],"
             "\"materials\":[{\"name\":\"skin\",\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"
             "\"meshes\":"),
        "web.gltf");
    REQUIRE(m.warnings.size() == 1);
    CHECK(m.warnings[0].find("images[0]: its texture is left out") != std::string::npos);
    CHECK(m.warnings[0].find("not a relative file name") != std::string::npos);
    REQUIRE(m.surface.materials.size() == 1);
    CHECK(m.surface.materials[0].base_color_texture.image.empty());
    CHECK(m.F.rows() == 1);
  }
  const std::string pos = "\"componentType\":5126,\"count\":3";
  expect_error(edit(pos, "\"componentType\":5126,\"count\":4"), {"accessors[0]", "pass the end of its buffer view"});
  expect_error(edit(pos, "\"componentType\":5126,\"count\":2"),
               {"meshes[0].primitives[0].indices", "index 2", "POSITION has 2 vertices"});
  expect_error(edit(pos, "\"componentType\":5126,\"count\":3,\"byteOffset\":2"), {"accessors[0]", "byteOffset 2"});
  expect_error(edit(pos, "\"componentType\":5127,\"count\":3"), {"accessors[0]", "unknown componentType 5127"});
  expect_error(edit("\"type\":\"VEC3\"", "\"type\":\"VEC2\""), {"accessors[0]", "is VEC2", "needs VEC3"});
  expect_error(edit("\"componentType\":5123,\"count\":3", "\"componentType\":5126,\"count\":3"),
               {"accessors[1]", "componentType 5126 is not allowed"});
  expect_error(edit("\"indices\":1", "\"indices\":7"), {"meshes[0].primitives[0]", "accessors[7]", "2 accessors"});
  expect_error(edit("\"byteOffset\":36,", "\"byteOffset\":40,"), {"bufferViews[1]", "pass the end of its buffer"});
  expect_error(edit("\"byteLength\":44", "\"byteLength\":48"), {"buffers[0]", "byteLength is 48", "44 bytes"});
  expect_error(edit("base64,", "base64,@"), {"buffers[0]", "bad base64"});
  expect_error(edit("\"nodes\":[{\"mesh\":0}]", "\"nodes\":[{\"mesh\":0,\"children\":[1]},{},{\"children\":[1]}]"),
               {"nodes[1]", "child of both nodes[0] and nodes[2]"});
  expect_error(edit("\"nodes\":[{\"mesh\":0}]", "\"nodes\":[{\"mesh\":0,\"children\":[0]}]"), {"nodes[0]", "cycle"});
  expect_error(edit("\"nodes\":[{\"mesh\":0}]", "\"nodes\":[{\"mesh\":0,\"children\":[1]},{\"children\":[0]}]"),
               {"cycle"});
  expect_error(edit("\"nodes\":[{\"mesh\":0}]", "\"nodes\":[{\"mesh\":0,\"translation\":[1,2]}]"),
               {"nodes[0].translation", "3 numbers"});
  expect_error(edit("\"asset\":{", "\"extensionsRequired\":[\"KHR_draco_mesh_compression\"],\"asset\":{"),
               {"extensionsRequired", "KHR_draco_mesh_compression"}, chibi::ErrorCode::unsupported);
  expect_error(
      edit("\"attributes\":{\"POSITION\":0},\"indices\":1", "\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":0"),
      {"the default scene", "no triangles"});
  expect_error(edit("{\"bufferView\":1,", "{\"bufferView\":1,\"sparse\":{\"count\":9,\"indices\":{},\"values\":{}},"),
               {"accessors[1].sparse", "count 9"});
}

TEST_CASE("glTF read: the JSON parser is strict") {
  namespace json = chibi::detail::io::json;
  const auto v =
      json::parse(R"( {"a":[1,-0.5e2,true,false,null],"s":"q\"\\\/\b\f\n\r\t\u00e9\ud83d\ude00"} )", "t", "x.json");
  REQUIRE(v.is_object());
  const auto* a = v.find("a");
  REQUIRE(a);
  REQUIRE(a->items.size() == 5);
  CHECK(a->items[1].number == -50);
  CHECK(a->items[2].boolean);
  CHECK(a->items[4].type == json::Value::Type::null);
  CHECK(v.find("s")->string == "q\"\\/\b\f\n\r\t\xc3\xa9\xf0\x9f\x98\x80");
  CHECK(json::parse("1e-400", "t", "x").number == 0);
  for (const char* bad : {"[1,]",     "{\"a\":1,}", "01",    "1.",          ".5",           "+1",
                          "NaN",      "Infinity",   "1e999", "\"\\ud800\"", "\"\\udc00x\"", "{\"a\":1,\"a\":2}",
                          "\"a\tb\"", "\"\\x\"",    "[1 2]", "{1:2}",       "tru",          "\"abc",
                          "[1] [2]",  "// c\n1",    "'a'"}) {
    CAPTURE(bad);
    CHECK_THROWS_AS(json::parse(bad, "t", "x"), chibi::Error);
  }
  CHECK_THROWS_WITH(json::parse(std::string(65, '[') + std::string(65, ']'), "t", "x"),
                    doctest::Contains("nested deeper than 64"));
  CHECK_NOTHROW(json::parse(std::string(64, '[') + std::string(64, ']'), "t", "x"));
}
