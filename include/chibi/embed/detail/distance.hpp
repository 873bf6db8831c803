#pragma once
/// @file embed/detail/distance.hpp
/// @brief Exact Euclidean distance transform of a voxel solid (Felzenszwalb and Huttenlocher 2012,
///        lower envelope of parabolas, separable in x, y, z). Not API.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace chibi::detail {

/// @brief 1D squared distance transform of f (n samples, stride apart) in place.
inline void edt_1d(float* f, int n, std::size_t stride, std::vector<float>& d, std::vector<int>& v,
                   std::vector<float>& z) {
  const float inf = std::numeric_limits<float>::infinity();
  int k = 0;
  int first = -1;
  for (int q = 0; q < n; ++q)
    if (f[std::size_t(q) * stride] < inf) {
      first = q;
      break;
    }
  if (first < 0) return;  // all infinite: stays infinite
  v[0] = first;
  z[0] = -inf;
  z[1] = inf;
  for (int q = first + 1; q < n; ++q) {
    const float fq = f[std::size_t(q) * stride];
    if (fq == inf) continue;
    const auto meet = [&](int p) {
      return ((fq + float(q) * float(q)) - (f[std::size_t(p) * stride] + float(p) * float(p))) / (2.0f * float(q - p));
    };
    float s = meet(v[static_cast<std::size_t>(k)]);
    while (s <= z[static_cast<std::size_t>(k)]) {  // z[0] = -inf stops this at k = 0
      --k;
      s = meet(v[static_cast<std::size_t>(k)]);
    }
    ++k;
    v[static_cast<std::size_t>(k)] = q;
    z[static_cast<std::size_t>(k)] = s;
    z[static_cast<std::size_t>(k) + 1] = inf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[static_cast<std::size_t>(k) + 1] < float(q)) ++k;
    const int p = v[static_cast<std::size_t>(k)];
    d[static_cast<std::size_t>(q)] = float(q - p) * float(q - p) + f[std::size_t(p) * stride];
  }
  for (int q = 0; q < n; ++q) f[std::size_t(q) * stride] = d[static_cast<std::size_t>(q)];
}

/// @brief Distance (in cells) from each solid cell centre to the nearest empty cell centre; 0 on
///        empty cells. Grid of n[0] x n[1] x n[2] cells, x fastest.
inline std::vector<float> distance_transform(const std::vector<std::uint8_t>& solid, const std::array<int, 3>& n) {
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> f(solid.size());
  for (std::size_t i = 0; i < solid.size(); ++i) f[i] = solid[i] ? inf : 0.0f;
  const int m = std::max(n[0], std::max(n[1], n[2]));
  std::vector<float> d(static_cast<std::size_t>(m)), z(static_cast<std::size_t>(m) + 1);
  std::vector<int> v(static_cast<std::size_t>(m));
  const std::size_t sx = 1, sy = std::size_t(n[0]), sz = std::size_t(n[0]) * std::size_t(n[1]);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j) edt_1d(&f[std::size_t(k) * sz + std::size_t(j) * sy], n[0], sx, d, v, z);
  for (int k = 0; k < n[2]; ++k)
    for (int i = 0; i < n[0]; ++i) edt_1d(&f[std::size_t(k) * sz + std::size_t(i)], n[1], sy, d, v, z);
  for (int j = 0; j < n[1]; ++j)
    for (int i = 0; i < n[0]; ++i) edt_1d(&f[std::size_t(j) * sy + std::size_t(i)], n[2], sz, d, v, z);
  for (auto& x : f) x = std::sqrt(x);
  return f;
}

}  // namespace chibi::detail
