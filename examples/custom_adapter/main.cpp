// How a user's own mesh type becomes a chibi mesh: specialize chibi::mesh_traits (no inheritance).
#include <chibi/chibi.hpp>

#include <array>
#include <iostream>
#include <vector>

// The user's own types.
struct MyVertex { double pos[3]; float uv[2]; };
struct MyMesh {
  std::vector<MyVertex> vertices;
  std::vector<unsigned> indices;  // 3 per triangle
};

// The few lines chibi needs.
template <>
struct chibi::mesh_traits<MyMesh> {
  using scalar_type = double;
  static std::size_t vertex_count(const MyMesh& m) { return m.vertices.size(); }
  static std::size_t face_count(const MyMesh& m) { return m.indices.size() / 3; }
  static std::array<double, 3> position(const MyMesh& m, std::size_t v) {
    const auto& p = m.vertices[v].pos;
    return {p[0], p[1], p[2]};
  }
  static std::array<std::size_t, 3> triangle(const MyMesh& m, std::size_t f) {
    return {m.indices[3 * f], m.indices[3 * f + 1], m.indices[3 * f + 2]};
  }
  static void set_position(MyMesh& m, std::size_t v, const std::array<double, 3>& p) {  // optional
    for (int k = 0; k < 3; ++k) m.vertices[v].pos[k] = p[static_cast<std::size_t>(k)];
  }
};

int main() {
  // a tetrahedron
  MyMesh m;
  m.vertices = {{{0, 0, 0}, {0, 0}}, {{1, 0, 0}, {1, 0}}, {{0, 1, 0}, {0, 1}}, {{0, 0, 1}, {1, 1}}};
  m.indices = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  const auto report = chibi::check(m);  // any chibi algorithm now accepts MyMesh
  std::cout << report.summary();
  Eigen::MatrixXd moved = chibi::to_mesh_data(m).V * 2.0;
  chibi::set_positions(m, moved);  // write results back in place
  std::cout << "vertex 3 is now at z = " << m.vertices[3].pos[2] << "\n";
  return report.closed() && m.vertices[3].pos[2] == 2.0 ? 0 : 1;
}
