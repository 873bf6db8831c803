// chibi-quality: the quality harness. Runs every character of ../shared/data/meshes (with the
// hand-made head ground truth of heads.json) and both built-in samples at rho_H 2, 2.5 and 3.5 and
// measures the OUTPUT MESH, not the skeleton:
//   head    the head region's size (RMS distance of its vertices from their centroid), output / input
//   ratio   the mesh head ratio: extent along up / the head region's extent along up (bipeds);
//           extent along the front axis / the head region's extent along it (quadrupeds)
//   flip    the fraction of faces whose normal turned around
//   str3    the fraction of edges stretched more than 3x
//   loose   pieces (connected components but the largest) that left the part they belong to:
//           each piece vertex is paired with its nearest vertex of the rest of the input, and the
//           median pair distance in the output exceeds twice the input's plus 2% of the height
//   res     the same character subdivided once (midpoint), same skeleton: mean / max distance of
//           the original vertices, in % of the height (at rho_H 2.5)
//   detail  how much detail is left: a surface's roughness is the area-weighted RMS distance of its
//           vertices to the surface low-passed with a length of 1% of its own bounding-box diagonal
//           (chibi/mesh/low_pass.hpp: bumps under about 6% of the size), over that diagonal; the
//           column is the output's roughness over the input's (at rho_H 2.5), of the whole
//           character and of its head region (heads.json): under 1 the SD result has fewer details
//   shape   at a glance, input > rho_H 2.5: a biped's head width over its torso's (hw/tw, the head
//           is the widest part when > 1); a quadruped's belly height over its feet, output over
//           input (belly: legs of visible length keep it near 1); then for a biped its torso's width
//           over its height, output over input (asp: under 1 the trunk went toward a stick)
//   embedding  the embedded skeleton against heads.json: the neck joint's distance to the plane
//           (% of the height), the head joint's miss of head_end and the head bone's length, both
//           over the true head length (targets: 5%, 0.15 biped / 0.25 quadruped, 0.75..1.25), and in
//           3D the neck joint's distance to neck_point and the head joint's to head_end (or to its
//           mirror image across the character: the other ear's tip), over the head length (target
//           0.5 each: the plane and along-up bounds alone pass a head put in a hand raised to head
//           height)
// It prints a table (and --json FILE writes it) and --sheet FILE writes one contact sheet PNG of
// every character, before and after (rho_H 2.5), front and side. --turn DEGREES first turns every
// character (and its head truth) about its up axis: the embedding's dependence on the facing.
#include <chibi/chibi.hpp>
#include <chibi/mesh/low_pass.hpp>
#include <chibi/render/preview.hpp>
#include <chibi/samples/samples.hpp>

#include <Eigen/Geometry>

#include "common/png.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using chibi::MeshData;
using chibi::Positions;
using Vec3 = Eigen::Vector3d;

namespace {

struct HeadTruth {
  Vec3 plane_p, plane_n;
  std::optional<Vec3> sphere_c;
  double sphere_r = 0;
  Vec3 up{0, 1, 0}, front{0, 0, 1};
  bool quadruped = false;
  std::optional<Vec3> head_end;    // top of the head (bipeds) or snout tip (quadrupeds)
  std::optional<Vec3> neck_point;  // the centre of the head's base
  double head_length = 0, height = 0;
};

// The embedded skeleton against the ground truth (issue 14): the neck joint's distance to the
// plane in % of the height, the head joint's miss of head_end (along up for bipeds) and the head
// bone's length, both over the head length; in 3D, over the head length, the neck joint's distance
// to neck_point and the head joint's to head_end or its mirror image (a head in a raised hand is
// near the plane and at the head's height, but far from both); `ok` when all the bounds hold.
struct EmbedCheck {
  double neck = 0, head = 0, length = 0, neck_3d = 0, head_3d = 0;
  bool ok = false;
};

EmbedCheck check_embedding(const chibi::Skeleton<double>& s, const HeadTruth& h) {
  EmbedCheck c;
  const int head = s.find("head"), neck = s.find("neck");
  if (head < 0 || neck < 0 || !h.head_end || h.head_length <= 0 || h.height <= 0) return c;
  const Vec3 pn = s.joints[static_cast<std::size_t>(neck)].position,
             ph = s.joints[static_cast<std::size_t>(head)].position;
  c.neck = std::abs((pn - h.plane_p).dot(h.plane_n.normalized())) / h.height;
  c.head =
      h.quadruped ? (ph - *h.head_end).norm() / h.head_length : std::abs((ph - *h.head_end).dot(h.up)) / h.head_length;
  c.length = (ph - pn).norm() / h.head_length;
  // the head joint from head_end or its mirror image across the character (the other ear's tip)
  Vec3 end_mirror = *h.head_end;
  if (h.neck_point) {
    const Vec3 lat = h.up.cross(h.front).normalized();
    end_mirror -= 2.0 * (*h.head_end - *h.neck_point).dot(lat) * lat;
  }
  c.head_3d = std::min((ph - *h.head_end).norm(), (ph - end_mirror).norm()) / h.head_length;
  c.neck_3d = h.neck_point ? (pn - *h.neck_point).norm() / h.head_length : 0.0;
  c.ok = c.neck <= 0.05 && c.head <= (h.quadruped ? 0.25 : 0.15) && c.length >= 0.75 && c.length <= 1.25 &&
         c.neck_3d <= 0.5 && c.head_3d <= 0.5;
  return c;
}

struct Character {
  std::string name;
  MeshData<double> mesh;
  HeadTruth head;
  std::optional<chibi::Skeleton<double>> skeleton;  // the samples' own; else embedded
};

struct Measure {
  double head = 0, ratio = 0, flip = 0, stretch3 = 0;
  int loose = 0, pieces = 0;
};

Vec3 axis_of(const std::string& s) {
  const auto a = chibi::parse_axis(s);
  if (!a) chibi::fail(chibi::ErrorCode::parse_error, "chibi-quality", "heads.json: bad axis '", s, "'");
  return chibi::axis_vector<double>(*a);
}

std::vector<char> head_region(const Positions<double>& V, const HeadTruth& h) {
  std::vector<char> in(static_cast<std::size_t>(V.rows()), 0);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Vec3 v = V.row(i).transpose();
    bool inside = (v - h.plane_p).dot(h.plane_n) > 0;
    if (inside && h.sphere_c) inside = (v - *h.sphere_c).norm() < h.sphere_r;
    in[static_cast<std::size_t>(i)] = inside ? 1 : 0;
  }
  return in;
}

double extent(const Positions<double>& V, const Vec3& axis, const std::vector<char>* only = nullptr) {
  double lo = 1e300, hi = -1e300;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    if (only && !(*only)[static_cast<std::size_t>(i)]) continue;
    const double t = V.row(i).dot(axis.transpose());
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  return hi > lo ? hi - lo : 0.0;
}

double rms_size(const Positions<double>& V, const std::vector<char>& only) {
  Vec3 c = Vec3::Zero();
  int k = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (only[static_cast<std::size_t>(i)]) {
      c += V.row(i).transpose();
      ++k;
    }
  if (k == 0) return 0;
  c /= k;
  double s = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (only[static_cast<std::size_t>(i)]) s += (V.row(i).transpose() - c).squaredNorm();
  return std::sqrt(s / k);
}

double mesh_head_ratio(const Positions<double>& V, const std::vector<char>& head, const HeadTruth& h) {
  const Vec3 axis = h.quadruped ? h.front : h.up;
  const double hh = extent(V, axis, &head);
  return hh > 0 ? extent(V, axis) / hh : 0;
}

// the smallest distance from the vertices of piece c to those of the other pieces (subsampled)
// How far piece c moved from the part it belongs to: each of its vertices (up to 500) is paired
// with its nearest vertex of the rest of the input (up to 4000 sampled); the medians of the
// pair distances in the input and in the output.
std::pair<double, double> drift(const Positions<double>& in, const Positions<double>& out, const std::vector<int>& comp,
                                int c) {
  std::vector<Eigen::Index> mine, other;
  for (Eigen::Index i = 0; i < in.rows(); ++i) (comp[static_cast<std::size_t>(i)] == c ? mine : other).push_back(i);
  const std::size_t step_o = std::max<std::size_t>(1, other.size() / 4000),
                    step_m = std::max<std::size_t>(1, mine.size() / 500);
  std::vector<double> d0, d1;
  for (std::size_t a = 0; a < mine.size(); a += step_m) {
    double best = 1e300;
    Eigen::Index near = -1;
    for (std::size_t b = 0; b < other.size(); b += step_o) {
      const double d = (in.row(mine[a]) - in.row(other[b])).squaredNorm();
      if (d < best) {
        best = d;
        near = other[b];
      }
    }
    if (near < 0) continue;
    d0.push_back(std::sqrt(best));
    d1.push_back((out.row(mine[a]) - out.row(near)).norm());
  }
  auto median = [](std::vector<double>& v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  return {median(d0), median(d1)};
}

Measure measure(const MeshData<double>& in, const Positions<double>& out, const HeadTruth& h) {
  Measure m;
  const auto head = head_region(in.V, h);
  const double size_in = rms_size(in.V, head);
  m.head = size_in > 0 ? rms_size(out, head) / size_in : 0;
  m.ratio = mesh_head_ratio(out, head, h);
  int flipped = 0, faces = 0, edges = 0, long_edges = 0;
  for (Eigen::Index f = 0; f < in.F.rows(); ++f) {
    const int a = in.F(f, 0), b = in.F(f, 1), c = in.F(f, 2);
    const Vec3 n0 = (in.V.row(b) - in.V.row(a)).cross(in.V.row(c) - in.V.row(a)).transpose();
    const Vec3 n1 = (out.row(b) - out.row(a)).cross(out.row(c) - out.row(a)).transpose();
    if (n0.norm() > 0) {
      ++faces;
      if (n0.dot(n1) < 0) ++flipped;
    }
    for (int k = 0; k < 3; ++k) {
      const int p = in.F(f, k), q = in.F(f, (k + 1) % 3);
      const double l0 = (in.V.row(p) - in.V.row(q)).norm(), l1 = (out.row(p) - out.row(q)).norm();
      ++edges;
      if (l0 > 0 && l1 > 3 * l0) ++long_edges;
    }
  }
  m.flip = faces ? double(flipped) / faces : 0;
  m.stretch3 = edges ? double(long_edges) / edges : 0;
  int count = 0;
  const auto comp = chibi::connected_components(in.F, in.vertex_count(), &count);
  std::vector<int> size(static_cast<std::size_t>(count), 0);
  for (int c : comp) ++size[static_cast<std::size_t>(c)];
  const int largest = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  const double height_out = extent(out, h.up);
  for (int c = 0; c < count; ++c) {
    if (c == largest || size[static_cast<std::size_t>(c)] < 3) continue;
    ++m.pieces;
    const auto [d0, d1] = drift(in.V, out, comp, c);
    if (d1 > 2 * d0 + 0.02 * height_out) ++m.loose;
  }
  return m;
}

// The roughness of a surface (the file comment's "detail"): the area-weighted RMS distance of its
// vertices to its low-passed copy (length 1% of its bounding-box diagonal), over the diagonal; of
// all vertices and of those in `only`. Scale-invariant and resolution-independent, like the filter.
std::pair<double, double> roughness(const Positions<double>& V, const chibi::Triangles& F,
                                    const std::vector<char>& only) {
  const MeshData<double> m{V, F};
  const double diag = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
  if (!(diag > 0)) return {0, 0};
  const Positions<double> low = chibi::low_pass(m, 0.01 * diag);
  const Eigen::VectorXd area = chibi::mixed_voronoi_areas(m);
  double s = 0, a = 0, sh = 0, ah = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double d2 = (V.row(i) - low.row(i)).squaredNorm();
    s += area(i) * d2;
    a += area(i);
    if (only[static_cast<std::size_t>(i)]) {
      sh += area(i) * d2;
      ah += area(i);
    }
  }
  return {a > 0 ? std::sqrt(s / a) / diag : 0.0, ah > 0 ? std::sqrt(sh / ah) / diag : 0.0};
}

// The SD shape at a glance (issue 11 point 3), on the output mesh: for a biped the head's width
// over the torso's (along up x front; the head region of heads.json, the torso the vertices the
// body, shoulder and hip bones dominate: > 1 when the head is the widest part); for a quadruped the belly's height
// over the feet (the body-dominated vertices' lowest point above the lowest vertex) over the
// height, output over input (legs of visible length keep it near 1).
double shape_measure(const chibi::Stylizer<double>& st, const chibi::Skeleton<double>& skel,
                     const Positions<double>& in, const Positions<double>& out, const HeadTruth& h,
                     double* aspect = nullptr) {
  const auto bones = skel.bones();
  const auto& W = st.weights();
  std::vector<char> torso(static_cast<std::size_t>(W.rows()), 0);
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    Eigen::Index b = 0;
    W.row(i).maxCoeff(&b);
    const auto l = skel.joints[static_cast<std::size_t>(bones[static_cast<std::size_t>(b)].child)].label;
    const bool trunk = l == chibi::BoneLabel::body || l == chibi::BoneLabel::shoulder || l == chibi::BoneLabel::other;
    torso[static_cast<std::size_t>(i)] = l == chibi::BoneLabel::body || (!h.quadruped && trunk) ? 1 : 0;
  }
  if (!h.quadruped) {
    const Vec3 lateral = h.up.cross(h.front).normalized();
    const auto head = head_region(in, h);
    const double tw = extent(out, lateral, &torso);
    if (aspect) {
      const double th = extent(out, h.up, &torso);
      *aspect = th > 0 ? tw / th : 0;
    }
    return tw > 0 ? extent(out, lateral, &head) / tw : 0;
  }
  auto clearance = [&](const Positions<double>& V) {
    double lo = 1e300, blo = 1e300;
    for (Eigen::Index i = 0; i < V.rows(); ++i) {
      const double t = V.row(i).dot(h.up.transpose());
      lo = std::min(lo, t);
      if (torso[static_cast<std::size_t>(i)]) blo = std::min(blo, t);
    }
    const double H = extent(V, h.up);
    return H > 0 ? (blo - lo) / H : 0;
  };
  const double c0 = clearance(in);
  return c0 > 0 ? clearance(out) / c0 : 0;
}

std::vector<Character> load_characters(const fs::path& dir, const std::vector<std::string>& only) {
  std::vector<Character> cs;
  auto wanted = [&](const std::string& n) {
    return only.empty() || std::find(only.begin(), only.end(), n) != only.end();
  };
  const fs::path truth = dir / "heads.json";
  if (fs::exists(truth)) {
    const auto js = nlohmann::json::parse(chibi::io::read_file(truth, "chibi-quality"));
    for (const auto& [name, e] : js.items()) {
      if (name[0] == '_' || !wanted(name)) continue;
      Character c;
      c.name = name;
      const auto file = chibi::io::read_mesh(dir / e.at("file").get<std::string>());
      c.mesh.V = file.V;
      c.mesh.F = file.F;
      auto vec = [](const nlohmann::json& a) {
        return Vec3(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
      };
      c.head.plane_p = vec(e.at("plane").at("p"));
      c.head.plane_n = vec(e.at("plane").at("n"));
      if (!e.at("sphere").is_null()) {
        c.head.sphere_c = vec(e.at("sphere").at("c"));
        c.head.sphere_r = e.at("sphere").at("r").get<double>();
      }
      c.head.up = axis_of(e.at("up").get<std::string>());
      c.head.front = axis_of(e.at("front").get<std::string>());
      c.head.quadruped = e.at("template").get<std::string>() == "quadruped";
      if (e.contains("head_end")) c.head.head_end = vec(e.at("head_end"));
      if (e.contains("neck_point")) c.head.neck_point = vec(e.at("neck_point"));
      c.head.head_length = e.value("head_length", 0.0);
      c.head.height = e.value("height", 0.0);
      cs.push_back(std::move(c));
    }
  } else {
    std::fprintf(stderr, "chibi-quality: %s not found; only the built-in samples are measured\n",
                 truth.string().c_str());
  }
  for (const bool quad : {false, true}) {
    const std::string name = quad ? "sample-quadruped" : "sample-human";
    if (!wanted(name)) continue;
    const auto s = quad ? chibi::samples::quadruped<double>() : chibi::samples::human<double>();
    Character c;
    c.name = name;
    c.mesh = s.mesh;
    c.skeleton = s.skeleton;
    // head ground truth from the sample's own layout: the plane through the neck joint, across the neck bone
    const auto& j = s.skeleton.joints;
    const int head = s.skeleton.find("head"), neck = s.skeleton.find("neck");
    c.head.plane_p = j[static_cast<std::size_t>(neck)].position;
    c.head.plane_n =
        (j[static_cast<std::size_t>(head)].position - j[static_cast<std::size_t>(neck)].position).normalized();
    c.head.quadruped = quad;
    cs.push_back(std::move(c));
  }
  return cs;
}

// --turn: the character, its head truth and (the samples) its skeleton turned by `deg` degrees
// about its up axis through the origin, to measure how the embedding and the result depend on
// the facing
void turn(Character& c, double deg) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(deg * std::acos(-1.0) / 180, c.head.up.normalized()).toRotationMatrix();
  c.mesh.V = (c.mesh.V * R.transpose()).eval();
  for (Vec3* v : {&c.head.plane_p, &c.head.plane_n, &c.head.front}) *v = R * *v;
  for (std::optional<Vec3>* v : {&c.head.sphere_c, &c.head.head_end, &c.head.neck_point})
    if (*v) **v = R * **v;
  if (c.skeleton)
    for (auto& j : c.skeleton->joints) j.position = R * j.position;
}

std::string format(double x, int digits = 2) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

}  // namespace

int main(int argc, char** argv) try {
  fs::path dir = CHIBI_QUALITY_MESHES, sheet, json_out;
  std::vector<std::string> only;
  bool resolution = true;
  std::optional<double> detail_size, delta, reduction, head_reduction, turn_deg;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto number = [&](const std::string& t) {
      double x = 0;
      if (!chibi::io::parse_number(t, x))
        chibi::fail(chibi::ErrorCode::invalid_argument, "chibi-quality", a, ": not a number: '", t, "'");
      return x;
    };
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) chibi::fail(chibi::ErrorCode::invalid_argument, "chibi-quality", a, " needs a value");
      return argv[++i];
    };
    if (a == "--meshes")
      dir = next();
    else if (a == "--sheet")
      sheet = next();
    else if (a == "--json")
      json_out = next();
    else if (a == "--only")
      only.push_back(next());
    else if (a == "--no-resolution")
      resolution = false;
    else if (a == "--detail-size")
      detail_size = number(next());
    else if (a == "--detail-reduction")
      reduction = number(next());
    else if (a == "--head-detail-reduction")
      head_reduction = number(next());
    else if (a == "--shoulder-head-ratio")
      delta = number(next());
    else if (a == "--turn")
      turn_deg = number(next());
    else if (a == "--help") {
      std::printf(
          "usage: chibi-quality [--meshes DIR] [--only NAME]... [--sheet OUT.png] [--json OUT.json] "
          "[--no-resolution]\n"
          "       [--detail-size X] [--detail-reduction X] [--head-detail-reduction X] [--shoulder-head-ratio X]\n"
          "       (override the defaults, for experiments)\n"
          "       [--turn DEGREES] (every character turned about its up axis first: the facing's effect)\n");
      return 0;
    } else
      chibi::fail(chibi::ErrorCode::invalid_argument, "chibi-quality", "unknown argument '", a, "' (see --help)");
  }
  const std::vector<double> ratios = {2.0, 2.5, 3.5};
  auto cs = load_characters(dir, only);
  if (turn_deg)
    for (auto& c : cs) turn(c, *turn_deg);
  nlohmann::json report = nlohmann::json::array();
  std::vector<chibi::render::Image> rows;
  std::printf("%-17s %5s %5s | %-22s | %-22s | %-22s | %6s | %11s | %-11s | %-20s | %s\n", "character", "in", "rhoIn",
              "rho_H 2: head ratio flip", "rho_H 2.5: head ratio flip", "rho_H 3.5: head ratio flip", "loose",
              "res mean/max", "detail/head", "shape in>2.5 asp", "neck  head  len  neck3d head3d");
  for (auto& c : cs) {
    nlohmann::json row;
    row["character"] = c.name;
    try {
      chibi::Skeleton<double> skel;
      if (c.skeleton)
        skel = *c.skeleton;
      else {
        chibi::EmbedOptions<double> eo;
        const Vec3 u = c.head.up;
        for (int k = 0; k < 3; ++k)
          if (std::abs(u(k)) > 0.5) eo.up = static_cast<chibi::Axis>(2 * k + (u(k) < 0 ? 1 : 0));
        skel = chibi::embed(c.mesh, c.head.quadruped ? chibi::TemplateKind::quadruped : chibi::TemplateKind::human, eo)
                   .skeleton;
      }
      const EmbedCheck ec = check_embedding(skel, c.head);
      row["embedding"] = {{"neck_to_plane", ec.neck},
                          {"head_to_head_end", ec.head},
                          {"head_bone_over_head_length", ec.length},
                          {"neck_to_neck_point_3d", ec.neck_3d},
                          {"head_to_head_end_3d", ec.head_3d},
                          {"within_bounds", ec.ok}};
      chibi::Stylizer<double> st(c.mesh, skel);
      const auto head = head_region(c.mesh.V, c.head);
      const double rho_in = mesh_head_ratio(c.mesh.V, head, c.head);
      row["vertices"] = c.mesh.vertex_count();
      row["input_ratio"] = rho_in;
      std::string cells[3];
      Positions<double> at25;
      Measure m25;
      for (std::size_t k = 0; k < ratios.size(); ++k) {
        chibi::StylizeParams<double> p;
        if (detail_size) p.detail_size = *detail_size;
        if (reduction) p.detail_reduction = *reduction;
        if (head_reduction) p.head_detail_reduction = *head_reduction;
        if (delta) p.proportions.shoulder_head_ratio = *delta;
        p.proportions.head_ratio = ratios[k];
        const auto r = st.run(p);
        const Measure m = measure(c.mesh, r.V, c.head);
        if (ratios[k] == 2.5) {
          at25 = r.V;
          m25 = m;
        }
        cells[k] = format(m.head) + " " + format(m.ratio) + " " + format(100 * m.flip, 1) + "%";
        row["runs"].push_back({{"head_ratio", ratios[k]},
                               {"head_size", m.head},
                               {"mesh_ratio", m.ratio},
                               {"flipped", m.flip},
                               {"stretched3", m.stretch3},
                               {"loose", m.loose},
                               {"pieces", m.pieces}});
      }
      double aspect_in = 0, aspect = 0;  // a biped's torso width over its height (a stick when it drops)
      const double shape_in = c.head.quadruped ? 1.0 : shape_measure(st, skel, c.mesh.V, c.mesh.V, c.head, &aspect_in),
                   shape = shape_measure(st, skel, c.mesh.V, at25, c.head, &aspect);
      const double aspect_gain = aspect_in > 0 ? aspect / aspect_in : 0;
      if (!c.head.quadruped) row["torso_aspect_out_over_in"] = aspect_gain;
      row[c.head.quadruped ? "belly_clearance_out_over_in" : "head_over_torso_width"] = {{"input", shape_in},
                                                                                         {"output", shape}};
      const auto rough_in = roughness(c.mesh.V, c.mesh.F, head);
      const auto rough_out = roughness(at25, c.mesh.F, head);
      const double detail = rough_in.first > 0 ? rough_out.first / rough_in.first : 0,
                   detail_head = rough_in.second > 0 ? rough_out.second / rough_in.second : 0;
      row["detail"] = {{"input", rough_in.first},         {"output", rough_out.first},
                       {"output_over_input", detail},     {"head_input", rough_in.second},
                       {"head_output", rough_out.second}, {"head_output_over_input", detail_head}};
      std::string res = "-";
      if (resolution) {
        const auto fine = chibi::subdivide_midpoint(c.mesh);
        chibi::Stylizer<double> sf(fine, skel);
        chibi::StylizeParams<double> p;
        if (detail_size) p.detail_size = *detail_size;
        if (reduction) p.detail_reduction = *reduction;
        if (head_reduction) p.head_detail_reduction = *head_reduction;
        if (delta) p.proportions.shoulder_head_ratio = *delta;
        p.proportions.head_ratio = 2.5;
        const auto rf = sf.run(p);
        const double h = extent(at25, c.head.up);
        double mean = 0, mx = 0;
        for (Eigen::Index i = 0; i < c.mesh.V.rows(); ++i) {
          const double d = (rf.V.row(i) - at25.row(i)).norm() / h;
          mean += d;
          mx = std::max(mx, d);
        }
        mean /= double(c.mesh.V.rows());
        row["resolution_mean"] = mean;
        row["resolution_max"] = mx;
        res = format(100 * mean, 2) + "/" + format(100 * mx, 1) + "%";
      }
      std::printf(
          "%-17s %5zu %5.2f | %-22s | %-22s | %-22s | %2d of %-2d | %11s | %5.2f %5.2f | %s %4.2f>%4.2f %4.2f | "
          "%5.1f%% "
          "%5.2f %5.2f %5.2f %5.2f%s\n",
          c.name.c_str(), c.mesh.vertex_count(), rho_in, cells[0].c_str(), cells[1].c_str(), cells[2].c_str(),
          m25.loose, m25.pieces, res.c_str(), detail, detail_head, c.head.quadruped ? "belly" : "hw/tw", shape_in,
          shape, aspect_gain, 100 * ec.neck, ec.head, ec.length, ec.neck_3d, ec.head_3d,
          c.skeleton ? "" : (ec.ok ? "" : " miss"));
      if (!sheet.empty()) {
        chibi::render::PreviewOptions po;
        po.width = 1024;
        po.height = 256;
        po.up = c.head.up;
        po.front = c.head.front;
        MeshData<double> after{at25, c.mesh.F};
        rows.push_back(
            chibi::render::preview({chibi::render::preview_item(c.mesh), chibi::render::preview_item(after)}, po));
      }
    } catch (const chibi::Error& e) {
      row["error"] = e.what();
      std::printf("%-17s %5zu failed: %s\n", c.name.c_str(), c.mesh.vertex_count(), e.what());
    }
    report.push_back(row);
  }
  if (!json_out.empty()) chibi::io::write_file_atomic(json_out, report.dump(1) + "\n", "chibi-quality");
  if (!sheet.empty() && !rows.empty()) {
    chibi::render::Image all(1024, 256 * static_cast<int>(rows.size()));
    for (std::size_t r = 0; r < rows.size(); ++r)
      for (int y = 0; y < rows[r].height && y < 256; ++y)
        std::copy_n(rows[r].rgb.begin() + 3 * y * rows[r].width, 3 * std::min(1024, rows[r].width),
                    all.rgb.begin() + 3 * (static_cast<int>(r) * 256 + y) * 1024);
    chibi::render::write_png(sheet, all);
    std::printf("wrote %s\n", sheet.string().c_str());
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "chibi-quality: %s\n", e.what());
  return 2;
}
