// A tiny consumer of chibi: builds the sample human and checks it.
#include <chibi/chibi.hpp>
#include <iostream>
int main() {
  Eigen::MatrixXd V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 2;
  const auto m = chibi::to_mesh_data(chibi::eigen_mesh(V, F));
  const auto s = chibi::human_template<double>();
  std::cout << "consumer: " << m.vertex_count() << " vertices, " << s.joint_count() << " joints\n";
  return (m.vertex_count() == 3 && s.joint_count() == 17) ? 0 : 1;
}
