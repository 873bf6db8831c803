#pragma once
// A user's own energy term for the tests: w * |x_v - target|^2 (pulls one vertex toward a point).
#include <chibi/energy/builder.hpp>

namespace chibi_test {

struct PullVertex : chibi::EnergyTerm<double> {
  int v;
  chibi::Vec3<double> target;
  PullVertex(int v_, chibi::Vec3<double> t) : v(v_), target(t) {}
  void add_matrix(double w, std::vector<Eigen::Triplet<double>>& t) const override { t.emplace_back(v, v, w); }
  void add_rhs(double w, chibi::Positions<double>& b) const override { b.row(v) += w * target.transpose(); }
  double energy(const chibi::Positions<double>& X) const override {
    return (X.row(v).transpose() - target).squaredNorm();
  }
};

}  // namespace chibi_test
