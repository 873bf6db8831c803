// PreviewOptions::fit_content: panel widths follow the content, one scale for all panels.
#include "support/fixtures.hpp"

#include <chibi/render/preview.hpp>

using namespace chibi;

namespace {
// a flat wide box: 4 wide (x), 1 tall (y), 0.5 deep (z); like a T-pose seen from the front
MeshData<double> box(double sx, double sy, double sz, double x0 = 0) {
  MeshData<double> m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << x0 + sx * ((i & 1) ? 0.5 : -0.5), sy * ((i & 2) ? 1 : 0), sz * ((i & 4) ? 0.5 : -0.5);
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  return m;
}
int covered_width(const render::Image& img, const render::Rect& r) {
  int lo = r.x + r.width, hi = -1;
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x + 3; x < r.x + r.width - 3; ++x) {  // off the separators
      const auto c = img.at(x, y);
      if (c.r < 200 || c.g < 200) {
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }  // shaded mesh pixels are darker
    }
  return hi >= lo ? hi - lo + 1 : 0;
}
}  // namespace

TEST_CASE("fit_content gives wide content more room and keeps one scale") {
  const auto wide = box(4, 1, 0.5), wide2 = box(4, 1, 0.5);
  std::vector<render::PreviewItem> items{render::preview_item(wide), render::preview_item(wide2)};
  render::PreviewOptions uniform, fit;
  uniform.width = fit.width = 1000;
  uniform.height = fit.height = 300;
  uniform.ground_line = fit.ground_line = false;
  uniform.outline = fit.outline = false;
  fit.fit_content = true;
  const auto Lu = render::preview_layout(items, uniform), Lf = render::preview_layout(items, fit);
  CHECK(Lf.pixels_per_unit > 1.5 * Lu.pixels_per_unit);
  // panels tile the width without overlap, front panels wider than side panels
  int x = 0;
  for (const auto& p : Lf.panels) {
    CHECK(p.rect.x == x);
    x += p.rect.width;
  }
  CHECK(x == fit.width);
  CHECK(Lf.panels[0].rect.width > 3 * Lf.panels[1].rect.width);
  // front view of a 4-unit box is 4 * scale pixels wide, side view of 0.5 units 0.5 * scale
  const auto img = render::preview(items, fit);
  CHECK(covered_width(img, Lf.panels[0].rect) == doctest::Approx(4 * Lf.pixels_per_unit).epsilon(0.03));
  CHECK(covered_width(img, Lf.panels[1].rect) == doctest::Approx(0.5 * Lf.pixels_per_unit).epsilon(0.1));
  CHECK(std::abs(covered_width(img, Lf.panels[2].rect) - covered_width(img, Lf.panels[0].rect)) <= 1);
  // still deterministic
  CHECK(render::preview(items, fit) == img);
}
