// Tests of the software renderer and the preview composer: pixel facts computed independently
// (areas and extents of known shapes at a known scale, camera conventions, fill rule, layout).
#include "support/figures.hpp"
#include "support/fixtures.hpp"

#include "chibi/render/image.hpp"
#include "chibi/render/preview.hpp"
#include "chibi/render/raster.hpp"
#include "chibi/skeleton/templates.hpp"

#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

using chibi::render::Canvas;
using chibi::render::Image;
using chibi::render::Rgb;

namespace {

// chibi_test::icosphere(level) scaled by radius about center, in T.
template <class T>
chibi::MeshData<T> icosphere(T radius, int level, const chibi::Vec3<T>& center = chibi::Vec3<T>::Zero()) {
  const auto unit = chibi_test::icosphere(level);
  chibi::MeshData<T> m;
  m.V.resize(unit.V.rows(), 3);
  for (Eigen::Index i = 0; i < unit.V.rows(); ++i)
    m.V.row(i) = (center + radius * unit.V.row(i).transpose().template cast<T>()).transpose();
  m.F = unit.F;
  return m;
}

// Pixel bounding box and count of pixels satisfying a predicate inside a rectangle.
struct Blob {
  int x0 = std::numeric_limits<int>::max(), y0 = std::numeric_limits<int>::max(), x1 = -1, y1 = -1;
  long count = 0;
  int width() const { return x1 - x0 + 1; }
  int height() const { return y1 - y0 + 1; }
};
template <class Pred>
Blob blob(const Image& img, chibi::render::Rect r, Pred pred) {
  Blob b;
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x)
      if (pred(img.at(x, y))) {
        b.x0 = std::min(b.x0, x);
        b.y0 = std::min(b.y0, y);
        b.x1 = std::max(b.x1, x);
        b.y1 = std::max(b.y1, y);
        ++b.count;
      }
  return b;
}
chibi::render::Rect whole(const Image& img) { return {0, 0, img.width, img.height}; }

// Pixels that show a mesh: anything but background, ground line and separators.
bool shows_mesh(Rgb c) {
  return c != chibi::render::background_color && c != chibi::render::ground_color &&
         c != chibi::render::separator_color;
}

// A camera on the standard view with a chosen scale, showing the world origin at (cx, cy).
chibi::render::Camera camera(chibi::render::View v, double ppu, double cx, double cy) {
  auto c = chibi::render::view_camera(v);
  c.pixels_per_unit = ppu;
  c.cx = cx;
  c.cy = cy;
  return c;
}

std::vector<Rgb> solid(Eigen::Index n, Rgb c) { return std::vector<Rgb>(std::size_t(n), c); }

}  // namespace

TEST_CASE("render: an empty canvas and an empty mesh leave the background") {
  Canvas c(64, 32);
  c.draw_mesh(camera(chibi::render::View::front, 10, 32, 16), chibi::render::prepare_mesh(chibi::MeshData<double>{}),
              {}, c.bounds());
  CHECK(blob(c.image(), whole(c.image()), [](Rgb p) { return p != chibi::render::background_color; }).count == 0);
  CHECK(c.image().rgb.size() == 64 * 32 * 3);
  CHECK(chibi::render::background_color == Rgb{235, 235, 235});
  CHECK_FALSE(c.covered(3, 3));
}

TEST_CASE_TEMPLATE("render: a sphere of radius r covers pi r^2 pixels with the expected bounding box", T, float,
                   double) {
  // radius 1 at 100 pixels per unit, centred at pixel coordinates (200, 150): the silhouette is the
  // disc of radius 100 px; pixel x is inside when its centre x + 0.5 is, so columns 100..299.
  const auto mesh = icosphere<T>(T(1), 4);
  const auto rm = chibi::render::prepare_mesh(mesh);
  for (auto view : {chibi::render::View::front, chibi::render::View::side})
    for (auto shading : {chibi::render::Shading::smooth, chibi::render::Shading::flat}) {
      Canvas c(400, 300);
      chibi::render::MeshStyle st;
      st.shading = shading;
      c.draw_mesh(camera(view, 100, 200, 150), rm, st, c.bounds());
      long covered = 0;
      for (int y = 0; y < 300; ++y)
        for (int x = 0; x < 400; ++x) covered += c.covered(x, y) ? 1 : 0;
      const double disc = M_PI * 100.0 * 100.0;
      CHECK(std::abs(covered - disc) < 0.02 * disc);
      const Blob b = blob(c.image(), whole(c.image()), [](Rgb p) { return p != chibi::render::background_color; });
      CHECK(b.count == covered);  // mesh colours never equal the background
      CHECK(std::abs(b.x0 - 100) <= 1);
      CHECK(std::abs(b.x1 - 299) <= 1);
      CHECK(std::abs(b.y0 - 50) <= 1);
      CHECK(std::abs(b.y1 - 249) <= 1);
      // watertight: every pixel well inside the silhouette is covered (no cracks between triangles)
      long holes = 0;
      for (int y = 0; y < 300; ++y)
        for (int x = 0; x < 400; ++x) {
          const double dx = x + 0.5 - 200, dy = y + 0.5 - 150;
          if (dx * dx + dy * dy < 97.0 * 97.0 && !c.covered(x, y)) ++holes;
        }
      CHECK(holes == 0);
      // corners are background
      CHECK(c.image().at(0, 0) == chibi::render::background_color);
      CHECK(c.image().at(399, 299) == chibi::render::background_color);
    }
}

TEST_CASE("render: the fill rule covers each pixel of a split square exactly once") {
  // a square whose edges pass through pixel centres: [10.5, 20.5]^2 in pixel coordinates. The
  // top-left rule keeps pixel centres on the left and top edges and drops the right and bottom
  // ones, so exactly the 10 x 10 pixels 10..19 are covered, whichever diagonal splits it.
  for (int diag = 0; diag < 2; ++diag) {
    chibi::MeshData<double> m;
    m.V.resize(4, 3);
    // world (x, y) -> pixel (x, -y) with scale 1 and centre 0
    m.V << 10.5, -10.5, 0, 20.5, -10.5, 0, 20.5, -20.5, 0, 10.5, -20.5, 0;
    m.F.resize(2, 3);
    if (diag == 0)
      m.F << 0, 3, 2, 0, 2, 1;
    else
      m.F << 0, 3, 1, 1, 3, 2;
    Canvas c(32, 32);
    chibi::render::Camera cam = chibi::render::view_camera(chibi::render::View::front);
    c.draw_mesh(cam, chibi::render::prepare_mesh(m), {}, c.bounds());
    long n = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const bool in = x >= 10 && x <= 19 && y >= 10 && y <= 19;
        CHECK(c.covered(x, y) == in);
        n += c.covered(x, y) ? 1 : 0;
      }
    CHECK(n == 100);
  }
}

TEST_CASE("render: camera conventions of the front and side views") {
  using chibi::render::View;
  const Rgb red{255, 0, 0}, blue{0, 0, 255};
  auto is_red = [](Rgb p) { return p.r > 0 && p.g == 0 && p.b == 0; };
  auto is_blue = [](Rgb p) { return p.b > 0 && p.r == 0 && p.g == 0; };
  SUBCASE("basis") {
    for (auto v : {View::front, View::side}) {
      const auto c = chibi::render::view_camera(v);
      CHECK(c.right.dot(c.up) == doctest::Approx(0));
      CHECK((c.right.cross(c.up) - c.toward).norm() < 1e-12);
    }
    const auto f = chibi::render::view_camera(View::front), s = chibi::render::view_camera(View::side);
    CHECK((f.toward - Eigen::Vector3d(0, 0, 1)).norm() < 1e-12);  // looks along -Z
    CHECK((f.right - Eigen::Vector3d(1, 0, 0)).norm() < 1e-12);   // the character's left (+X) is on screen right
    CHECK((s.toward - Eigen::Vector3d(1, 0, 0)).norm() < 1e-12);  // from +X, looking along -X
    CHECK((s.right - Eigen::Vector3d(0, 0, -1)).norm() < 1e-12);  // the character faces screen left
    // other axes: Z up, facing -Y
    const auto z = chibi::render::view_camera(View::front, {0, 0, 1}, {0, -1, 0.2});
    CHECK((z.up - Eigen::Vector3d(0, 0, 1)).norm() < 1e-12);
    CHECK((z.toward - Eigen::Vector3d(0, -1, 0)).norm() < 1e-12);
  }
  SUBCASE("positions and occlusion") {
    // a red sphere at +X+Z (near the viewer of the front view) and a blue one at -Z, overlapping in front
    auto a = icosphere<double>(0.5, 3, {0.3, 0, 0.8});
    auto b = icosphere<double>(0.5, 3, {0.0, 0, -0.8});
    Canvas front(300, 200), side(300, 200);
    const auto cf = camera(View::front, 100, 150, 100), cs = camera(View::side, 100, 150, 100);
    for (auto* c : {&front, &side}) {
      const auto& cam = c == &front ? cf : cs;
      c->draw_mesh(cam, chibi::render::prepare_mesh(a, solid(a.V.rows(), red)), {}, c->bounds());
      c->draw_mesh(cam, chibi::render::prepare_mesh(b, solid(b.V.rows(), blue)), {}, c->bounds());
    }
    const Blob fr = blob(front.image(), whole(front.image()), is_red);
    const Blob fb = blob(front.image(), whole(front.image()), is_blue);
    // front: red centred at x = 150 + 30 px, nearer, so it hides the blue disc where they overlap
    CHECK((fr.x0 + fr.x1 + 1) / 2.0 == doctest::Approx(180).epsilon(0.01));
    CHECK(fr.count > 0.95 * M_PI * 50 * 50);
    CHECK(front.image().at(160, 100).r > 0);
    CHECK(front.image().at(160, 100).b == 0);
    CHECK(fb.count < 0.5 * M_PI * 50 * 50);
    CHECK(fb.x0 < fr.x0);  // blue is centred at 150, left of red
    // side (from +X): +Z is on the left: red centred at x = 150 - 80 px, blue at 150 + 80 px
    const Blob sr = blob(side.image(), whole(side.image()), is_red);
    const Blob sb = blob(side.image(), whole(side.image()), is_blue);
    CHECK((sr.x0 + sr.x1 + 1) / 2.0 == doctest::Approx(70).epsilon(0.01));
    CHECK((sb.x0 + sb.x1 + 1) / 2.0 == doctest::Approx(230).epsilon(0.01));
    CHECK(sb.count > 0.95 * M_PI * 50 * 50);
    CHECK(sr.count > 0.95 * M_PI * 50 * 50);
    // the character's left (+X) is nearer in the side view: a sphere at +X hides one at -X
    Canvas lr(200, 200);
    const auto l = icosphere<double>(0.5, 3, {0.8, 0, 0.2}), r = icosphere<double>(0.5, 3, {-0.8, 0, 0});
    lr.draw_mesh(camera(View::side, 100, 100, 100), chibi::render::prepare_mesh(r, solid(r.V.rows(), blue)), {},
                 lr.bounds());
    lr.draw_mesh(camera(View::side, 100, 100, 100), chibi::render::prepare_mesh(l, solid(l.V.rows(), red)), {},
                 lr.bounds());
    CHECK(blob(lr.image(), whole(lr.image()), is_red).count > 0.95 * M_PI * 50 * 50);
    CHECK(lr.image().at(100, 100).b == 0);
  }
  SUBCASE("bad axes throw") {
    CHECK_THROWS_AS(chibi::render::view_camera(View::front, {0, 1, 0}, {0, 2, 0}), chibi::InvalidInput);
    CHECK_THROWS_AS(chibi::render::view_camera(View::side, {0, 0, 0}, {0, 0, 1}), chibi::InvalidInput);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(chibi::render::view_camera(View::side, {0, nan, 0}, {0, 0, 1}), chibi::InvalidInput);
  }
}

TEST_CASE("render: the key light comes from the upper left, both sides of open meshes are lit") {
  const auto rm = chibi::render::prepare_mesh(icosphere<double>(1.0, 4));
  Canvas c(200, 200);
  c.draw_mesh(camera(chibi::render::View::front, 80, 100, 100), rm, {}, c.bounds());
  auto lum = [&](int x, int y) {
    const Rgb p = c.image().at(x, y);
    return p.r + p.g + p.b;
  };
  CHECK(lum(60, 60) > lum(140, 140) + 60);  // upper left brighter than lower right
  // a single triangle seen from behind is shaded like its front (two-sided lighting)
  chibi::MeshData<double> t;
  t.V.resize(3, 3);
  t.V << -1, -1, 0, 1, -1, 0, 0, 1, 0;
  t.F.resize(1, 3);
  t.F << 0, 1, 2;
  chibi::MeshData<double> back = t;
  back.F << 0, 2, 1;
  for (auto sh : {chibi::render::Shading::smooth, chibi::render::Shading::flat}) {
    chibi::render::MeshStyle st;
    st.shading = sh;
    Canvas a(100, 100), b(100, 100);
    a.draw_mesh(camera(chibi::render::View::front, 40, 50, 50), chibi::render::prepare_mesh(t), st, a.bounds());
    b.draw_mesh(camera(chibi::render::View::front, 40, 50, 50), chibi::render::prepare_mesh(back), st, b.bounds());
    CHECK(a.image() == b.image());
    CHECK(a.image().at(50, 50) != chibi::render::background_color);
    // flat and smooth shading of a planar triangle are one colour
    CHECK(a.image().at(50, 50) == a.image().at(40, 70));
  }
}

TEST_CASE("render: outline marks the silhouette inside the shape and depth jumps") {
  const auto rm = chibi::render::prepare_mesh(icosphere<double>(1.0, 4));
  Canvas c(240, 240);
  c.draw_mesh(camera(chibi::render::View::front, 100, 120, 120), rm, {}, c.bounds());
  const long before =
      blob(c.image(), whole(c.image()), [](Rgb p) { return p != chibi::render::background_color; }).count;
  c.draw_outline(chibi::render::outline_color, 10.0, 1, c.bounds());  // a large threshold: silhouettes only
  const Blob o = blob(c.image(), whole(c.image()), [](Rgb p) { return p == chibi::render::outline_color; });
  const long after =
      blob(c.image(), whole(c.image()), [](Rgb p) { return p != chibi::render::background_color; }).count;
  CHECK(after == before);  // drawn inside the silhouette
  // the pixels of a digital disc with an empty 4-neighbour form an 8-connected ring, one pixel
  // per step of the larger coordinate: 8 octants of r / sqrt(2) steps, 4 sqrt(2) r in all
  CHECK(std::abs(o.count - 4 * std::sqrt(2.0) * 100) < 0.03 * 4 * std::sqrt(2.0) * 100);
  CHECK(std::abs(o.x0 - 20) <= 1);
  CHECK(std::abs(o.x1 - 219) <= 1);
  CHECK(c.image().at(120, 120) != chibi::render::outline_color);
  // a small sphere in front of a big one: its rim is outlined where the big one is behind it
  auto big = icosphere<double>(1.0, 3), small = icosphere<double>(0.3, 3, {0, 0, 1.5});
  Canvas d(240, 240);
  const auto cam = camera(chibi::render::View::front, 100, 120, 120);
  d.draw_mesh(cam, chibi::render::prepare_mesh(big), {}, d.bounds());
  d.draw_mesh(cam, chibi::render::prepare_mesh(small), {}, d.bounds());
  d.draw_outline(chibi::render::outline_color, 0.5, 1, d.bounds());
  CHECK(d.image().at(120 + 29, 120) == chibi::render::outline_color);  // rim of the small sphere (30 px)
  CHECK(d.image().at(120 + 31, 120) != chibi::render::outline_color);  // the big sphere just outside
  CHECK(d.image().at(120, 120) != chibi::render::outline_color);
}

TEST_CASE("render: overlays: bones in label colours, joints, depth-tested segments") {
  const auto rm = chibi::render::prepare_mesh(icosphere<double>(1.0, 3));
  const auto cam = camera(chibi::render::View::front, 80, 100, 100);
  chibi::Skeleton<double> s;
  s.add("root", {0, -0.8, 0}, -1, chibi::BoneLabel::other);
  s.add("top", {0, 0.8, 0}, 0, chibi::BoneLabel::head);
  s.add("hand", {0.8, 0, 0}, 0, chibi::BoneLabel::hand);
  Canvas c(200, 200);
  c.draw_mesh(cam, rm, {}, c.bounds());
  const Rgb head = chibi::render::label_color(chibi::BoneLabel::head);
  const Rgb hand = chibi::render::label_color(chibi::BoneLabel::hand);
  CHECK(blob(c.image(), whole(c.image()), [&](Rgb p) { return p == head; }).count == 0);
  chibi::render::SkeletonStyle st;
  st.bone_width = 5;
  c.draw_skeleton(cam, s, st, c.bounds());
  // the head bone runs from (100, 164) to (100, 36), drawn on top of the sphere, 5 px wide;
  // the joints' dots cover its ends
  const Blob hb = blob(c.image(), whole(c.image()), [&](Rgb p) { return p == head; });
  CHECK(hb.count > 4 * 100);  // 4 columns fully covered (centres within 2 px), 128 px long
  CHECK(hb.count < 5 * 130);
  CHECK(hb.x0 >= 97);
  CHECK(hb.x1 <= 102);
  CHECK(blob(c.image(), whole(c.image()), [&](Rgb p) { return p == hand; }).count > 4 * 40);
  CHECK(c.image().at(100, 36) == chibi::render::joint_color);  // a joint dot
  // the label colours are distinct
  std::set<std::tuple<int, int, int>> colours;
  for (auto l : {chibi::BoneLabel::head, chibi::BoneLabel::neck, chibi::BoneLabel::body, chibi::BoneLabel::shoulder,
                 chibi::BoneLabel::hand, chibi::BoneLabel::feet, chibi::BoneLabel::other}) {
    const Rgb k = chibi::render::label_color(l);
    colours.insert({k.r, k.g, k.b});
  }
  CHECK(colours.size() == 7);
  // a segment behind the sphere is hidden with a depth test, shown on top without
  Canvas d(200, 200);
  d.draw_mesh(cam, rm, {}, d.bounds());
  const Rgb green{0, 255, 0};
  d.draw_segment(cam, {-0.5, 0, -2}, {0.5, 0, -2}, green, 3, d.bounds(), 0.01);
  CHECK(blob(d.image(), whole(d.image()), [&](Rgb p) { return p == green; }).count == 0);
  d.draw_segment(cam, {-0.5, 0, 2}, {0.5, 0, 2}, green, 3, d.bounds(), 0.01);
  CHECK(blob(d.image(), whole(d.image()), [&](Rgb p) { return p == green; }).count > 120);
  // bad skeletons throw
  auto bad = s;
  bad.joints[1].position.x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(c.draw_skeleton(cam, bad, st, c.bounds()), chibi::InvalidInput);
  bad = s;
  bad.joints[2].parent = 7;
  try {
    c.draw_skeleton(cam, bad, st, c.bounds());
    FAIL("no throw");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::invalid_skeleton);
    CHECK(std::string(e.what()).find("joint 2 'hand' has parent 7") != std::string::npos);
  }
}

TEST_CASE("render: weight colour map") {
  using chibi::render::weight_color;
  const Rgb lo = weight_color(0), hi = weight_color(1), mid = weight_color(0.5);
  CHECK(lo.b > lo.r + 50);   // cold
  CHECK(hi.r > hi.b + 100);  // hot
  CHECK(mid.g > mid.r);
  CHECK(mid.g > mid.b);
  CHECK(weight_color(-3) == lo);
  CHECK(weight_color(7) == hi);
  CHECK(weight_color(std::numeric_limits<double>::quiet_NaN()) == Rgb{0, 0, 0});
  // continuous: a step of 0.01 changes no channel by more than 10
  for (int i = 0; i < 100; ++i) {
    const Rgb a = weight_color(i / 100.0), b = weight_color((i + 1) / 100.0);
    CHECK(std::abs(int(a.r) - int(b.r)) <= 10);
    CHECK(std::abs(int(a.g) - int(b.g)) <= 10);
    CHECK(std::abs(int(a.b) - int(b.b)) <= 10);
  }
  CHECK(weight_color(0.25) != weight_color(0.75));
  Eigen::VectorXd w(3);
  w << 0, 0.5, 1;
  const auto cs = chibi::render::weight_colors(w);
  REQUIRE(cs.size() == 3);
  CHECK(cs[1] == mid);
}

TEST_CASE("render: per-vertex colours replace the material colour") {
  auto m = icosphere<double>(1.0, 3);
  std::vector<Rgb> col(std::size_t(m.V.rows()));
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) col[std::size_t(i)] = m.V(i, 0) > 0 ? Rgb{255, 0, 0} : Rgb{0, 0, 255};
  Canvas c(200, 200);
  c.draw_mesh(camera(chibi::render::View::front, 80, 100, 100), chibi::render::prepare_mesh(m, col), {}, c.bounds());
  const Rgb right = c.image().at(160, 100), left = c.image().at(40, 100);
  CHECK(right.r > 0);
  CHECK(right.g == 0);
  CHECK(right.b == 0);
  CHECK(left.b > 0);
  CHECK(left.r == 0);
  CHECK_THROWS_AS(chibi::render::prepare_mesh(m, std::vector<Rgb>(5)), chibi::InvalidInput);
}

TEST_CASE("render: invalid meshes throw with the element named") {
  auto m = icosphere<double>(1.0, 1);
  m.V(5, 1) = std::numeric_limits<double>::quiet_NaN();
  try {
    chibi::render::prepare_mesh(m);
    FAIL("no throw");
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::invalid_mesh);
    CHECK(std::string(e.what()).find("vertex 5") != std::string::npos);
  }
  auto n = icosphere<double>(1.0, 1);
  n.F(3, 2) = int(n.V.rows());
  CHECK_THROWS_AS(chibi::render::prepare_mesh(n), chibi::InvalidInput);
  n.F(3, 2) = -1;
  CHECK_THROWS_AS(chibi::render::prepare_mesh(n), chibi::InvalidInput);
  // zero-area triangles are skipped without harm
  chibi::MeshData<double> d;
  d.V.resize(3, 3);
  d.V << 0, 0, 0, 1, 1, 1, 2, 2, 2;
  d.F.resize(2, 3);
  d.F << 0, 1, 2, 0, 0, 0;
  Canvas c(50, 50);
  c.draw_mesh(camera(chibi::render::View::front, 10, 25, 25), chibi::render::prepare_mesh(d), {}, c.bounds());
  CHECK(blob(c.image(), whole(c.image()), [](Rgb p) { return p != chibi::render::background_color; }).count == 0);
  // a vertex far outside the image: its triangles are skipped, the rest is drawn
  auto far = icosphere<double>(1.0, 2);
  far.V(0, 0) = 1e12;
  Canvas e(100, 100);
  e.draw_mesh(camera(chibi::render::View::front, 40, 50, 50), chibi::render::prepare_mesh(far), {}, e.bounds());
  CHECK(e.covered(50, 50));
}

TEST_CASE("preview: layout, one scale for every panel, feet on one ground line") {
  using chibi::render::View;
  // spheres of radius 1 and 2 resting on y = 0
  std::vector<chibi::render::PreviewItem> items = {chibi::render::preview_item(icosphere<double>(1.0, 4, {0, 1, 0})),
                                                   chibi::render::preview_item(icosphere<float>(2.0f, 4, {0, 2, 0}))};
  chibi::render::PreviewOptions opt;
  const auto L = chibi::render::preview_layout(items, opt);
  CHECK(L.width == 1024);
  CHECK(L.height == 512);
  REQUIRE(L.panels.size() == 4);
  // panels 256 x 512 with a 16 px margin: the diameter-4 sphere must fit 224 px across
  CHECK(L.pixels_per_unit == doctest::Approx(224.0 / 4.0));
  const Image img = chibi::render::preview(items, opt);
  CHECK(img.width == 1024);
  CHECK(img.height == 512);
  for (const auto& c :
       {std::make_pair(0, 0), std::make_pair(1023, 0), std::make_pair(0, 511), std::make_pair(1023, 511)})
    CHECK(img.at(c.first, c.second) == chibi::render::background_color);
  for (const auto& p : L.panels) {
    CHECK(p.rect.width == 256);
    CHECK(p.rect.height == 512);
    CHECK(p.view == (p.rect.x % 512 == 0 ? View::front : View::side));
    const Blob b = blob(img, p.rect, shows_mesh);
    const double diameter = (p.item == 0 ? 2.0 : 4.0) * L.pixels_per_unit;  // 112 or 224 px
    CHECK(b.count > 0.9 * M_PI * diameter * diameter / 4);
    CHECK(std::abs(b.width() - diameter) <= 2);
    CHECK(std::abs(b.height() - diameter) <= 2);
    CHECK(std::abs(b.y1 - (512 - 16 - 1)) <= 1);  // bottoms on the ground line 16 px above the bottom
    CHECK(std::abs((b.x0 + b.x1 + 1) / 2.0 - (p.rect.x + 128)) <= 1.5);  // centred in the panel
  }
  // a separator between the two items, none inside an item
  CHECK(img.at(511, 100) == chibi::render::separator_color);
  CHECK(img.at(255, 100) == chibi::render::background_color);
}

TEST_CASE("preview: other sizes, grids and axes") {
  // a box elongated along Z, seen with Z up: taller than wide in both views
  chibi::MeshData<double> box = icosphere<double>(1.0, 2);
  box.V.col(2) = box.V.col(2) * 3.0;
  std::vector<chibi::render::PreviewItem> items(3, chibi::render::preview_item(box));
  chibi::render::PreviewOptions opt;
  opt.up = {0, 0, 1};
  opt.front = {0, -1, 0};
  opt.columns = 2;
  opt.supersample = 1;
  const auto L = chibi::render::preview_layout(items, opt);
  CHECK(L.width == 1024);
  CHECK(L.height == 1024);
  CHECK(L.rows == 2);
  REQUIRE(L.panels.size() == 6);
  CHECK(L.panels[4].rect.y == 512);
  CHECK(L.panels[4].rect.x == 0);
  const Image img = chibi::render::preview(items, opt);
  for (const auto& p : L.panels) {
    const Blob b = blob(img, p.rect, shows_mesh);
    CHECK(b.height() > 2.5 * b.width());
    CHECK(std::abs(b.height() - 6 * L.pixels_per_unit) <= 2);
  }
  // the unused fourth slot stays background
  CHECK(blob(img, {512, 512, 512, 512}, shows_mesh).count == 0);
  opt.width = 300;
  opt.height = 200;
  opt.columns = 0;
  CHECK(chibi::render::preview(items, opt).width == 300);
}

TEST_CASE("preview: skeletons, weights and marked vertices show; output is deterministic") {
  const auto skel = chibi::human_template<double>();
  const auto body = chibi_test::tube_figure(skel, 0.03);
  auto before = chibi::render::preview_item(body, skel);
  auto after = chibi::render::preview_item(body);
  std::vector<double> w(std::size_t(body.V.rows()));
  for (Eigen::Index i = 0; i < body.V.rows(); ++i) w[std::size_t(i)] = body.V(i, 1);
  after.colors = chibi::render::weight_colors(Eigen::Map<Eigen::VectorXd>(w.data(), body.V.rows()));
  after.marked = {0, 1, 2, 3};
  const auto img = chibi::render::preview({before, after});
  const auto again = chibi::render::preview({before, after});
  CHECK(img == again);  // byte-identical
  const auto L = chibi::render::preview_layout({before, after}, {});
  const Rgb head = chibi::render::label_color(chibi::BoneLabel::head);
  const Rgb feet = chibi::render::label_color(chibi::BoneLabel::feet);
  for (int k = 0; k < 2; ++k) {
    CHECK(blob(img, L.panels[std::size_t(k)].rect, [&](Rgb p) { return p == head; }).count > 10);
    CHECK(blob(img, L.panels[std::size_t(k)].rect, [&](Rgb p) { return p == feet; }).count > 10);
    CHECK(blob(img, L.panels[std::size_t(k + 2)].rect, [&](Rgb p) { return p == head; }).count == 0);
  }
  // weights: the top (head) is hot, the feet cold, in the after item's front view
  const Blob a = blob(img, L.panels[2].rect, shows_mesh);
  const Rgb top = img.at((a.x0 + a.x1) / 2, a.y0 + 6);
  CHECK(top.r > top.b);
  const Blob cold = blob(img, {L.panels[2].rect.x, a.y1 - 30, 256, 30}, [](Rgb p) { return p.b > p.r + 20; });
  CHECK(cold.count > 50);
  // marked vertices get their colour (vertices 0..3 lie on the pelvis-spine tube, seen in front)
  const Rgb mk = chibi::render::marked_color;
  auto near_marked = [&](Rgb p) {
    return std::abs(p.r - mk.r) < 40 && std::abs(p.g - mk.g) < 40 && std::abs(p.b - mk.b) < 40;
  };
  CHECK(blob(img, L.panels[2].rect, near_marked).count > 0);
  CHECK(blob(img, L.panels[0].rect, near_marked).count == 0);
  // without the overlay the same mesh differs only where overlays were
  const auto plain = chibi::render::preview({chibi::render::preview_item(body), after});
  CHECK(plain != img);
}

TEST_CASE("preview: degenerate input throws chibi::Error naming the item") {
  chibi::render::PreviewOptions opt;
  CHECK_THROWS_AS(chibi::render::preview({}, opt), chibi::InvalidInput);
  auto good = chibi::render::preview_item(icosphere<double>(1.0, 1));
  auto expect = [&](const std::vector<chibi::render::PreviewItem>& items, chibi::ErrorCode code,
                    const std::string& part, const chibi::render::PreviewOptions& o) {
    try {
      chibi::render::preview(items, o);
      FAIL("no throw for " << part);
    } catch (const chibi::Error& e) {
      CHECK(e.code() == code);
      CHECK_MESSAGE(std::string(e.what()).find(part) != std::string::npos, e.what());
    }
  };
  chibi::render::PreviewItem empty;
  expect({good, empty}, chibi::ErrorCode::invalid_mesh, "item 1 has an empty mesh", opt);
  auto nan = good;
  nan.mesh.V(4, 2) = std::numeric_limits<double>::infinity();
  expect({nan}, chibi::ErrorCode::invalid_mesh, "item 0: vertex 4 has a non-finite coordinate", opt);
  auto idx = good;
  idx.mesh.F(2, 1) = 1000;
  expect({good, idx}, chibi::ErrorCode::invalid_mesh, "item 1: face 2 corner 1 references vertex 1000", opt);
  auto col = good;
  col.colors.resize(3);
  expect({col}, chibi::ErrorCode::invalid_argument, "item 0 has 3 vertex colours", opt);
  auto mk = good;
  mk.marked = {-1};
  expect({mk}, chibi::ErrorCode::invalid_argument, "marked vertex -1", opt);
  auto sk = good;
  sk.skeleton = chibi::human_template<double>();
  sk.skeleton->joints[3].position.y() = std::numeric_limits<double>::quiet_NaN();
  expect({sk}, chibi::ErrorCode::invalid_skeleton, "joint 3 'neck' has a non-finite position", opt);
  auto small = opt;
  small.width = 40;
  small.height = 30;
  expect({good}, chibi::ErrorCode::invalid_argument, "leave no room", small);
  auto ss = opt;
  ss.supersample = 0;
  expect({good}, chibi::ErrorCode::invalid_argument, "supersample 0", ss);
  CHECK_THROWS_AS(Image(-1, 5), chibi::InvalidInput);
  CHECK_THROWS_AS(chibi::render::preview_item(Eigen::MatrixXd(3, 2), Eigen::MatrixXi(1, 3)), chibi::InvalidInput);
}

TEST_CASE("render: downsample averages blocks") {
  Image a(4, 2, Rgb{0, 0, 0});
  a.set(0, 0, {255, 255, 255});
  a.set(1, 0, {255, 255, 255});
  a.set(2, 1, {100, 0, 40});
  const Image b = chibi::render::downsample(a, 2);
  REQUIRE(b.width == 2);
  REQUIRE(b.height == 1);
  CHECK(b.at(0, 0) == Rgb{128, 128, 128});  // (255 + 255 + 0 + 0) / 4 = 127.5, rounded
  CHECK(b.at(1, 0) == Rgb{25, 0, 10});
  CHECK(chibi::render::downsample(a, 1) == a);
  CHECK_THROWS_AS(chibi::render::downsample(a, 0), chibi::InvalidInput);
}
