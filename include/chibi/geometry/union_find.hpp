#pragma once
/// @file geometry/union_find.hpp
/// @brief chibi's one union-find (disjoint sets over 0..n-1): path halving, the smaller index
/// becomes the root, so a set's root is its smallest member whatever the order of the unions.

#include <algorithm>
#include <cstddef>
#include <numeric>
#include <vector>

namespace chibi::geometry {

/// @brief Disjoint sets over the integers 0..n-1.
class UnionFind {
 public:
  explicit UnionFind(std::size_t n = 0) { reset(n); }

  /// @brief n singleton sets.
  void reset(std::size_t n) {
    parent_.resize(n);
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  std::size_t size() const { return parent_.size(); }

  /// @brief The root of x's set (its smallest member). @pre 0 <= x < size()
  int find(int x) {
    while (parent_[static_cast<std::size_t>(x)] != x) {
      int& p = parent_[static_cast<std::size_t>(x)];
      p = parent_[static_cast<std::size_t>(p)];
      x = p;
    }
    return x;
  }

  /// @brief Joins the sets of a and b. @return true if they were different sets.
  bool unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent_[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    return true;
  }

 private:
  std::vector<int> parent_;
};

}  // namespace chibi::geometry
