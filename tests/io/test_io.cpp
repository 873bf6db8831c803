// Mesh file round trips: OBJ, OFF, PLY (ascii / binary LE / BE), STL (ascii / binary), the real
// characters, cross-format geometry, position-only rewrites, atomic writes.
#include "support/fixtures.hpp"

#include <chibi/io/io.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using chibi::io::MeshFile;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::ostringstream ss;
  ss << is.rdbuf();
  return ss.str();
}
std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream is(s);
  std::string l;
  while (std::getline(is, l)) out.push_back(l);
  return out;
}
std::string keyword(const std::string& line) {
  std::istringstream is(line);
  std::string k;
  is >> k;
  return k;
}
bool same_bits(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return A.rows() == B.rows() && A.cols() == B.cols() &&
         (A.size() == 0 || std::memcmp(A.data(), B.data(), sizeof(double) * static_cast<std::size_t>(A.size())) == 0);
}

/// Everything parsed, compared exactly (positions bit for bit).
void check_same_content(const MeshFile& a, const MeshFile& b) {
  CHECK(same_bits(a.V, b.V));
  CHECK(a.F == b.F);
  CHECK(a.polygon_of_triangle == b.polygon_of_triangle);
  CHECK(a.polygon_start == b.polygon_start);
  CHECK(a.corner_vertex == b.corner_vertex);
  CHECK(same_bits(a.UV, b.UV));
  CHECK(a.corner_uv == b.corner_uv);
  CHECK(same_bits(a.N, b.N));
  CHECK(a.corner_normal == b.corner_normal);
}

/// Independent OBJ scan (istringstream, not chibi's parser): positions and face corners (v, vt, vn,
/// 1-based as written, positive indices only) of a simple OBJ file.
struct SimpleObj {
  std::vector<std::array<double, 3>> v;
  std::size_t vt = 0, vn = 0;
  std::vector<std::vector<std::array<int, 3>>> faces;
};
SimpleObj simple_obj(const std::string& text) {
  SimpleObj o;
  for (const auto& line : split_lines(text)) {
    std::istringstream is(line);
    std::string k;
    is >> k;
    if (k == "v") {
      std::array<double, 3> p{};
      is >> p[0] >> p[1] >> p[2];
      o.v.push_back(p);
    } else if (k == "vt") {
      ++o.vt;
    } else if (k == "vn") {
      ++o.vn;
    } else if (k == "f") {
      std::vector<std::array<int, 3>> f;
      std::string c;
      while (is >> c) {
        std::array<int, 3> idx{0, 0, 0};
        std::size_t s1 = c.find('/');
        idx[0] = std::stoi(c.substr(0, s1));
        if (s1 != std::string::npos) {
          std::size_t s2 = c.find('/', s1 + 1);
          const std::string t = c.substr(s1 + 1, s2 == std::string::npos ? std::string::npos : s2 - s1 - 1);
          if (!t.empty()) idx[1] = std::stoi(t);
          if (s2 != std::string::npos) idx[2] = std::stoi(c.substr(s2 + 1));
        }
        f.push_back(idx);
      }
      o.faces.push_back(f);
    }
  }
  return o;
}

// An OBJ with everything chibi does not interpret, quads, a pentagon, negative indices, UVs, normals.
const char* kRichObj =
    "# a test file\n"
    "mtllib things.mtl\n"
    "o box\n"
    "v 0 0 0\n"
    "v 1 0 0\n"
    "v 1 1 0\n"
    "v 0 1 0\n"
    "v 0.5 1.5 0 1.0\n"  // with w
    "v   2.0   0.0   0.0  # indented, comment\n"
    "vt 0 0\n"
    "vt 1 0\n"
    "vt 1 1\n"
    "vt 0 1\n"
    "vt 0.5\n"
    "vn 0 0 1\n"
    "g front\n"
    "usemtl red\n"
    "s 1\n"
    "f 1/1/1 2/2/1 3/3/1 4/4/1\n"  // quad
    "f 4/4/1 3/3/1 5/5/1\n"
    "# between faces\n"
    "g back\n"
    "usemtl blue\n"
    "s off\n"
    "f -6//-1 -5//-1 -4//-1 -2//-1 -3//-1\n"  // pentagon 1 2 3 5 4 (a house), negative indices
    "l 1 2\n"
    "f 2 6 3\n"
    "usemtl red\n"
    "f 1/1 2/2 6/5\n"
    "\n"
    "unknown_statement 1 2 3\n";

}  // namespace

TEST_CASE("format_from_path is case-insensitive and rejects unknown extensions") {
  using chibi::io::Format;
  CHECK(chibi::io::format_from_path("a/b.obj") == Format::obj);
  CHECK(chibi::io::format_from_path("B.OBJ") == Format::obj);
  CHECK(chibi::io::format_from_path("x.Off") == Format::off);
  CHECK(chibi::io::format_from_path("x.PLY") == Format::ply);
  CHECK(chibi::io::format_from_path("x.stl") == Format::stl);
  for (const char* p : {"x.fbx", "x", "x.obj.bak"}) {
    try {
      (void)chibi::io::format_from_path(p);
      FAIL("no throw for " << p);
    } catch (const chibi::Error& e) {
      CHECK(e.code() == chibi::ErrorCode::unsupported);
      CHECK(std::string(e.what()).find(p) != std::string::npos);
    }
  }
}

TEST_CASE("OBJ with groups, materials, comments and polygons round-trips in order") {
  const MeshFile m = chibi::io::read_obj_string(kRichObj, "rich.obj");
  CHECK(m.format == chibi::io::Format::obj);
  REQUIRE(m.V.rows() == 6);
  CHECK(m.V(4, 1) == 1.5);
  CHECK(m.V(5, 0) == 2.0);
  REQUIRE(m.polygon_count() == 5);
  const std::vector<int> sizes = {4, 3, 5, 3, 3};
  for (std::size_t p = 0; p < 5; ++p) CHECK(m.polygon_size(p) == sizes[p]);
  // triangles: n - 2 per polygon, each with the vertices of its polygon
  CHECK(m.F.rows() == 2 + 1 + 3 + 1 + 1);
  REQUIRE(m.polygon_of_triangle.size() == static_cast<std::size_t>(m.F.rows()));
  for (Eigen::Index t = 0; t < m.F.rows(); ++t) {
    const int p = m.polygon_of_triangle[static_cast<std::size_t>(t)];
    std::set<int> poly(m.corner_vertex.begin() + m.polygon_start[p], m.corner_vertex.begin() + m.polygon_start[p + 1]);
    for (int k = 0; k < 3; ++k) CHECK(poly.count(m.F(t, k)) == 1);
  }
  // the pentagon: negative indices resolved against the 6 vertices before it
  const std::vector<int> pent(m.corner_vertex.begin() + m.polygon_start[2],
                              m.corner_vertex.begin() + m.polygon_start[3]);
  CHECK(pent == std::vector<int>{0, 1, 2, 4, 3});
  // corners without vt / vn are -1
  REQUIRE(m.corner_uv.size() == m.corner_vertex.size());
  REQUIRE(m.corner_normal.size() == m.corner_vertex.size());
  CHECK(m.corner_uv[0] == 0);
  CHECK(m.corner_normal[0] == 0);
  CHECK(m.corner_uv[static_cast<std::size_t>(m.polygon_start[2])] == -1);
  CHECK(m.corner_normal[static_cast<std::size_t>(m.polygon_start[2])] == 0);
  CHECK(m.corner_uv[static_cast<std::size_t>(m.polygon_start[4]) + 2] == 4);
  CHECK(m.corner_normal[static_cast<std::size_t>(m.polygon_start[4])] == -1);
  REQUIRE(m.UV.rows() == 5);
  CHECK(m.UV(4, 0) == 0.5);
  CHECK(m.UV(4, 1) == 0.0);
  CHECK(m.N.rows() == 1);
  // informative: materials, groups, objects per polygon
  CHECK(m.obj.material_libraries == std::vector<std::string>{"things.mtl"});
  CHECK(m.obj.materials == std::vector<std::string>{"red", "blue"});
  CHECK(m.obj.polygon_material == std::vector<int>{0, 0, 1, 1, 0});
  CHECK(m.obj.groups == std::vector<std::string>{"front", "back"});
  CHECK(m.obj.polygon_group == std::vector<int>{0, 0, 1, 1, 1});
  CHECK(m.obj.objects == std::vector<std::string>{"box"});
  CHECK(m.obj.polygon_object == std::vector<int>{0, 0, 0, 0, 0});

  // unchanged: byte-identical, through a file too
  CHECK(chibi::io::write_obj_string(m) == kRichObj);
  const auto dir = chibi_test::temp_dir("io_rich");
  chibi::io::write_mesh(dir / "rich.obj", m);
  CHECK(slurp(dir / "rich.obj") == kRichObj);
  const MeshFile r = chibi::io::read_mesh(dir / "rich.obj");
  check_same_content(m, r);
  CHECK(r.obj.materials == m.obj.materials);
  CHECK(r.obj.polygon_material == m.obj.polygon_material);
  CHECK(r.obj.groups == m.obj.groups);
  CHECK(r.obj.polygon_group == m.obj.polygon_group);

  // a changed face is regenerated in place; every other line keeps its text and order
  MeshFile c = m;
  c.corner_vertex[static_cast<std::size_t>(c.polygon_start[3]) + 1] = 4;  // f 2 6 3 -> f 2 5 3
  const auto before = split_lines(kRichObj), after = split_lines(chibi::io::write_obj_string(c));
  REQUIRE(before.size() == after.size());
  int changed = 0;
  for (std::size_t i = 0; i < before.size(); ++i)
    if (before[i] != after[i]) {
      ++changed;
      CHECK(before[i] == "f 2 6 3");
      CHECK(after[i] == "f 2 5 3");
    }
  CHECK(changed == 1);
}

TEST_CASE("OBJ: non-geometry lines are kept in order when positions change") {
  const MeshFile m = chibi::io::read_obj_string(kRichObj, "rich.obj");
  chibi::Positions<double> P = m.V;
  P.array() += 0.25;
  const std::string out = chibi::io::write_obj_string(chibi::io::with_positions(m, P));
  const auto a = split_lines(kRichObj), b = split_lines(out);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string k = keyword(a[i]);
    CHECK(keyword(b[i]) == k);
    if (k != "v" && k != "vn") CHECK(a[i] == b[i]);
    if (k == "v") CHECK(a[i] != b[i]);
  }
  // the rest of a changed v line (w, comment) is kept
  CHECK(b[7] == "v 0.75 1.75 0.25 1.0");
  CHECK(b[8] == "v 2.25 0.25 0.25  # indented, comment");
  const MeshFile r = chibi::io::read_obj_string(out, "out.obj");
  CHECK(same_bits(r.V, P));
  CHECK(r.polygon_start == m.polygon_start);
  CHECK(r.corner_vertex == m.corner_vertex);
  CHECK(r.corner_uv == m.corner_uv);
  CHECK(same_bits(r.UV, m.UV));
}

TEST_CASE("OBJ: changing positions changes only the moved v lines and the vn lines around them") {
  // a flat 3 x 3 grid of vertices (z = 0) with per-vertex normals whose vn indices follow v
  std::string text = "# grid\n";
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) text += "v " + std::to_string(i) + " " + std::to_string(j) + " 0\n";
  for (int k = 0; k < 9; ++k) text += "vn 0 0 1\n";
  auto id = [](int i, int j) { return j * 3 + i + 1; };
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      text += "f";
      for (int c : {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)})
        text += " " + std::to_string(c) + "//" + std::to_string(c);
      text += "\n";
    }
  const MeshFile m = chibi::io::read_obj_string(text, "grid.obj");
  REQUIRE(m.V.rows() == 9);
  REQUIRE(m.polygon_count() == 4);
  // lift the centre vertex (index 4) and a corner (index 0)
  chibi::Positions<double> P = m.V;
  P(4, 2) = 1.0;
  P(0, 2) = 0.1;
  const auto dir = chibi_test::temp_dir("io_move");
  chibi::io::write_mesh(dir / "grid.obj", m, P);
  const std::string out = slurp(dir / "grid.obj");
  const auto a = split_lines(text), b = split_lines(out);
  REQUIRE(a.size() == b.size());
  std::set<std::size_t> changed;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) changed.insert(i);
  // lines: 0 comment, 1-9 v, 10-18 vn, 19-22 f. Every vertex is in a quad that touches vertex 4,
  // so every vn is recomputed; only the two moved v lines change; comments and faces never do.
  for (std::size_t i : changed) CHECK(((i >= 10 && i <= 18) || i == 1 || i == 5));
  CHECK(changed.count(1) == 1);
  CHECK(changed.count(5) == 1);
  for (std::size_t i = 19; i < a.size(); ++i) CHECK(a[i] == b[i]);
  const MeshFile r = chibi::io::read_obj_string(out, "grid.obj");
  CHECK(same_bits(r.V, P));
  // recomputed normals: area-weighted = normalized sum of the quads' vector areas, computed here
  // independently with the quad diagonals (vector area of a quad = (d1 x d2) / 2)
  auto quad_area = [&](int i, int j) -> Eigen::Vector3d {
    const Eigen::Vector3d p0 = P.row(id(i, j) - 1), p1 = P.row(id(i + 1, j) - 1), p2 = P.row(id(i + 1, j + 1) - 1),
                          p3 = P.row(id(i, j + 1) - 1);
    const Eigen::Vector3d d1 = p2 - p0, d2 = p3 - p1;
    return Eigen::Vector3d(d1.y() * d2.z() - d1.z() * d2.y(), d1.z() * d2.x() - d1.x() * d2.z(),
                           d1.x() * d2.y() - d1.y() * d2.x()) *
           0.5;
  };
  for (int v = 0; v < 9; ++v) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    const int vi = v % 3, vj = v / 3;
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
        if (vi >= i && vi <= i + 1 && vj >= j && vj <= j + 1) s += quad_area(i, j);
    const Eigen::Vector3d expect = s.normalized();
    for (int k = 0; k < 3; ++k) CHECK(r.N(v, k) == doctest::Approx(expect[k]).epsilon(1e-12));
  }
  CHECK(r.N(8, 2) < 1.0);  // the far corner's quad touches the lifted centre: it tilts
}

TEST_CASE("OBJ: a vn shared by a face's corners gets the face normal; untouched normals keep their text") {
  const std::string text =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 0\nv 6 5 0\nv 5 6 0\n"
      "vn 0 0 1\nvn 0.0 0.0 1.0\n"
      "f 1//1 2//1 3//1\nf 4//2 5//2 6//2\n";
  const MeshFile m = chibi::io::read_obj_string(text, "two.obj");
  chibi::Positions<double> P = m.V;
  P(2, 2) = 1.0;  // tilt the first triangle: its normal becomes (0, -1, 1)/sqrt(2)
  const MeshFile w = chibi::io::with_positions(m, P);
  CHECK(w.N(0, 0) == doctest::Approx(0.0));
  CHECK(w.N(0, 1) == doctest::Approx(-std::sqrt(0.5)));
  CHECK(w.N(0, 2) == doctest::Approx(std::sqrt(0.5)));
  const auto b = split_lines(chibi::io::write_obj_string(w));
  CHECK(b[7] == "vn 0.0 0.0 1.0");  // the second triangle did not move: its vn line is untouched
  CHECK(b[6] != "vn 0 0 1");
  CHECK(b[3] == "v 5 5 0");
}

TEST_CASE_TEMPLATE("write_mesh with new positions takes float and double", T, float, double) {
  const MeshFile m = chibi::io::read_obj_string(kRichObj, "rich.obj");
  chibi::Positions<T> P = m.V.cast<T>();
  P(1, 2) = T(0.5);
  const auto dir = chibi_test::temp_dir("io_tmpl");
  chibi::io::write_mesh(dir / "out.obj", m, P);
  const MeshFile r = chibi::io::read_mesh(dir / "out.obj");
  CHECK(same_bits(r.V, P.template cast<double>()));
  const auto a = split_lines(kRichObj), b = split_lines(slurp(dir / "out.obj"));
  REQUIRE(a.size() == b.size());
  int changed = 0;
  for (std::size_t i = 0; i < a.size(); ++i) changed += a[i] != b[i];
  CHECK(changed == 2);  // v 1 0 0 -> v 1 0 0.5, and the vn of the faces around vertex 1
  // the same through the traits: a MeshFile is a chibi mesh
  const auto md = chibi::to_mesh_data<T>(r);
  CHECK(md.V.rows() == 6);
  CHECK(md.F == r.F);
  const auto d = chibi::io::mesh_data<T>(r);
  CHECK(d.V == md.V);
}

TEST_CASE("the real characters round-trip losslessly (same bytes, same parsed content)") {
  const std::vector<std::string> names = {"armadillo.obj",        "camel_b.obj",  "cheburashka.obj", "cow.obj",
                                          "decimated-knight.off", "elephant.obj", "homer.obj",       "spot.obj"};
  // vertex and face counts from SOURCES.md
  const std::map<std::string, std::pair<int, int>> counts = {
      {"armadillo.obj", {43243, 86482}},     {"camel_b.obj", {2032, 3576}},
      {"cheburashka.obj", {6669, 13334}},    {"cow.obj", {2903, 5804}},
      {"decimated-knight.off", {502, 1000}}, {"elephant.obj", {6034, 12064}},
      {"homer.obj", {6002, 12000}},          {"spot.obj", {2930, 5856}}};
  const auto dir = chibi_test::temp_dir("io_real");
  for (const auto& name : names) {
    CAPTURE(name);
    CHIBI_REQUIRE_MESH(path, name);
    const MeshFile m = chibi::io::read_mesh(path);
    CHECK(m.V.rows() == counts.at(name).first);
    CHECK(m.F.rows() == counts.at(name).second);
    CHECK(m.V.allFinite());
    CHECK(m.F.minCoeff() >= 0);
    CHECK(m.F.maxCoeff() < m.V.rows());
    const fs::path out = dir / path.filename();
    chibi::io::write_mesh(out, m);
    CHECK(slurp(out) == slurp(path));
    const MeshFile r = chibi::io::read_mesh(out);
    check_same_content(m, r);
    if (path.extension() == ".obj") {
      // independently parsed positions and corners
      const SimpleObj s = simple_obj(slurp(path));
      REQUIRE(s.v.size() == static_cast<std::size_t>(m.V.rows()));
      for (std::size_t i = 0; i < s.v.size(); i += 97)
        for (int k = 0; k < 3; ++k) CHECK(m.V(static_cast<Eigen::Index>(i), k) == s.v[i][static_cast<std::size_t>(k)]);
      REQUIRE(s.faces.size() == m.polygon_count());
      CHECK(s.vt == static_cast<std::size_t>(m.UV.rows()));
      for (std::size_t f = 0; f < s.faces.size(); ++f) {
        REQUIRE(static_cast<int>(s.faces[f].size()) == m.polygon_size(f));
        for (std::size_t k = 0; k < s.faces[f].size(); ++k) {
          const auto c = static_cast<std::size_t>(m.polygon_start[f]) + k;
          CHECK(m.corner_vertex[c] == s.faces[f][k][0] - 1);
          if (s.vt) CHECK(m.corner_uv[c] == s.faces[f][k][1] - 1);
        }
      }
    }
  }
}

TEST_CASE("spot.obj has UV seams and camel_b.obj has UVs; both survive a position change") {
  for (const char* name : {"spot.obj", "camel_b.obj"}) {
    CAPTURE(name);
    CHIBI_REQUIRE_MESH(path, name);
    const MeshFile m = chibi::io::read_mesh(path);
    REQUIRE(m.UV.rows() > 0);
    REQUIRE(m.corner_uv.size() == m.corner_vertex.size());
    std::size_t differ = 0;
    std::map<int, std::set<int>> uvs_of_vertex;
    for (std::size_t c = 0; c < m.corner_vertex.size(); ++c) {
      differ += m.corner_uv[c] != m.corner_vertex[c];
      uvs_of_vertex[m.corner_vertex[c]].insert(m.corner_uv[c]);
    }
    std::size_t seam_vertices = 0;
    for (const auto& kv : uvs_of_vertex) seam_vertices += kv.second.size() > 1;
    if (std::string(name) == "spot.obj") {
      CHECK(differ > 0);
      CHECK(seam_vertices > 0);  // a vertex with several UVs: a seam
      CHECK(m.UV.rows() == 3225);
    }
    // scale everything: every v line changes, every vt and f line keeps its bytes
    const chibi::Positions<double> P = m.V * 2.0;
    const auto dir = chibi_test::temp_dir("io_uv");
    chibi::io::write_mesh(dir / "out.obj", m, P);
    const auto a = split_lines(slurp(path)), b = split_lines(slurp(dir / "out.obj"));
    REQUIRE(a.size() == b.size());
    std::size_t v_changed = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string k = keyword(a[i]);
      if (k == "v")
        v_changed += a[i] != b[i];
      else
        CHECK(a[i] == b[i]);
    }
    const MeshFile r = chibi::io::read_mesh(dir / "out.obj");
    CHECK(same_bits(r.V, P));
    CHECK(r.corner_uv == m.corner_uv);
    CHECK(same_bits(r.UV, m.UV));
    CHECK(r.corner_vertex == m.corner_vertex);
    std::size_t nonzero = 0;  // vertices at the origin do not move when scaled
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) nonzero += !m.V.row(i).isZero(0);
    CHECK(v_changed == nonzero);
  }
}

TEST_CASE("OFF: comments, polygons, NOFF normals, COFF colours round-trip") {
  const std::string text =
      "# header comment\n"
      "NOFF\n"
      "5 2 0\n"
      "0 0 0  0 0 1\n"
      "1 0 0  0 0 1\n"
      "# in the middle\n"
      "1 1 0  0 0 1\n"
      "0 1 0  0 0 1\n"
      "0.5 1.5 0  0 0 1\n"
      "4 0 1 2 3\n"
      "3 3 2 4  255 0 0\n";
  const MeshFile m = chibi::io::read_off_string(text, "t.off");
  CHECK(m.format == chibi::io::Format::off);
  CHECK(m.off.keyword == "NOFF");
  CHECK(m.off.has_normals);
  REQUIRE(m.V.rows() == 5);
  REQUIRE(m.N.rows() == 5);
  CHECK(m.normals_per_vertex());
  CHECK(m.polygon_count() == 2);
  CHECK(m.F.rows() == 3);
  CHECK(m.polygon_of_triangle == std::vector<int>{0, 0, 1});
  CHECK(chibi::io::write_off_string(m) == text);
  // moving vertex 4 rewrites its line (and recomputes the normals of its triangle's vertices)
  chibi::Positions<double> P = m.V;
  P(4, 2) = 0.5;
  const auto a = split_lines(text), b = split_lines(chibi::io::write_off_string(chibi::io::with_positions(m, P)));
  REQUIRE(a.size() == b.size());
  for (std::size_t i : {0, 1, 2, 3, 4, 5, 9, 10}) CHECK(a[i] == b[i]);
  CHECK(a[8] != b[8]);
  const MeshFile r = chibi::io::read_off_string(chibi::io::write_off_string(chibi::io::with_positions(m, P)), "r.off");
  CHECK(same_bits(r.V, P));
  CHECK(r.N(4, 2) < 1.0);
  CHECK(r.N(0, 2) == 1.0);  // vertex 0 is not in the moved triangle
  CHECK(r.N.row(4).norm() == doctest::Approx(1.0));

  const std::string coff = "COFF\n3 1 3\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n";
  const MeshFile c = chibi::io::read_off_string(coff, "c.off");
  CHECK(c.off.has_colors);
  CHECK(c.N.rows() == 0);
  CHECK(chibi::io::write_off_string(c) == coff);
  // counts on the keyword's line, and no keyword at all
  const MeshFile d = chibi::io::read_off_string("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "d.off");
  CHECK(d.F.rows() == 1);
  const MeshFile e = chibi::io::read_off_string("3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "e.off");
  CHECK(e.F.rows() == 1);
  CHECK(e.off.keyword.empty());
}

namespace {

// Little helpers to build binary PLY/STL files by hand, independent of chibi's writer.
void put_le(std::string& s, const void* p, std::size_t n) { s.append(static_cast<const char*>(p), n); }
void put_be(std::string& s, const void* p, std::size_t n) {
  const char* c = static_cast<const char*>(p);
  for (std::size_t i = n; i-- > 0;) s += c[i];
}
template <class T>
void put(std::string& s, T v, bool big) {
  big ? put_be(s, &v, sizeof v) : put_le(s, &v, sizeof v);
}

// A square (two vertices with colour) made of a quad and a triangle, an extra face property and an
// extra element; values chosen to be exact in float.
const float kPlyV[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 1.5f, -0.25f}};
const unsigned char kPlyRGB[5][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}, {1, 2, 3}};
const std::string kPlyHeaderTail =
    "comment made by hand\n"
    "element vertex 5\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "property uchar red\n"
    "property uchar green\n"
    "property uchar blue\n"
    "element face 2\n"
    "property list uchar int vertex_indices\n"
    "property int flags\n"
    "element edge 1\n"
    "property int vertex1\n"
    "property int vertex2\n"
    "property list uchar float weights\n"
    "end_header\n";

std::string ply_file(const std::string& format) {
  std::string s = "ply\nformat " + format + " 1.0\n" + kPlyHeaderTail;
  if (format == "ascii") {
    s += "0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 0 10 20 30\n0.5 1.5 -0.25 1 2 3\n";
    s += "4 0 1 2 3 7\n3 3 2 4 -1\n";
    s += "0 4 2 0.5 0.25\n";
    return s;
  }
  const bool big = format == "binary_big_endian";
  for (int i = 0; i < 5; ++i) {
    for (int k = 0; k < 3; ++k) put(s, kPlyV[i][k], big);
    for (int k = 0; k < 3; ++k) s += static_cast<char>(kPlyRGB[i][k]);
  }
  s += static_cast<char>(4);
  for (int i : {0, 1, 2, 3}) put(s, static_cast<std::int32_t>(i), big);
  put(s, static_cast<std::int32_t>(7), big);
  s += static_cast<char>(3);
  for (int i : {3, 2, 4}) put(s, static_cast<std::int32_t>(i), big);
  put(s, static_cast<std::int32_t>(-1), big);
  put(s, static_cast<std::int32_t>(0), big);
  put(s, static_cast<std::int32_t>(4), big);
  s += static_cast<char>(2);
  put(s, 0.5f, big);
  put(s, 0.25f, big);
  return s;
}

void check_ply_content(const MeshFile& m) {
  REQUIRE(m.V.rows() == 5);
  for (int i = 0; i < 5; ++i)
    for (int k = 0; k < 3; ++k) CHECK(m.V(i, k) == static_cast<double>(kPlyV[i][k]));
  REQUIRE(m.polygon_count() == 2);
  CHECK(m.polygon_size(0) == 4);
  CHECK(m.polygon_size(1) == 3);
  CHECK(m.F.rows() == 3);
  CHECK(m.corner_vertex == std::vector<int>{0, 1, 2, 3, 3, 2, 4});
  const auto* ve = m.ply.find("vertex");
  REQUIRE(ve);
  const char* rgb[3] = {"red", "green", "blue"};
  for (int k = 0; k < 3; ++k) {
    const auto* p = ve->find(rgb[k]);
    REQUIRE(p);
    CHECK(p->type == chibi::io::PlyType::uint8);
    REQUIRE(p->values.size() == 5);
    for (int i = 0; i < 5; ++i) CHECK(p->values[static_cast<std::size_t>(i)] == kPlyRGB[i][k]);
  }
  const auto* fe = m.ply.find("face");
  REQUIRE(fe);
  REQUIRE(fe->find("flags"));
  CHECK(fe->find("flags")->values == std::vector<double>{7, -1});
  const auto* ee = m.ply.find("edge");
  REQUIRE(ee);
  CHECK(ee->count == 1);
  CHECK(ee->find("vertex1")->values == std::vector<double>{0});
  CHECK(ee->find("vertex2")->values == std::vector<double>{4});
  const auto* w = ee->find("weights");
  REQUIRE(w);
  CHECK(w->is_list);
  CHECK(w->values == std::vector<double>{0.5, 0.25});
  CHECK(w->list_start == std::vector<std::size_t>{0, 2});
  REQUIRE(m.ply.header_lines.size() == 1);
  CHECK(m.ply.header_lines[0].text == "comment made by hand");
}

}  // namespace

TEST_CASE("PLY ascii, binary little and big endian round-trip with extra properties and elements") {
  const auto dir = chibi_test::temp_dir("io_ply");
  using chibi::io::PlyEncoding;
  const std::pair<const char*, PlyEncoding> formats[] = {{"ascii", PlyEncoding::ascii},
                                                         {"binary_little_endian", PlyEncoding::binary_little_endian},
                                                         {"binary_big_endian", PlyEncoding::binary_big_endian}};
  for (const auto& [fmt, enc] : formats) {
    CAPTURE(fmt);
    const std::string bytes = ply_file(fmt);
    chibi_test::write_file(dir / "in.ply", bytes);
    const MeshFile m = chibi::io::read_mesh(dir / "in.ply");
    CHECK(m.ply.encoding == enc);
    check_ply_content(m);
    // unchanged: the same bytes (the hand-made files are written the way chibi writes)
    chibi::io::write_mesh(dir / "out.ply", m);
    CHECK(slurp(dir / "out.ply") == bytes);
    check_same_content(m, chibi::io::read_mesh(dir / "out.ply"));
    // any other encoding holds the same values
    for (const auto& [fmt2, enc2] : formats) {
      CAPTURE(fmt2);
      const MeshFile r = chibi::io::read_ply_string(chibi::io::write_ply_string(m, enc2), "conv.ply");
      CHECK(r.ply.encoding == enc2);
      check_ply_content(r);
      check_same_content(m, r);
      CHECK(chibi::io::write_ply_string(r, enc) == bytes);
    }
  }
}

TEST_CASE("PLY: double positions, normals and new positions") {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nproperty float nx\nproperty float ny\nproperty float nz\n"
      "element face 1\nproperty list uchar uint vertex_index\nend_header\n";
  const double V[3][3] = {{0.1, 0.2, 0.3}, {1.0 / 3.0, 0, 0}, {0, 2.0 / 3.0, 1e-300}};
  for (const auto& v : V) {
    for (double x : v) put(s, x, false);
    for (float x : {0.f, 0.f, 1.f}) put(s, x, false);
  }
  s += static_cast<char>(3);
  for (std::uint32_t i : {0u, 1u, 2u}) put(s, i, false);
  const MeshFile m = chibi::io::read_ply_string(s, "d.ply");
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) CHECK(m.V(i, k) == V[i][k]);
  CHECK(m.normals_per_vertex());
  CHECK(chibi::io::write_ply_string(m) == s);
  chibi::Positions<double> P = m.V;
  P(2, 2) = 0.5;
  const MeshFile r = chibi::io::read_ply_string(chibi::io::write_ply_string(chibi::io::with_positions(m, P)), "r.ply");
  CHECK(same_bits(r.V, P));
  // the normal of the moved triangle, rounded to float like the file's nx ny nz
  Eigen::Vector3d a = P.row(1) - P.row(0), b = P.row(2) - P.row(0);
  Eigen::Vector3d n(a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(), a.x() * b.y() - a.y() * b.x());
  n.normalize();
  for (int k = 0; k < 3; ++k) CHECK(r.N(0, k) == static_cast<double>(static_cast<float>(n[k])));
}

namespace {
// A tetrahedron as STL facets (12 corners, 4 distinct points), one corner with -0.
const float kTet[4][3][3] = {{{0, 0, 0}, {0, 1, 0}, {1, 0, 0}},
                             {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}},
                             {{-0.0f, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                             {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
std::string stl_binary() {
  std::string s = "a header that is not ascii";
  s.resize(80, '\x01');
  put(s, std::uint32_t{4}, false);
  for (int t = 0; t < 4; ++t) {
    for (float x : {0.f, 0.f, static_cast<float>(t)}) put(s, x, false);  // arbitrary normals, kept
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) put(s, kTet[t][c][k], false);
    put(s, static_cast<std::uint16_t>(1000 + t), false);
  }
  return s;
}
std::string stl_ascii() {
  std::string s;
  for (int part = 0; part < 2; ++part) {
    s += part == 0 ? "solid first part\n" : "solid second\n";
    for (int t = part * 2; t < part * 2 + 2; ++t) {
      s += "  facet normal 0 0 " + std::to_string(t) + "\n    outer loop\n";
      for (int c = 0; c < 3; ++c) {
        std::ostringstream os;
        os << "      vertex " << kTet[t][c][0] << ' ' << kTet[t][c][1] << ' ' << kTet[t][c][2] << "\n";
        s += os.str();
      }
      s += "    endloop\n  endfacet\n";
    }
    s += part == 0 ? "endsolid first part\n" : "endsolid\n";
  }
  return s;
}
void check_tet(const MeshFile& m) {
  CHECK(m.V.rows() == 4);  // 12 corners welded into 4 vertices (-0 == 0)
  REQUIRE(m.F.rows() == 4);
  for (int t = 0; t < 4; ++t)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) CHECK(m.V(m.F(t, c), k) == static_cast<double>(kTet[t][c][k]));
  REQUIRE(m.stl.facet_normals.rows() == 4);
  for (int t = 0; t < 4; ++t) CHECK(m.stl.facet_normals(t, 2) == t);
  CHECK(m.polygon_count() == 4);
}
}  // namespace

TEST_CASE("STL binary and ascii round-trip; duplicate positions are welded") {
  const auto dir = chibi_test::temp_dir("io_stl");
  const std::string bin = stl_binary();
  chibi_test::write_file(dir / "b.stl", bin);
  const MeshFile b = chibi::io::read_mesh(dir / "b.stl");
  CHECK(b.stl.encoding == chibi::io::StlEncoding::binary);
  check_tet(b);
  CHECK(b.stl.attributes == std::vector<std::uint16_t>{1000, 1001, 1002, 1003});
  REQUIRE(b.stl.signed_zero_corners.size() == 1);  // the -0 corner, welded to vertex 0 (+0)
  CHECK(b.stl.signed_zero_corners[0].first == 6);
  chibi::io::write_mesh(dir / "b2.stl", b);
  CHECK(slurp(dir / "b2.stl") == bin);  // bit for bit, -0 included

  const std::string asc = stl_ascii();
  chibi_test::write_file(dir / "a.STL", asc);
  const MeshFile a = chibi::io::read_mesh(dir / "a.STL");
  CHECK(a.stl.encoding == chibi::io::StlEncoding::ascii);
  check_tet(a);
  REQUIRE(a.stl.solids.size() == 2);
  CHECK(a.stl.solids[0].name == "first part");
  CHECK(a.stl.solids[1].name == "second");
  CHECK(a.stl.solids[1].first_triangle == 2);
  chibi::io::write_mesh(dir / "a2.stl", a);
  const MeshFile a2 = chibi::io::read_mesh(dir / "a2.stl");
  check_same_content(a, a2);
  CHECK(a2.stl.solids[0].name == "first part");
  CHECK(a2.stl.solids[0].end_name == "first part");
  CHECK(a2.stl.solids[1].end_name.empty());
  CHECK(same_bits(a2.stl.facet_normals, a.stl.facet_normals));
  // encodings convert: same triangles
  check_tet(chibi::io::read_stl_string(chibi::io::write_stl_string(a, chibi::io::StlEncoding::binary), "x.stl"));
  check_tet(chibi::io::read_stl_string(chibi::io::write_stl_string(b, chibi::io::StlEncoding::ascii), "y.stl"));
  // new positions: facet normals of moved triangles are recomputed
  chibi::Positions<double> P = b.V;
  P.col(0) *= 2.0;
  const MeshFile moved =
      chibi::io::read_stl_string(chibi::io::write_stl_string(chibi::io::with_positions(b, P)), "m.stl");
  CHECK(moved.V.rows() == 4);
  CHECK(moved.stl.facet_normals.row(0).isZero(0));                                   // zero: "none", stays
  CHECK(moved.stl.facet_normals(1, 1) == doctest::Approx(-1.0));                     // moved: recomputed
  CHECK(moved.stl.facet_normals(2, 2) == 2.0);                                       // not moved: kept
  CHECK(moved.stl.facet_normals(3, 0) == doctest::Approx(1.0 / 3.0).epsilon(1e-6));  // (1,2,2)/3
  CHECK(moved.stl.facet_normals(3, 1) == doctest::Approx(2.0 / 3.0).epsilon(1e-6));
}

TEST_CASE("cross-format: OBJ -> PLY -> OBJ keeps the geometry; every format holds positions and faces") {
  const MeshFile m = chibi::io::read_obj_string(kRichObj, "rich.obj");
  const auto dir = chibi_test::temp_dir("io_cross");
  chibi::io::write_mesh(dir / "a.ply", m);
  const MeshFile p = chibi::io::read_mesh(dir / "a.ply");
  CHECK(same_bits(p.V, m.V));
  CHECK(p.polygon_start == m.polygon_start);
  CHECK(p.corner_vertex == m.corner_vertex);
  CHECK(p.F == m.F);
  chibi::io::write_mesh(dir / "b.obj", p);
  const MeshFile o = chibi::io::read_mesh(dir / "b.obj");
  CHECK(same_bits(o.V, m.V));
  CHECK(o.polygon_start == m.polygon_start);
  CHECK(o.corner_vertex == m.corner_vertex);
  CHECK(o.F == m.F);
  chibi::io::write_mesh(dir / "c.off", o);
  const MeshFile f = chibi::io::read_mesh(dir / "c.off");
  CHECK(same_bits(f.V, m.V));
  CHECK(f.corner_vertex == m.corner_vertex);
  // STL: triangles only, positions rounded to float (binary), vertices renumbered by first use
  chibi::io::write_mesh(dir / "d.stl", m);
  const MeshFile s = chibi::io::read_mesh(dir / "d.stl");
  REQUIRE(s.F.rows() == m.F.rows());
  for (Eigen::Index t = 0; t < m.F.rows(); ++t)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k)
        CHECK(s.V(s.F(t, c), k) == static_cast<double>(static_cast<float>(m.V(m.F(t, c), k))));
  CHECK(s.V.rows() == 6);

  CHIBI_REQUIRE_MESH(spot, "spot.obj");
  const MeshFile sm = chibi::io::read_mesh(spot);
  chibi::io::write_mesh(dir / "spot.ply", sm);
  chibi::io::write_mesh(dir / "spot2.obj", chibi::io::read_mesh(dir / "spot.ply"));
  const MeshFile back = chibi::io::read_mesh(dir / "spot2.obj");
  CHECK(same_bits(back.V, sm.V));
  CHECK(back.F == sm.F);
  CHECK(back.corner_uv.empty());  // documented: PLY does not carry OBJ UVs
  CHIBI_REQUIRE_MESH(knight, "decimated-knight.off");
  const MeshFile km = chibi::io::read_mesh(knight);
  chibi::io::write_mesh(dir / "knight.obj", km);
  const MeshFile kb = chibi::io::read_mesh(dir / "knight.obj");
  CHECK(same_bits(kb.V, km.V));
  CHECK(kb.F == km.F);
}

TEST_CASE("make_mesh_file writes in every format") {
  Eigen::MatrixXf V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Eigen::MatrixXi F(4, 3);
  F << 0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2;  // vertices first used in order (STL renumbers by first use)
  const MeshFile m = chibi::io::make_mesh_file(V, F);
  const auto dir = chibi_test::temp_dir("io_make");
  for (const char* ext : {".obj", ".off", ".ply", ".stl"}) {
    CAPTURE(ext);
    chibi::io::write_mesh(dir / (std::string("t") + ext), m);
    const MeshFile r = chibi::io::read_mesh(dir / (std::string("t") + ext));
    CHECK(same_bits(r.V, m.V));
    CHECK(r.F == m.F);
  }
  CHECK_THROWS_AS(chibi::io::make_mesh_file(V, Eigen::MatrixXi::Constant(1, 3, 4)), chibi::InvalidInput);
}

TEST_CASE("writes are atomic: failures throw io_error naming the path and leave nothing behind") {
  const MeshFile m = chibi::io::read_obj_string(kRichObj, "rich.obj");
  const auto dir = chibi_test::temp_dir("io_atomic");
  auto entries = [&]() {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir)) (void)e, ++n;
    return n;
  };
  // a folder that does not exist
  const fs::path missing = dir / "no" / "such" / "x.obj";
  try {
    chibi::io::write_mesh(missing, m);
    FAIL("no throw");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::io_error);
    CHECK(std::string(e.what()).find(missing.string()) != std::string::npos);
  }
  CHECK(entries() == 0);
  // the target is a directory: the rename fails, the temporary file is removed
  fs::create_directories(dir / "d.obj");
  try {
    chibi::io::write_mesh(dir / "d.obj", m);
    FAIL("no throw");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::io_error);
    CHECK(std::string(e.what()).find("d.obj") != std::string::npos);
  }
  CHECK(entries() == 1);
  // an inconsistent MeshFile throws before anything is written
  MeshFile bad = m;
  bad.corner_vertex[0] = 99;
  CHECK_THROWS_AS(chibi::io::write_mesh(dir / "bad.obj", bad), chibi::InvalidInput);
  CHECK(!fs::exists(dir / "bad.obj"));
  MeshFile shrunk = m;
  shrunk.V.conservativeResize(5, 3);
  shrunk.corner_vertex.assign(shrunk.corner_vertex.size(), 0);
  shrunk.F.setZero();
  CHECK_THROWS_AS(chibi::io::write_mesh(dir / "bad.obj", shrunk), chibi::InvalidInput);
  CHECK(entries() == 1);
  // overwriting replaces the whole file; no temporary file is left
  chibi_test::write_file(dir / "x.obj", std::string(100000, '#'));
  chibi::io::write_mesh(dir / "x.obj", m);
  CHECK(slurp(dir / "x.obj") == kRichObj);
  CHECK(entries() == 2);
  // wrong new positions
  CHECK_THROWS_AS(chibi::io::write_mesh(dir / "y.obj", m, chibi::Positions<double>::Zero(2, 3)), chibi::InvalidInput);
  chibi::Positions<double> nan = m.V;
  nan(0, 0) = std::nan("");
  CHECK_THROWS_AS(chibi::io::write_mesh(dir / "y.obj", m, nan), chibi::InvalidInput);
  CHECK(entries() == 2);
  try {
    chibi::io::write_mesh(dir / "y.fbx", m);
    FAIL("no throw");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::unsupported);
  }
  CHECK(entries() == 2);
}

TEST_CASE("write_mesh with new positions writes what with_positions gives, in every format") {
  const auto dir = chibi_test::temp_dir("io_newpos");
  std::vector<std::pair<std::string, MeshFile>> files;
  files.emplace_back(".obj", chibi::io::read_obj_string(kRichObj, "rich.obj"));
  files.emplace_back(".off",
                     chibi::io::read_off_string("NOFF\n4 2 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n"
                                                "3 0 1 2\n3 0 2 3\n",
                                                "n.off"));
  files.emplace_back(".ply", chibi::io::read_ply_string(ply_file("binary_big_endian"), "c.ply"));
  files.emplace_back(".stl", chibi::io::read_stl_string(stl_binary(), "t.stl"));
  for (const auto& [ext, m] : files) {
    CAPTURE(ext);
    chibi::Positions<double> P = m.V * 1.5;
    P.array() += 0.125;
    const fs::path out = dir / ("out" + ext);
    chibi::io::write_mesh(out, m, P);
    const MeshFile w = chibi::io::with_positions(m, P);
    const std::string expect = ext == ".obj"   ? chibi::io::write_obj_string(w)
                               : ext == ".off" ? chibi::io::write_off_string(w)
                               : ext == ".ply" ? chibi::io::write_ply_string(w)
                                               : chibi::io::write_stl_string(w);
    CHECK(slurp(out) == expect);
    const MeshFile r = chibi::io::read_mesh(out);
    CHECK(same_bits(r.V, P.cast<float>().cast<double>()));  // exact in float: 1.5 x + 0.125 of these values
    CHECK(r.polygon_start == m.polygon_start);
    CHECK(r.corner_vertex == m.corner_vertex);
    CHECK(m.V.rows() == r.V.rows());
  }
}

TEST_CASE("writes go through symbolic links and keep the replaced file's permissions") {
  const auto dir = chibi_test::temp_dir("io_link");
  const MeshFile m = chibi::io::read_obj_string(kRichObj, "rich.obj");
  chibi_test::write_file(dir / "real.obj", "old");
  fs::permissions(dir / "real.obj", fs::perms::owner_read | fs::perms::owner_write);
  std::error_code ec;
  fs::create_symlink(dir / "real.obj", dir / "link.obj", ec);
  if (ec) {
    MESSAGE("skipped: cannot create a symbolic link here (" << ec.message() << ")");
    return;
  }
  chibi::io::write_mesh(dir / "link.obj", m);
  CHECK(fs::is_symlink(dir / "link.obj"));
  CHECK(slurp(dir / "real.obj") == kRichObj);
  CHECK((fs::status(dir / "real.obj").permissions() & fs::perms::all) ==
        (fs::perms::owner_read | fs::perms::owner_write));
}

TEST_CASE("concave polygons are ear-clipped: every triangle keeps the winding, areas add up") {
  // a dart (reflex corner 1) and an L-shaped hexagon (reflex corner 4), counter-clockwise in z = 0;
  // a fan from the first corner would make a clockwise (or overlapping) triangle for both
  const std::string text =
      "v 0 0 0\nv 1 0.3 0\nv 2 0 0\nv 1 2 0\n"
      "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\n"
      "f 1 2 3 4\nf 5 6 7 8 9 10\n";
  const MeshFile m = chibi::io::read_obj_string(text, "concave.obj");
  REQUIRE(m.F.rows() == 2 + 4);
  std::vector<double> area(2, 0.0);
  for (Eigen::Index t = 0; t < m.F.rows(); ++t) {
    const Eigen::Vector3d a = m.V.row(m.F(t, 0)), b = m.V.row(m.F(t, 1)), c = m.V.row(m.F(t, 2));
    const double z = 0.5 * ((b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()));
    CHECK(z > 0);
    area[static_cast<std::size_t>(m.polygon_of_triangle[static_cast<std::size_t>(t)])] += z;
  }
  // shoelace areas, by hand: dart = 2 - 0.3 = 1.7, L = 4 - 1 = 3
  CHECK(area[0] == doctest::Approx(1.7));
  CHECK(area[1] == doctest::Approx(3.0));
  CHECK(chibi::io::write_obj_string(m) == text);  // written back as the original polygons
}
