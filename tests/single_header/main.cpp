// Compiled against single_include/ only: the generated header must stand on its own.
#include "chibi/chibi.hpp"
#include <iostream>
int main() {
  Eigen::MatrixXd V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 2;
  const auto m = chibi::to_mesh_data(chibi::eigen_mesh(V, F));
  auto s = chibi::human_template<double>();
  s.validate();
  if (m.vertex_count() != 3 || s.joint_count() != 17) return 1;
  std::cout << "single header ok\n";
  return 0;
}
