// chibify: turns a character mesh into its super-deformed (SD, chibi) version.
//
//   chibify INPUT -o OUTPUT [options]        (chibify --help lists them)
//
// Errors: one line on stderr, exit code 2, no output written, the input never touched.
// Every output file is written atomically (temporary file beside it, then rename).
#include <chibi/chibi.hpp>
#include <chibi/io/io.hpp>
#include <chibi/render/preview.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/embed/embed.hpp>

#include "common/png.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const char* kUsage = R"(usage: chibify INPUT -o OUTPUT [options]
       chibify --sample human|quadruped -o OUTPUT [options]

Turns a character mesh (OBJ, OFF, PLY, STL) into its super-deformed version. OUTPUT gets the
format of its extension; UVs, normals, groups and materials are kept.

Skeleton (default: embedded automatically):
  --skeleton FILE            skeleton file: chibi format, or .tgf (mapped onto --template)
  --template T               human | quadruped | auto (default: auto for embedding, human for .tgf)
  --up x|y|z                 the character's up axis (default y)
  --front AXIS               the way the character faces: +x, -x, +y, -y, +z or -z (default: detected)
  --hint NAME=X,Y,Z          fix a template joint (e.g. head, wrist_l) at a position; repeatable
  --save-skeleton FILE       write the skeleton used (before deformation), chibi format
  --save-deformed-skeleton FILE  write the deformed skeleton, chibi format
Proportions (Sec. 3 of Shen et al. 2012):
  --head-ratio R             rho_H: height / head length, usually 1.5-5 (default 2.5)
  --body-leg-ratio R         rho_BF: body / leg length, usually 0.5-1.5 (default: keep)
  --shoulder-head-ratio R    delta_BH: shoulder width / head length, usually 0.3-1 (default: keep)
  --head-radius R            radius of the head sphere r_H (default: fitted)
Emphasis and detail:
  --stretch FILE:S           stretch the vertices listed in FILE along their bones by S (Eq. 10)
  --enlarge FILE:SE          enlarge the vertices listed in FILE across their bones by SE (Eq. 12)
                             (FILE: vertex indices, 0-based, one per line; both repeatable)
  --importance FILE          one value per vertex line: smoothing importance rho_v (Eq. 9)
  --weights wp,wfH,wfL,ws,wa energy weights of Eq. 13 (default 1,0.3,0.2,10,1)
  --solver direct|iterative  linear solver (default iterative)
Output:
  -o, --output FILE          the SD mesh (required; must not be the input)
  --sample human|quadruped   use a built-in character instead of INPUT
  --report FILE.json         timings, proportions and warnings as JSON
  --preview FILE.png         input and result side by side, front and side views
  --preview-skeleton         draw the skeletons in the preview
  --preview-weights BONE     colour the input by the weight of BONE (a joint name, e.g. elbow_l)
  --preview-size WxH         size of the preview picture (default 1024x512)
  --save-input FILE          also write the input mesh as read (e.g. the built-in sample)
  --quiet                    no progress or warnings on stderr
  --verbose                  progress on stderr even when it is not a terminal
  --help                     this text
)";

struct Options {
  std::string input, output, skeleton, save_skeleton, save_deformed, report, sample, preview, preview_weights, save_input;
  int preview_w = 1024, preview_h = 512;
  std::string templ, up = "y", solver = "iterative";
  std::optional<double> head_ratio, body_leg, shoulder_head, head_radius;
  std::vector<std::pair<std::string, double>> stretch, enlarge;
  std::string front;
  std::vector<std::pair<std::string, Eigen::Vector3d>> hints;
  std::string importance, weights;
  bool quiet = false, verbose = false, preview_skeleton = false, help = false;
};

[[noreturn]] void usage_error(const std::string& msg) {
  throw chibi::Error(chibi::ErrorCode::invalid_argument, "chibify: " + msg + " (see chibify --help)");
}

double parse_double(const std::string& flag, const std::string& s) {
  double v = 0;
  std::size_t used = 0;
  try {
    v = std::stod(s, &used);
  } catch (...) {
    used = 0;
  }
  if (used == 0 || used != s.size() || !std::isfinite(v)) usage_error(flag + " expects a number, got '" + s + "'");
  return v;
}

Options parse_args(int argc, char** argv) {
  Options o;
  auto need = [&](int& i, const std::string& flag) -> std::string {
    if (i + 1 >= argc) usage_error(flag + " needs a value");
    return argv[++i];
  };
  auto file_factor = [&](const std::string& flag, const std::string& v) {
    const auto c = v.rfind(':');
    if (c == std::string::npos || c == 0 || c + 1 == v.size()) usage_error(flag + " expects FILE:FACTOR, got '" + v + "'");
    return std::make_pair(v.substr(0, c), parse_double(flag, v.substr(c + 1)));
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") o.help = true;
    else if (a == "-o" || a == "--output") o.output = need(i, a);
    else if (a == "--skeleton") o.skeleton = need(i, a);
    else if (a == "--template") o.templ = need(i, a);
    else if (a == "--head-ratio") o.head_ratio = parse_double(a, need(i, a));
    else if (a == "--body-leg-ratio") o.body_leg = parse_double(a, need(i, a));
    else if (a == "--shoulder-head-ratio") o.shoulder_head = parse_double(a, need(i, a));
    else if (a == "--head-radius") o.head_radius = parse_double(a, need(i, a));
    else if (a == "--stretch") o.stretch.push_back(file_factor(a, need(i, a)));
    else if (a == "--enlarge") o.enlarge.push_back(file_factor(a, need(i, a)));
    else if (a == "--importance") o.importance = need(i, a);
    else if (a == "--weights") o.weights = need(i, a);
    else if (a == "--save-skeleton") o.save_skeleton = need(i, a);
    else if (a == "--save-deformed-skeleton") o.save_deformed = need(i, a);
    else if (a == "--report") o.report = need(i, a);
    else if (a == "--sample") o.sample = need(i, a);
    else if (a == "--up") o.up = need(i, a);
    else if (a == "--front") o.front = need(i, a);
    else if (a == "--hint") {
      const std::string v = need(i, a);
      const auto eq = v.find('=');
      if (eq == std::string::npos || eq == 0) usage_error("--hint expects NAME=X,Y,Z, got '" + v + "'");
      std::vector<double> c;
      std::stringstream ss(v.substr(eq + 1));
      std::string item;
      while (std::getline(ss, item, ',')) c.push_back(parse_double("--hint", item));
      if (c.size() != 3) usage_error("--hint expects NAME=X,Y,Z, got '" + v + "'");
      o.hints.emplace_back(v.substr(0, eq), Eigen::Vector3d(c[0], c[1], c[2]));
    }
    else if (a == "--solver") o.solver = need(i, a);
    else if (a == "--preview") o.preview = need(i, a);
    else if (a == "--preview-skeleton") o.preview_skeleton = true;
    else if (a == "--preview-weights") o.preview_weights = need(i, a);
    else if (a == "--preview-size") {
      const std::string v = need(i, a);
      const auto x = v.find('x');
      int w = 0, h = 0;
      try {
        std::size_t u1 = 0, u2 = 0;
        w = std::stoi(v.substr(0, x), &u1);
        h = std::stoi(v.substr(x + 1), &u2);
        if (x == std::string::npos || u1 != x || u2 != v.size() - x - 1) w = 0;
      } catch (...) {
        w = 0;
      }
      if (w < 64 || h < 64 || w > 8192 || h > 8192) usage_error("--preview-size expects WxH between 64 and 8192, got '" + v + "'");
      o.preview_w = w;
      o.preview_h = h;
    }
    else if (a == "--save-input") o.save_input = need(i, a);
    else if (a == "--quiet" || a == "-q") o.quiet = true;
    else if (a == "--verbose" || a == "-v") o.verbose = true;
    else if (!a.empty() && a[0] == '-') usage_error("unknown option '" + a + "'");
    else if (o.input.empty()) o.input = a;
    else usage_error("more than one input file ('" + o.input + "' and '" + a + "')");
  }
  return o;
}

// Rotation taking the user's up axis to +Y (and its inverse): chibi works Y-up.
struct Frame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // input -> working
  template <class M>
  M to_work(const M& V) const { return (V * R.transpose()).eval(); }
  template <class M>
  M to_input(const M& V) const { return (V * R).eval(); }
  chibi::Skeleton<double> skel_to_input(chibi::Skeleton<double> s) const {
    for (auto& j : s.joints) j.position = R.transpose() * j.position;
    return s;
  }
  chibi::Skeleton<double> skel_to_work(chibi::Skeleton<double> s) const {
    for (auto& j : s.joints) j.position = R * j.position;
    return s;
  }
};

Frame make_frame(const std::string& up) {
  Frame f;
  if (up == "y" || up == "Y" || up == "+y") return f;
  if (up == "z" || up == "Z" || up == "+z") f.R << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // +Z -> +Y
  else if (up == "x" || up == "X" || up == "+x") f.R << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // +X -> +Y
  else usage_error("--up expects x, y or z, got '" + up + "'");
  return f;
}

std::vector<std::string> read_lines(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw chibi::Error(chibi::ErrorCode::io_error, std::string("chibify: cannot open ") + what + " file '" + path + "'");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// The non-comment, non-blank lines of a list file, each parsed by `parse` (false: bad line).
template <class T, class Parse>
std::vector<T> read_list(const std::string& path, const char* what, const std::string& expected, Parse parse) {
  std::vector<T> out;
  const auto lines = read_lines(path, what);
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const std::string t = trim(lines[k].substr(0, lines[k].find('#')));
    if (t.empty()) continue;
    T x{};
    if (!parse(t, x))
      throw chibi::Error(chibi::ErrorCode::parse_error, "chibify: " + path + " line " + std::to_string(k + 1) + ": '" + t + "' is not " + expected);
    out.push_back(x);
  }
  return out;
}

std::vector<int> read_vertex_list(const std::string& path, Eigen::Index n) {
  const auto v = read_list<int>(path, "vertex list", "a vertex index in [0, " + std::to_string(n) + ")", [n](const std::string& t, int& x) {
    std::size_t used = 0;
    long y = -1;
    try { y = std::stol(t, &used); } catch (...) { return false; }
    x = static_cast<int>(y);
    return used == t.size() && y >= 0 && y < n;
  });
  if (v.empty()) throw chibi::Error(chibi::ErrorCode::parse_error, "chibify: " + path + " lists no vertices");
  return v;
}

Eigen::VectorXd read_importance(const std::string& path, Eigen::Index n) {
  auto vals = read_list<double>(path, "importance", "a number >= 0", [](const std::string& t, double& x) {
    std::size_t used = 0;
    try { x = std::stod(t, &used); } catch (...) { return false; }
    return used == t.size() && std::isfinite(x) && x >= 0;
  });
  if (static_cast<Eigen::Index>(vals.size()) != n)
    throw chibi::Error(chibi::ErrorCode::parse_error, "chibify: " + path + " has " + std::to_string(vals.size()) +
                                                          " values but the mesh has " + std::to_string(n) + " vertices");
  return Eigen::Map<Eigen::VectorXd>(vals.data(), n);
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\t': o += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          o += buf;
        } else {
          o += c;
        }
    }
  }
  return o;
}

void write_text_atomic(const fs::path& path, const std::string& text) { chibi::io::write_file_atomic(path, text, "chibify"); }

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

chibi::TemplateKind parse_template(const std::string& t) {
  if (t == "human") return chibi::TemplateKind::human;
  if (t == "quadruped") return chibi::TemplateKind::quadruped;
  usage_error("--template expects human, quadruped or auto, got '" + t + "'");
}

int run(const Options& o) {
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto ms_since = [](clock::time_point t) { return std::chrono::duration<double, std::milli>(clock::now() - t).count(); };
  // progress goes to a terminal (or with --verbose); a script sees only warnings, the summary and errors
  const bool show_progress = !o.quiet && (o.verbose || ::isatty(2));
  auto progress = [&](const std::string& s) {
    if (show_progress) std::cerr << "chibify: " << s << "\n";
  };
  if (o.output.empty()) usage_error("no output file (-o OUTPUT)");
  if (o.input.empty() && o.sample.empty()) usage_error("no input file (or --sample human|quadruped)");
  if (!o.input.empty() && !o.sample.empty()) usage_error("give either INPUT or --sample, not both");
  const fs::path out_path = o.output;
  for (const auto& [path, what] : {std::pair{o.input, "the input"}, std::pair{o.skeleton, "the skeleton file"}})
    for (const auto& written : {o.output, o.preview, o.report, o.save_skeleton, o.save_deformed, o.save_input})
      if (!path.empty() && !written.empty() && same_file(path, written))
        usage_error("'" + written + "' is " + what + "; an output must not overwrite it");
  (void)chibi::io::format_from_path(out_path);  // fail early on an unknown output extension
  const Frame frame = make_frame(o.up);
  if (o.solver != "direct" && o.solver != "iterative") usage_error("--solver expects direct or iterative, got '" + o.solver + "'");

  // load
  auto t = clock::now();
  chibi::io::MeshFile file;
  std::optional<chibi::Skeleton<double>> skel;  // working frame
  if (!o.sample.empty()) {
    progress("generating the sample " + o.sample);
    if (o.sample == "human") {
      auto s = chibi::samples::human<double>();
      file = chibi::io::make_mesh_file(frame.to_input(s.mesh.V), s.mesh.F);
      if (o.skeleton.empty()) skel = s.skeleton;
    } else if (o.sample == "quadruped") {
      auto s = chibi::samples::quadruped<double>();
      file = chibi::io::make_mesh_file(frame.to_input(s.mesh.V), s.mesh.F);
      if (o.skeleton.empty()) skel = s.skeleton;
    } else {
      usage_error("--sample expects human or quadruped, got '" + o.sample + "'");
    }
  } else {
    progress("reading " + o.input);
    file = chibi::io::read_mesh(o.input);
  }
  chibi::MeshData<double> mesh;
  mesh.V = frame.to_work(file.V);
  mesh.F = file.F;
  const double load_ms = ms_since(t);
  if (!o.save_input.empty()) chibi::io::write_mesh(o.save_input, file);
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0)
    throw chibi::Error(chibi::ErrorCode::invalid_mesh, "chibify: " + (o.input.empty() ? o.sample : o.input) + " has no triangles");

  // skeleton
  double embed_ms = -1;
  std::vector<std::string> extra_warnings;
  if (!o.skeleton.empty()) {
    progress("reading the skeleton " + o.skeleton);
    const auto kind = o.templ.empty() || o.templ == "auto" ? chibi::TemplateKind::human : parse_template(o.templ);
    skel = frame.skel_to_work(chibi::io::read_skeleton<double>(o.skeleton, kind, frame.R.transpose() * Eigen::Vector3d::UnitY()));
  } else if (!skel) {
    progress("embedding a skeleton");
    t = clock::now();
    chibi::EmbedOptions<double> eo;
    if (!o.front.empty()) {
      const auto ax = chibi::parse_axis(o.front);
      if (!ax) usage_error("--front expects +x, -x, +y, -y, +z or -z, got '" + o.front + "'");
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      const int k = static_cast<int>(*ax) / 2;
      d(k) = static_cast<int>(*ax) % 2 ? -1.0 : 1.0;
      const Eigen::Vector3d w = frame.R * d;  // into chibi's Y-up working frame
      for (int c = 0; c < 3; ++c)
        if (std::abs(w(c)) > 0.5) eo.front = static_cast<chibi::Axis>(2 * c + (w(c) < 0 ? 1 : 0));
    }
    for (const auto& [name, pos] : o.hints) eo.hints[name] = frame.R * pos;
    const bool automatic = o.templ.empty() || o.templ == "auto";
    auto er = chibi::embed(mesh, automatic ? chibi::TemplateKind::automatic : (parse_template(o.templ) == chibi::TemplateKind::human
                                                                                     ? chibi::TemplateKind::human
                                                                                     : chibi::TemplateKind::quadruped),
                           eo);
    embed_ms = ms_since(t);
    skel = er.skeleton;
    progress(std::string("embedded the ") + chibi::to_string(er.skeleton.kind) + " template" + (er.why.empty() ? "" : " (" + er.why + ")"));
    for (const auto& w : er.warnings) extra_warnings.push_back(w);
  }
  if (!o.save_skeleton.empty()) chibi::io::write_skeleton(o.save_skeleton, frame.skel_to_input(*skel));

  // parameters
  chibi::StylizeParams<double> p;
  p.proportions.head_ratio = o.head_ratio.value_or(2.5);
  p.proportions.body_leg_ratio = o.body_leg;
  p.proportions.shoulder_head_ratio = o.shoulder_head;
  p.head_radius = o.head_radius;
  p.solver = o.solver == "iterative" ? chibi::SolverKind::iterative : chibi::SolverKind::direct;
  if (!o.weights.empty()) {
    std::vector<double> w;
    std::stringstream ss(o.weights);
    std::string item;
    while (std::getline(ss, item, ',')) w.push_back(parse_double("--weights", trim(item)));
    if (w.size() != 5) usage_error("--weights expects 5 comma-separated numbers wp,wfH,wfL,ws,wa, got '" + o.weights + "'");
    p.weights = {w[0], w[1], w[2], w[3], w[4]};
  }
  for (const auto& [f, s] : o.stretch) p.stretch.push_back({read_vertex_list(f, mesh.V.rows()), s});
  for (const auto& [f, s] : o.enlarge) p.enlarge.push_back({read_vertex_list(f, mesh.V.rows()), s});
  if (!o.importance.empty()) p.importance = read_importance(o.importance, mesh.V.rows());

  // weights and solve
  progress("computing bone weights (" + std::to_string(mesh.V.rows()) + " vertices, " + std::to_string(skel->bone_count()) + " bones)");
  chibi::Stylizer<double> st(mesh, *skel);
  progress("solving");
  const auto res = st.run(p);

  // write
  t = clock::now();
  progress("writing " + o.output);
  const Eigen::MatrixXd Vout = frame.to_input(chibi::Positions<double>(res.V));
  chibi::io::write_mesh(out_path, file, chibi::Positions<double>(Vout));
  if (!o.save_deformed.empty()) chibi::io::write_skeleton(o.save_deformed, frame.skel_to_input(res.deformed_skeleton));
  const double write_ms = ms_since(t);

  if (!o.preview.empty()) {
    progress("rendering " + o.preview);
    chibi::MeshData<double> after{res.V, mesh.F};
    auto before_item = o.preview_skeleton ? chibi::render::preview_item(mesh, *skel) : chibi::render::preview_item(mesh);
    auto after_item = o.preview_skeleton ? chibi::render::preview_item(after, res.deformed_skeleton) : chibi::render::preview_item(after);
    if (!o.preview_weights.empty()) {
      const int j = skel->find(o.preview_weights);
      if (j < 0 || skel->joints[static_cast<std::size_t>(j)].parent < 0) {
        std::string names;
        for (const auto& jt : skel->joints) if (jt.parent >= 0) names += (names.empty() ? "" : " ") + jt.name;
        usage_error("--preview-weights: no bone ends at a joint named '" + o.preview_weights + "' (bones: " + names + ")");
      }
      int b = 0;
      for (int k = 0; k < j; ++k) b += skel->joints[static_cast<std::size_t>(k)].parent >= 0 ? 1 : 0;
      for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) before_item.colors.push_back(chibi::render::weight_color(st.weights()(i, b)));
    }
    for (const auto& e : p.stretch) { before_item.marked.insert(before_item.marked.end(), e.vertices.begin(), e.vertices.end()); after_item.marked.insert(after_item.marked.end(), e.vertices.begin(), e.vertices.end()); }
    for (const auto& e : p.enlarge) { before_item.marked.insert(before_item.marked.end(), e.vertices.begin(), e.vertices.end()); after_item.marked.insert(after_item.marked.end(), e.vertices.begin(), e.vertices.end()); }
    chibi::render::PreviewOptions po;
    po.width = o.preview_w;
    po.height = o.preview_h;
    po.fit_content = true;
    chibi::render::write_png(o.preview, chibi::render::preview({before_item, after_item}, po));
  }

  auto timings = res.report.timings_ms;
  const double total_ms = ms_since(t_start);
  if (!o.report.empty()) {
    std::ostringstream js;
    js.precision(10);
    const auto& r = res.report;
    js << "{\n  \"vertices\": " << r.vertices << ",\n  \"faces\": " << r.faces << ",\n";
    js << "  \"timings_ms\": {\"load\": " << load_ms;
    if (embed_ms >= 0) js << ", \"embed\": " << embed_ms;
    js << ", \"weights\": " << timings["weights"] << ", \"assemble\": " << timings["assemble"] + timings["factorize"]
       << ", \"solve\": " << timings["skin"] + timings["targets"] + timings["solve"] << ", \"write\": " << write_ms << ", \"total\": " << total_ms
       << "},\n";
    auto prop = [&](const chibi::Proportions<double>& q) {
      std::ostringstream s;
      s.precision(10);
      s << "{\"head_ratio\": " << q.head_ratio << ", \"body_leg_ratio\": " << q.body_leg_ratio << ", \"shoulder_head_ratio\": " << q.shoulder_head_ratio << "}";
      return s.str();
    };
    js << "  \"proportions\": {\"input\": " << prop(r.input) << ",\n                  \"requested\": " << prop(r.requested)
       << ",\n                  \"achieved\": " << prop(r.achieved) << "},\n";
    js << "  \"template\": \"" << chibi::to_string(skel->kind) << "\",\n";
    js << "  \"warnings\": [";
    std::vector<std::string> warnings = extra_warnings;
    warnings.insert(warnings.end(), r.warnings.begin(), r.warnings.end());
    for (std::size_t k = 0; k < warnings.size(); ++k) js << (k ? ", " : "") << "\"" << json_escape(warnings[k]) << "\"";
    js << "]\n}\n";
    write_text_atomic(o.report, js.str());
  }
  if (!o.quiet) {
    for (const auto& w : extra_warnings) std::cerr << "chibify: warning: " << w << "\n";
    for (const auto& w : res.report.warnings) std::cerr << "chibify: warning: " << w << "\n";
    if (show_progress)
      std::cerr << "chibify: wrote " << o.output << " (" << res.report.vertices << " vertices; head ratio " << res.report.input.head_ratio
              << " -> " << res.report.achieved.head_ratio << ") in " << static_cast<long>(total_ms) << " ms\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse_args(argc, argv);
    if (o.help || argc == 1) {
      std::cout << kUsage;
      return argc == 1 ? 2 : 0;
    }
    return run(o);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    for (char& c : msg) if (c == '\n') c = ' ';
    if (msg.rfind("chibify: ", 0) != 0) msg = "chibify: " + msg;
    std::cerr << msg << "\n";
    return 2;
  }
}
