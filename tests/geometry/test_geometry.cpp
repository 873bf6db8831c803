// The shared primitives: union-find, the parallel-for and its thread policy, segment distance,
// winding numbers.
#include "support/fixtures.hpp"

#include <chibi/geometry/parallel.hpp>
#include <chibi/geometry/segment.hpp>
#include <chibi/geometry/union_find.hpp>
#include <chibi/geometry/winding.hpp>

#include <atomic>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

using namespace chibi;

TEST_CASE("union-find: sets match a brute-force labelling, roots are the smallest member") {
  std::mt19937 rng(7);
  const int n = 200;
  geometry::UnionFind sets(n);
  std::vector<int> label(n);
  std::iota(label.begin(), label.end(), 0);
  for (int k = 0; k < 150; ++k) {
    const int a = int(rng() % n), b = int(rng() % n);
    const bool fresh = label[std::size_t(a)] != label[std::size_t(b)];
    CHECK(sets.unite(a, b) == fresh);
    const int from = std::max(label[std::size_t(a)], label[std::size_t(b)]),
              to = std::min(label[std::size_t(a)], label[std::size_t(b)]);
    for (auto& l : label)
      if (l == from) l = to;
  }
  for (int i = 0; i < n; ++i) CHECK(sets.find(i) == label[std::size_t(i)]);
  sets.reset(3);
  CHECK(sets.size() == 3);
  CHECK(sets.find(2) == 2);
}

TEST_CASE("parallel_chunks: fixed chunks, the same sums on 1 to 4 threads, every index once") {
  const std::ptrdiff_t n = 100003;
  std::vector<double> x(static_cast<std::size_t>(n));
  for (std::ptrdiff_t i = 0; i < n; ++i) x[std::size_t(i)] = 1.0 / double(i + 1);
  std::vector<double> first;
  for (int threads = 1; threads <= 4; ++threads) {
    std::vector<double> part(16, 0.0);
    std::vector<std::atomic<int>> seen(static_cast<std::size_t>(n));
    geometry::parallel_chunks(
        n, 16,
        [&](int c, std::ptrdiff_t b, std::ptrdiff_t e) {
          for (std::ptrdiff_t i = b; i < e; ++i) {
            part[std::size_t(c)] += x[std::size_t(i)];
            ++seen[std::size_t(i)];
          }
        },
        0, threads);
    for (const auto& s : seen) REQUIRE(s == 1);
    if (first.empty())
      first = part;
    else
      CHECK(part == first);  // bit for bit
  }
}

TEST_CASE("parallel_chunks rethrows the first exception; the thread policy follows set_thread_count") {
  CHECK_THROWS_AS(geometry::parallel_chunks(
                      1000, 8,
                      [](int c, std::ptrdiff_t, std::ptrdiff_t) {
                        if (c == 5) throw std::runtime_error("chunk 5");
                      },
                      0, 2),
                  std::runtime_error);
  CHECK(thread_count(3) == 3);
  set_thread_count(1);
  CHECK(thread_count() == 1);
  set_thread_count(0);
  CHECK(thread_count() >= 1);
  std::ptrdiff_t covered = 0;
  geometry::parallel_blocks(10, [&](std::ptrdiff_t b, std::ptrdiff_t e) { covered += e - b; });  // small: one call
  CHECK(covered == 10);
}

TEST_CASE("closest point on a segment: interior, both ends, a degenerate segment") {
  const Vec3<double> a(0, 0, 0), b(2, 0, 0);
  auto s = geometry::closest_point_on_segment<double>(Vec3<double>(1, 1, 0), a, b);
  CHECK(s.t == doctest::Approx(0.5));
  CHECK(s.squared_distance == doctest::Approx(1.0));
  s = geometry::closest_point_on_segment<double>(Vec3<double>(-1, 0, 0), a, b);
  CHECK(s.t == 0.0);
  CHECK((s.point - a).norm() == 0.0);
  s = geometry::closest_point_on_segment<double>(Vec3<double>(5, 0, 0), a, b);
  CHECK(s.t == 1.0);
  s = geometry::closest_point_on_segment<double>(Vec3<double>(0, 3, 0), a, a);
  CHECK(s.squared_distance == doctest::Approx(9.0));
}

TEST_CASE("winding number of a closed tetrahedron: 1 inside, 0 outside") {
  const std::vector<Eigen::Vector3d> V = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::vector<std::array<int, 3>> F = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  CHECK(geometry::winding_number_exact(V, F, Eigen::Vector3d(0.1, 0.1, 0.1)) == doctest::Approx(1.0));
  CHECK(geometry::winding_number_exact(V, F, Eigen::Vector3d(2, 2, 2)) == doctest::Approx(0.0).epsilon(1e-9));
}
