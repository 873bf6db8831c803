// Bad mesh files: every reader throws chibi::Error with parse_error (io_error for files that cannot
// be opened) naming the file and the line / element / byte offset; never crashes, hangs or
// allocates what the file cannot hold.
#include "support/bytes.hpp"
#include "support/fixtures.hpp"

#include <chibi/io/io.hpp>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using Reader = std::function<chibi::io::MeshFile(const std::string&)>;

namespace {

const Reader obj = [](const std::string& s) { return chibi::io::read_obj_string(s, "bad.obj"); };
const Reader off = [](const std::string& s) { return chibi::io::read_off_string(s, "bad.off"); };
const Reader ply = [](const std::string& s) { return chibi::io::read_ply_string(s, "bad.ply"); };
const Reader stl = [](const std::string& s) { return chibi::io::read_stl_string(s, "bad.stl"); };

/// Expects the reader to throw a chibi::Error with the code whose message holds every fragment.
void expect_error(const Reader& read, const std::string& data, std::vector<std::string> fragments,
                  chibi::ErrorCode code = chibi::ErrorCode::parse_error) {
  try {
    (void)read(data);
    FAIL("no exception; expected one with: " << fragments.front());
  } catch (const chibi::Error& e) {
    const std::string msg = e.what();
    CAPTURE(msg);
    CHECK(e.code() == code);
    CHECK(msg.rfind("chibi::read_", 0) == 0);
    for (const auto& f : fragments) CHECK_MESSAGE(msg.find(f) != std::string::npos, "missing: " << f);
  }
}

const std::string kTriObj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n";

}  // namespace

TEST_CASE("files that cannot be opened: io_error naming the path") {
  const auto dir = chibi_test::temp_dir("io_open");
  for (const char* name : {"none.obj", "none.off", "none.ply", "none.stl"}) {
    const fs::path p = dir / name;
    try {
      (void)chibi::io::read_mesh(p);
      FAIL("no throw");
    } catch (const chibi::Error& e) {
      CHECK(e.code() == chibi::ErrorCode::io_error);
      CHECK(std::string(e.what()).find(p.string()) != std::string::npos);
    }
  }
  fs::create_directories(dir / "folder.obj");
  try {
    (void)chibi::io::read_mesh(dir / "folder.obj");
    FAIL("no throw");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::io_error);
  }
}

TEST_CASE("OBJ: face indices out of range") {
  // the message style of the issue: face, corner, index, count, file and line
  expect_error(obj, kTriObj + "f 1 2 3\n# c\nf 1 2 7\n",
               {"face 2 corner 3 references vertex 7 but the file has 4 vertices (bad.obj line 7)"});
  expect_error(obj, kTriObj + "f 1 0 3\n", {"face 1 corner 2 references vertex 0", "indices start at 1", "line 5"});
  expect_error(obj, kTriObj + "f 1 2 -5\n", {"face 1 corner 3 references vertex -5 (relative)", "only 4", "line 5"});
  expect_error(obj, kTriObj + "vt 0 0\nf 1/1 2/2 3/3\n",
               {"face 1 corner 2 references texture coordinate 2", "the file has 1 texture coordinates", "line 6"});
  expect_error(obj, kTriObj + "vn 0 0 1\nf 1//1 2//1 3//-2\n", {"normal -2 (relative)", "line 6"});
  expect_error(obj, kTriObj + "f 1 2 99999999999999999999\n", {"face 1 corner 3", "out of range", "line 5"});
  // forward references are fine when the vertex exists by the end of the file
  CHECK(obj("f 1 2 3\n" + kTriObj).F.rows() == 1);
}

TEST_CASE("OBJ: malformed lines") {
  expect_error(obj, kTriObj + "f 1 2\n", {"face 1 has 2 vertices (at least 3 needed)", "line 5"});
  expect_error(obj, kTriObj + "f\n", {"face 1 has 0 vertices", "line 5"});
  expect_error(obj, "v 0 0 0\nv 1 0\n", {"vertex 2 has 2 components (expected 3)", "line 2"});  // truncated
  expect_error(obj, "v 0 0 0\nv 1 zero 0\n", {"vertex 2 component 2", "'zero'", "line 2"});
  expect_error(obj, "v 0 0 0\nv 1 1e999 0\n", {"vertex 2 component 2", "out of range", "line 2"});
  expect_error(obj, kTriObj + "f 1 2/x 3\n", {"face 1 corner 2", "'2/x'", "line 5"});
  expect_error(obj, kTriObj + "f 1 2 3/1/1/1\n", {"face 1 corner 3", "line 5"});
  expect_error(obj, kTriObj + "f 1 2 3.5\n", {"face 1 corner 3", "line 5"});
  expect_error(obj, "vt\n", {"texture coordinate 1 has 0 components", "line 1"});
  expect_error(obj, "vn 0 1\n", {"normal 1 has 2 components", "line 1"});
}

TEST_CASE("OBJ: non-finite coordinates") {
  expect_error(obj, "v 0 0 0\nv nan 0 0\n", {"vertex 2 has a non-finite coordinate", "line 2"});
  expect_error(obj, "v 0 0 0\nv 0 inf 0\n", {"vertex 2 has a non-finite coordinate", "line 2"});
  expect_error(obj, "v 0 0 0\nv 0 0 -infinity\n", {"non-finite", "line 2"});
}

TEST_CASE("OBJ: binary garbage") {
  std::string g = kTriObj + "f 1 2 3\n";
  g += std::string("\x00\x01\xff\x7f garbage", 13);
  expect_error(obj, g, {"binary data", "bad.obj line 6", "byte offset"});
  std::mt19937 rng(7);
  std::string noise(4096, '\0');
  for (auto& c : noise) c = static_cast<char>(rng());
  expect_error(obj, noise, {"binary data", "line"});
}

TEST_CASE("OBJ: continuation lines, CRLF and a BOM are read") {
  const std::string t = "\xEF\xBB\xBFv 0 0 0\r\nv 1 0 0\r\nv 0 1 \\\r\n 0\r\nf 1 2 \\\n3\r\n";
  const auto m = obj(t);
  CHECK(m.V.rows() == 3);
  CHECK(m.F.rows() == 1);
  CHECK(chibi::io::write_obj_string(m) == t);
  chibi::Positions<double> P = m.V;
  P(2, 2) = 2;
  const std::string moved = chibi::io::write_obj_string(chibi::io::with_positions(m, P));
  CHECK(moved == "\xEF\xBB\xBFv 0 0 0\r\nv 1 0 0\r\nv 0 1 2\r\nf 1 2 \\\n3\r\n");
  expect_error(obj, "v 0 0 0\nv 1 0 \\\n0\nf 1 2 4\n", {"references vertex 4", "line 4"});
}

TEST_CASE("OFF: wrong or absurd counts") {
  // a vertex is missing: the face line is read as the 4th vertex, and the face is missing
  expect_error(off, "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# end\n",
               {"file ends after 0 of the 1 faces", "truncated", "bad.off line 7"});
  expect_error(off, "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", {"declares 4 vertices and 1 faces but only 4 lines"});
  expect_error(off, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 1\n",
               {"unexpected data after the 3 vertices and 1 faces", "line 7"});
  expect_error(off, "OFF\n1000000000 1000000000 0\n0 0 0\n",
               {"declares 1000000000 vertices and 1000000000 faces but only 1 lines follow", "line 2"});
  expect_error(off, "OFF\n3 -1 0\n", {"expected the counts", "line 2"});
  expect_error(off, "OFF\n3\n", {"only one number", "line 2"});
  expect_error(off, "", {"empty file"});
  expect_error(off, "# only a comment\n", {"empty file"});
  expect_error(off, "OFF\n", {"file ends before the counts"});
  expect_error(off, "PLY\n", {"not an OFF file", "line 1"});
}

TEST_CASE("OFF: bad vertices and faces") {
  const std::string head = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
  expect_error(off, head.substr(0, head.size() - 2) + "\n3 0 1 2\n", {"vertex 2 has 2 numbers", "line 5"});
  expect_error(off, "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", {"vertex 1 has a non-finite coordinate", "line 4"});
  expect_error(off, head + "3 0 1 3\n", {"face 0 corner 2 references vertex 3 but the file has 3 vertices", "line 6"});
  expect_error(off, head + "3 0 -1 2\n", {"face 0 corner 1 references vertex -1", "line 6"});
  expect_error(off, head + "2 0 1\n", {"face 0 has 2 vertices (at least 3 needed)", "line 6"});
  expect_error(off, head + "5 0 1 2\n", {"face 0 declares 5 vertices but lists 3", "line 6"});
  expect_error(off, head + "3 0 1 x\n", {"face 0 corner 2", "'x'", "line 6"});
  expect_error(off, head + "1000000000000 0 1 2\n", {"face 0 declares", "line 6"});
  expect_error(off, "NOFF\n1 0 0\n0 0 0 0 0\n", {"vertex 0 has 5 numbers (expected 6", "line 3"});
  expect_error(off, "OFF BINARY\n", {"binary OFF is not supported"}, chibi::ErrorCode::unsupported);
  expect_error(off, "4OFF\n1 0 0\n0 0 0 1\n", {"4D or nD"}, chibi::ErrorCode::unsupported);
  expect_error(off, "OFF\n3 1 0\n\x01\x02\n", {"binary data", "line 3"});
}

namespace {
std::string ply_header(const std::string& format, int nv, int nf, const std::string& vtype = "float") {
  return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(nv) + "\nproperty " + vtype +
         " x\nproperty " + vtype + " y\nproperty " + vtype + " z\nelement face " + std::to_string(nf) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}
std::string ply_tri_binary(int bad_index = 2, float x0 = 0.f) {
  std::string s = ply_header("binary_little_endian", 3, 1);
  for (float v : {x0, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) chibi_test::put(s, v);
  s += static_cast<char>(3);
  for (int i : {0, 1, bad_index}) chibi_test::put(s, static_cast<std::int32_t>(i));
  return s;
}
}  // namespace

TEST_CASE("PLY: header errors") {
  expect_error(ply, "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n", {"missing 'end_header'"});
  expect_error(ply, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n",
               {"unknown property type 'float128'", "header line 4"});
  expect_error(ply,
               "ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n3 0 1 2\n",
               {"count type of a list must be an integer", "header line 4"});
  expect_error(ply, "ply\nformat ascii 2.0\nwhatever\nend_header\n",
               {"unknown header keyword 'whatever'", "header line 3"});
  expect_error(ply, "ply\nformat utf8 1.0\nend_header\n", {"unknown format 'utf8'", "header line 2"});
  expect_error(ply, "ply\nproperty float x\nend_header\n", {"a property before any element", "header line 2"});
  expect_error(ply, "ply\nelement vertex 0\nend_header\n", {"missing 'format'"});
  expect_error(ply, "PLY\nformat ascii 1.0\nend_header\n", {"not a PLY file"});
  expect_error(ply, "", {"not a PLY file"});
  expect_error(ply, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nproperty float z\nend_header\n0 0\n",
               {"no scalar property 'x'"});
  expect_error(ply,
               "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n3 0 1 2\n",
               {"must hold integers"});
  std::string garbage = "ply\nformat binary_little_endian 1.0\nelement vertex 3\n";
  garbage += std::string("\x01\x02\x03\x00\xff", 5);
  expect_error(ply, garbage, {"binary data in the header", "header line 4"});
}

TEST_CASE("PLY: absurd counts are refused before allocating") {
  expect_error(ply, ply_header("binary_little_endian", 2000000000, 0) + std::string(100, '\0'),
               {"element 'vertex' declares 2000000000 records", "100 bytes"});
  expect_error(ply, ply_header("ascii", 1000000000, 1) + "0 0 0\n", {"element 'vertex' declares 1000000000 records"});
  expect_error(ply, ply_header("binary_big_endian", 3, 2000000000) + std::string(36, '\0'),
               {"element 'face' declares 2000000000 records"});
  expect_error(ply, "ply\nformat ascii 1.0\nelement vertex 99999999999999999999\nend_header\n", {"expected 'element"});
}

TEST_CASE("PLY: truncated and wrong data") {
  const std::string good = ply_tri_binary();
  CHECK(ply(good).F.rows() == 1);
  expect_error(ply, good.substr(0, good.size() - 3),
               {"element 'face' record 0 property 'vertex_indices'", "a list of 3 int needs 12 bytes"});
  expect_error(ply, ply_tri_binary(3),
               {"element 'face' record 0 property 'vertex_indices'",
                "face 0 corner 2 references vertex 3 but the file has 3 vertices", "byte offset"});
  expect_error(ply, ply_tri_binary(-1), {"face 0 corner 2 references vertex -1"});
  expect_error(ply, ply_tri_binary(2, std::numeric_limits<float>::quiet_NaN()),
               {"element 'vertex' record 0 property 'x'", "non-finite", "byte offset"});
  expect_error(ply, good + "xyz", {"3 bytes of unexpected data after the last element", "byte offset"});
  const std::string ascii = ply_header("ascii", 3, 1);
  expect_error(ply, ascii + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
               {"record 0 property 'vertex_indices'", "the file ends", "line"});
  expect_error(ply, ascii + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
               {"face 0 corner 2 references vertex 7 but the file has 3 vertices", "bad.ply line 13"});
  expect_error(ply, ascii + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", {"face 0 has 2 vertices (at least 3 needed)", "line 13"});
  expect_error(ply, ascii + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", {"record 1 property 'y'", "'zero'", "line 11"});
  expect_error(ply, ascii + "0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", {"record 1 property 'z'", "non-finite", "line 11"});
  expect_error(ply, ascii + "0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n", {"value 300 is out of range for uchar", "line 13"});
  expect_error(ply, ascii + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n",
               {"unexpected data after the last element", "line 14", "counts"});  // wrong face count
  std::string neg = "ply\nformat binary_little_endian 1.0\nelement e 1\nproperty list char int l\nend_header\n";
  neg += static_cast<char>(-2);
  expect_error(ply, neg, {"negative list length"});
}

TEST_CASE("STL: truncated, trailing and malformed") {
  std::string bin(80, 'h');
  chibi_test::put(bin, std::uint32_t{2});
  for (int t = 0; t < 2; ++t) {
    for (float v : {0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) chibi_test::put(bin, v);
    chibi_test::put(bin, std::uint16_t{0});
  }
  CHECK(stl(bin).F.rows() == 2);
  expect_error(stl, bin.substr(0, bin.size() - 1),
               {"declares 2 triangles (184 bytes) but the file has 183", "truncated"});
  expect_error(stl, bin + "x", {"trailing data"});
  expect_error(stl, std::string(50, 'x'), {"too short for a binary STL"});
  std::string bad_count = bin;
  bad_count[83] = '\x7f';  // 2 billion triangles declared in a 184 byte file
  expect_error(stl, bad_count, {"declares 2130706434 triangles", "184 bytes"});
  std::string nan = bin;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[84 + 50 + 12 + 12 + 4], &q, 4);  // triangle 1, vertex 1, y
  expect_error(stl, nan, {"triangle 1 vertex 1 has a non-finite coordinate", "byte offset 162"});
  std::string solid_binary = "solid but binary";
  solid_binary.resize(80, '\0');
  chibi_test::put(solid_binary, std::uint32_t{5});
  expect_error(stl, solid_binary, {"starts with 'solid' but holds binary data", "truncated or corrupt"});

  const std::string facet =
      "facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 1 0\n endloop\nendfacet\n";
  CHECK(stl("solid s\n" + facet + "endsolid s\n").F.rows() == 1);
  expect_error(stl, "solid s\n" + facet, {"without 'endsolid'", "truncated", "bad.stl line 9"});
  expect_error(stl, "solid s\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n",
               {"the file ends inside a facet's loop", "expected 'vertex'"});
  expect_error(
      stl, "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\nendloop\n",
      {"expected 'endloop'", "got 'vertex'", "line 7"});
  expect_error(stl, "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 nan 0\n",
               {"triangle 0 vertex 0 has a non-finite", "line 4"});
  expect_error(stl, "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 zero 0\n",
               {"expected a number, got 'zero'", "line 4"});
  expect_error(stl, "solid s\nfacets\n", {"expected 'facet' or 'endsolid'", "line 2"});
  expect_error(stl, "solid s\n" + facet + "endsolid s\ngarbage\n", {"expected 'solid', got 'garbage'", "line 10"});
}

TEST_CASE("fuzz: truncated and corrupted files only ever throw chibi::Error") {
  // every prefix and many random corruptions of small valid files: parse or chibi::Error, nothing else
  const std::string obj_text =
      "# c\nmtllib m\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\ng a\nusemtl x\n"
      "f 1/1/1 2/1/1 3/1/1 4/1/1\nf -4 -3 -2\nl 1 2\n";
  const std::string off_text =
      "NOFF\n4 2 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n4 0 1 2 3\n3 0 1 2 9 9\n";
  chibi::io::MeshFile base = chibi::io::read_obj_string(obj_text, "f.obj");
  const std::string ply_ascii = chibi::io::write_ply_string(base, chibi::io::PlyEncoding::ascii);
  const std::string ply_bin = chibi::io::write_ply_string(base, chibi::io::PlyEncoding::binary_big_endian);
  const std::string stl_ascii = chibi::io::write_stl_string(base, chibi::io::StlEncoding::ascii);
  const std::string stl_bin = chibi::io::write_stl_string(base, chibi::io::StlEncoding::binary);
  const std::vector<std::pair<Reader, std::string>> cases = {{obj, obj_text}, {off, off_text},  {ply, ply_ascii},
                                                             {ply, ply_bin},  {stl, stl_ascii}, {stl, stl_bin}};
  std::mt19937 rng(12345);
  int parsed = 0, thrown = 0;
  auto attempt = [&](const Reader& read, const std::string& data) {
    try {
      const auto m = read(data);
      ++parsed;
      // whatever parsed is consistent and can be written back
      CHECK(m.V.allFinite());
      if (m.F.rows() > 0) {
        CHECK(m.F.minCoeff() >= 0);
        CHECK(m.F.maxCoeff() < m.V.rows());
      }
      (void)chibi::io::write_obj_string(m);
      (void)chibi::io::write_ply_string(m);
    } catch (const chibi::Error&) {
      ++thrown;
    }
  };
  for (const auto& [read, data] : cases) {
    for (std::size_t n = 0; n < data.size(); ++n) attempt(read, data.substr(0, n));
    for (int trial = 0; trial < 400; ++trial) {
      std::string d = data;
      const int edits = 1 + static_cast<int>(rng() % 3);
      for (int k = 0; k < edits; ++k) {
        const std::size_t at = rng() % d.size();
        switch (rng() % 4) {
          case 0:
            d[at] = static_cast<char>(rng());
            break;  // any byte
          case 1:
            d[at] = "0123456789-+.e /\n"[rng() % 17];
            break;  // a plausible one
          case 2:
            d.erase(at, 1 + rng() % 4);
            break;
          default:
            d.insert(at, std::string(1 + rng() % 3, "9-/ \n"[rng() % 5]));
            break;
        }
        if (d.empty()) d = " ";
      }
      attempt(read, d);
    }
  }
  CHECK(parsed > 0);
  CHECK(thrown > 0);
}

TEST_CASE("a face with too many corners is refused at once, naming the limit; a large one still loads") {
  auto polygon = [](int n) {
    std::string obj;
    for (int i = 0; i < n; ++i) {
      const double a = 6.283185307179586 * i / n;
      obj += "v " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 0\n";
    }
    obj += "f";
    for (int i = 1; i <= n; ++i) obj += " " + std::to_string(i);
    return obj + "\n";
  };
  const auto t0 = std::chrono::steady_clock::now();
  try {
    chibi::io::read_obj_string(polygon(100000), "big.obj");
    FAIL("a 100000-corner face was accepted");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::unsupported);
    CHECK(std::string(e.what()).find("16384") != std::string::npos);
    CHECK(std::string(e.what()).find("face 0") != std::string::npos);
  }
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 5.0);
  const auto ok = chibi::io::read_obj_string(polygon(2000), "ok.obj");
  CHECK(ok.F.rows() == 1998);
}
