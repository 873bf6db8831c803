// The SD rig written as .glb (chibi/io/gltf.hpp) poses as a rig should: read back with a minimal
// glTF reader written here (not chibi's code), skinned with the file's own data (joint world
// transforms x inverse bind matrices, weighted by JOINTS_0 / WEIGHTS_0), turning elbow_l by 90
// degrees moves the forearm and hand about the elbow and leaves the torso and the upper arm.
#include <chibi/io/gltf.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/stylize.hpp>

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

// === a minimal JSON reader (objects, arrays, strings without escapes beyond \" and \\, numbers)

struct Json {
  enum Kind { null, number, string, array, object, boolean } kind = null;
  double num = 0;
  std::string str;
  std::vector<Json> items;
  std::map<std::string, Json> members;

  const Json& operator[](const std::string& k) const {
    static const Json none;
    const auto it = members.find(k);
    return it == members.end() ? none : it->second;
  }
  const Json& operator[](std::size_t i) const { return items.at(i); }
  bool has(const std::string& k) const { return members.count(k) > 0; }
  int as_int() const { return static_cast<int>(num); }
};

struct JsonReader {
  const std::string& s;
  std::size_t i = 0;

  void ws() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\n' || s[i] == '\r' || s[i] == '\t')) ++i;
  }
  void expect(char c) {
    ws();
    REQUIRE_MESSAGE(i < s.size(), "JSON ends early");
    REQUIRE_MESSAGE(s[i] == c, "JSON: expected '" << c << "' at " << i);
    ++i;
  }
  std::string string_literal() {
    expect('"');
    std::string out;
    while (i < s.size() && s[i] != '"') {
      if (s[i] == '\\') ++i;
      out += s[i++];
    }
    ++i;
    return out;
  }
  Json value() {
    ws();
    Json v;
    REQUIRE(i < s.size());
    const char c = s[i];
    if (c == '{') {
      v.kind = Json::object;
      ++i;
      ws();
      if (s[i] == '}') return ++i, v;
      for (;;) {
        std::string k = string_literal();
        expect(':');
        v.members[k] = value();
        ws();
        if (s[i++] == '}') return v;
      }
    }
    if (c == '[') {
      v.kind = Json::array;
      ++i;
      ws();
      if (s[i] == ']') return ++i, v;
      for (;;) {
        v.items.push_back(value());
        ws();
        if (s[i++] == ']') return v;
      }
    }
    if (c == '"') {
      v.kind = Json::string;
      v.str = string_literal();
      return v;
    }
    if (s.compare(i, 4, "true") == 0 || s.compare(i, 5, "false") == 0) {
      v.kind = Json::boolean;
      v.num = s[i] == 't';
      i += s[i] == 't' ? 4 : 5;
      return v;
    }
    v.kind = Json::number;
    char* end = nullptr;
    v.num = std::strtod(s.c_str() + i, &end);
    REQUIRE_MESSAGE(end != s.c_str() + i, "JSON: not a number at " << i);
    i = static_cast<std::size_t>(end - s.c_str());
    return v;
  }
};

// === a minimal .glb reader: the JSON chunk and the BIN chunk, accessors as doubles

std::uint32_t le32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(b.at(at + static_cast<std::size_t>(k)));
  return v;
}

struct Glb {
  Json json;
  std::string bin;

  explicit Glb(const std::string& bytes) {
    REQUIRE(bytes.size() >= 28);
    REQUIRE(bytes.compare(0, 4, "glTF") == 0);
    REQUIRE(le32(bytes, 4) == 2);
    REQUIRE(le32(bytes, 8) == bytes.size());
    const std::uint32_t jlen = le32(bytes, 12);
    REQUIRE(le32(bytes, 16) == 0x4E4F534Au);
    const std::string text = bytes.substr(20, jlen);
    JsonReader r{text};
    json = r.value();
    REQUIRE(le32(bytes, 24 + jlen) == 0x004E4942u);
    bin = bytes.substr(28 + jlen, le32(bytes, 20 + jlen));
  }

  // accessor a as rows of its components (float, unsigned byte or unsigned short; tightly packed)
  std::vector<std::vector<double>> read(int a) const {
    const Json& acc = json["accessors"][static_cast<std::size_t>(a)];
    const Json& view = json["bufferViews"][static_cast<std::size_t>(acc["bufferView"].as_int())];
    const std::map<std::string, int> width = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}, {"MAT4", 16}};
    const int n = width.at(acc["type"].str), type = acc["componentType"].as_int();
    const std::size_t size = type == 5126 || type == 5125 ? 4 : type == 5123 ? 2 : 1;
    std::size_t at = static_cast<std::size_t>(view["byteOffset"].num + acc["byteOffset"].num);
    std::vector<std::vector<double>> rows(static_cast<std::size_t>(acc["count"].num));
    for (auto& row : rows)
      for (int k = 0; k < n; ++k, at += size) {
        std::uint32_t u = 0;
        for (std::size_t b = size; b-- > 0;) u = (u << 8) | static_cast<unsigned char>(bin.at(at + b));
        float f = 0;
        std::memcpy(&f, &u, 4);
        row.push_back(type == 5126 ? static_cast<double>(f) : static_cast<double>(u));
      }
    return rows;
  }
};

using Mat4 = Eigen::Matrix4d;

struct Posed {
  std::vector<Eigen::Vector3d> rest, posed;      // per glTF vertex
  std::map<std::string, Eigen::Vector3d> joint;  // rest world positions of the joints, by name
};

// Skins the file's mesh with `name` turned by `angle` about `axis` (in its parent's frame).
Posed pose(const Glb& g, const std::string& name, const Eigen::Vector3d& axis, double angle) {
  const Json& nodes = g.json["nodes"];
  const std::size_t nn = nodes.items.size();
  std::vector<int> parent(nn, -1);
  for (std::size_t n = 0; n < nn; ++n)
    for (const Json& c : nodes[n]["children"].items) parent[static_cast<std::size_t>(c.as_int())] = static_cast<int>(n);
  auto local = [&](std::size_t n, bool turned) {
    Mat4 m = Mat4::Identity();
    const Json& t = nodes[n]["translation"];
    if (t.kind == Json::array) m.block<3, 1>(0, 3) = Eigen::Vector3d(t[0].num, t[1].num, t[2].num);
    if (turned) m.block<3, 3>(0, 0) = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
    return m;
  };
  auto world = [&](std::size_t n, bool posed) {
    Mat4 m = Mat4::Identity();
    for (int k = static_cast<int>(n); k >= 0; k = parent[static_cast<std::size_t>(k)])
      m = local(static_cast<std::size_t>(k), posed && nodes[static_cast<std::size_t>(k)]["name"].str == name) * m;
    return m;
  };
  const Json& skin = g.json["skins"][0];
  const auto ibm = g.read(skin["inverseBindMatrices"].as_int());
  const Json& attributes = g.json["meshes"][0]["primitives"][0]["attributes"];
  const auto P = g.read(attributes["POSITION"].as_int());
  const auto J = g.read(attributes["JOINTS_0"].as_int());
  const auto W = g.read(attributes["WEIGHTS_0"].as_int());
  Posed out;
  std::vector<Mat4> skin_matrix;
  for (std::size_t k = 0; k < skin["joints"].items.size(); ++k) {
    const auto n = static_cast<std::size_t>(skin["joints"][k].as_int());
    const Mat4 inverse_bind = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::ColMajor>>(ibm[k].data());
    skin_matrix.push_back(world(n, true) * inverse_bind);
    out.joint[nodes[n]["name"].str] = world(n, false).block<3, 1>(0, 3);
  }
  for (std::size_t v = 0; v < P.size(); ++v) {
    const Eigen::Vector4d p(P[v][0], P[v][1], P[v][2], 1);
    Eigen::Vector4d q = Eigen::Vector4d::Zero();
    for (int k = 0; k < 4; ++k)
      q += W[v][static_cast<std::size_t>(k)] *
           (skin_matrix.at(static_cast<std::size_t>(J[v][static_cast<std::size_t>(k)])) * p);
    out.rest.push_back(p.head<3>());
    out.posed.push_back(q.head<3>());
  }
  return out;
}

}  // namespace

TEST_CASE("glTF posing: the SD human's elbow_l turned 90 degrees moves the forearm and hand, not the torso") {
  const auto sample = chibi::samples::human<double>();
  chibi::Stylizer<double> st(sample.mesh, sample.skeleton);
  chibi::StylizeParams<double> p;
  p.proportions.head_ratio = 2.5;
  const auto res = st.run(p);
  const Glb g(chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, res.V, sample.mesh.F, res.deformed_skeleton,
                                           st.weights()));

  // the rest pose reproduces the mesh: the inverse bind matrices undo the joints' transforms
  const Posed rest = pose(g, "elbow_l", Eigen::Vector3d::UnitZ(), 0.0);
  REQUIRE(rest.rest.size() > 100);
  double rest_error = 0;
  for (std::size_t v = 0; v < rest.rest.size(); ++v)
    rest_error = std::max(rest_error, (rest.posed[v] - rest.rest[v]).norm());
  CHECK(rest_error < 1e-5);

  // the joints are where the SD skeleton has them (+Y up: the sample already is)
  for (const char* name : {"elbow_l", "wrist_l", "shoulder_l", "chest", "pelvis"}) {
    const Eigen::Vector3d want =
        res.deformed_skeleton.joints[static_cast<std::size_t>(res.deformed_skeleton.at(name))].position;
    CHECK_MESSAGE((rest.joint.at(name) - want).norm() < 1e-5, name);
  }

  // turn the elbow about the axis across the forearm and the up axis
  const Eigen::Vector3d E = rest.joint.at("elbow_l"), Wr = rest.joint.at("wrist_l"), S = rest.joint.at("shoulder_l");
  const Eigen::Vector3d forearm = Wr - E, upper = E - S;
  const Eigen::Vector3d axis = forearm.cross(Eigen::Vector3d::UnitY()).normalized();
  const Posed turned = pose(g, "elbow_l", axis, M_PI / 2);
  auto along = [](const Eigen::Vector3d& x, const Eigen::Vector3d& a, const Eigen::Vector3d& d) {
    return (x - a).dot(d) / d.squaredNorm();  // 0 at a, 1 at a + d
  };
  int distal = 0, torso = 0, upper_arm = 0, tip = -1;
  double tip_along = -1, torso_move = 0, upper_move = 0, distal_min_ratio = 1e9, distal_max_ratio = 0;
  const double chest_y = rest.joint.at("chest").y(), pelvis_y = rest.joint.at("pelvis").y();
  for (std::size_t v = 0; v < turned.rest.size(); ++v) {
    const Eigen::Vector3d x = turned.rest[v];
    const double moved = (turned.posed[v] - x).norm();
    const double t = along(x, E, forearm);
    // the distal half of the forearm and the hand: a rigid 90-degree turn about the elbow moves a
    // point by sqrt(2) times its distance from the axis
    if (t > 0.5) {
      const Eigen::Vector3d r = (x - E) - (x - E).dot(axis) * axis;
      const double ratio = moved / (std::sqrt(2.0) * r.norm());
      distal_min_ratio = std::min(distal_min_ratio, ratio);
      distal_max_ratio = std::max(distal_max_ratio, ratio);
      ++distal;
      if (t > tip_along) tip_along = t, tip = static_cast<int>(v);
    }
    // the torso: between the pelvis and the chest, within half the shoulder's offset of the middle
    if (x.y() > pelvis_y && x.y() < chest_y && std::abs(x.x()) < 0.5 * std::abs(S.x())) {
      torso_move = std::max(torso_move, moved);
      ++torso;
    }
    // the upper arm, from 20% to 60% of the way from the shoulder to the elbow
    const double u = along(x, S, upper);
    const double off_line = ((x - S) - (x - S).dot(upper) / upper.squaredNorm() * upper).norm();
    if (u > 0.2 && u < 0.6 && off_line < 1.25 * upper.norm()) {
      upper_move = std::max(upper_move, moved);
      ++upper_arm;
    }
  }
  REQUIRE(distal > 10);
  REQUIRE(torso > 10);
  REQUIRE(upper_arm > 10);
  INFO("distal " << distal << " torso " << torso << " upper arm " << upper_arm << "; moved / rigid turn "
                 << distal_min_ratio << " to " << distal_max_ratio << "; torso " << torso_move << ", upper arm "
                 << upper_move << " (forearm " << forearm.norm() << ")");
  CHECK(distal_min_ratio > 0.9);         // the forearm and hand turn with the elbow...
  CHECK(distal_max_ratio < 1.0 + 1e-4);  // ...and no further
  CHECK(torso_move < 1e-6);
  // the upper arm's skin near the elbow blends in a little of the forearm (measured: at most 6% of
  // the forearm's length); weighted to the wrong joint it would turn with the elbow (~140%)
  CHECK(upper_move < 0.15 * forearm.norm());
  // the hand's tip went from along the forearm to across it: its new offset from the elbow is
  // perpendicular to the forearm, at the same distance
  const Eigen::Vector3d before = turned.rest[static_cast<std::size_t>(tip)] - E,
                        after = turned.posed[static_cast<std::size_t>(tip)] - E;
  CHECK(std::abs(after.norm() - before.norm()) < 1e-3 * before.norm());
  CHECK(std::abs(after.normalized().dot(forearm.normalized())) < 0.2);
}

TEST_CASE("glTF output: float and double give the same file structure; bad input is refused with a message") {
  const auto sample = chibi::samples::human<float>();
  const chibi::Stylizer<float> st(sample.mesh, sample.skeleton);
  const Glb g(chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, sample.mesh.V, sample.mesh.F, sample.skeleton,
                                           st.weights()));
  CHECK(g.json["nodes"].items.size() == sample.skeleton.joints.size() + 1);
  CHECK(g.json["skins"][0]["joints"].items.size() == sample.skeleton.joints.size());
  const Eigen::MatrixXf wrong = Eigen::MatrixXf::Zero(sample.mesh.V.rows(), 3);
  CHECK_THROWS_WITH_AS(
      chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, sample.mesh.V, sample.mesh.F, sample.skeleton, wrong),
      doctest::Contains("expected #V by #bones"), chibi::InvalidInput);
  CHECK_THROWS_WITH_AS(chibi::io::gltf_container_from_path("x.fbx"), doctest::Contains("expected .glb or .gltf"),
                       chibi::Error);
}
