// chibify: turns a character mesh into its super-deformed (SD, chibi) version.
//
//   chibify INPUT -o OUTPUT [options]        (chibify --help lists them)
//
// One table, kFlags, drives both the argument parsing and the --help text.
// Errors: one line on stderr, exit code 2, no output written, the inputs never touched: the
// options are checked, the input read, the result computed and every output file encoded in
// memory before the first file is written. Every file is written atomically (a temporary file
// beside it, then rename); the JSON report is written last. SIGINT, SIGTERM and SIGHUP remove the
// temporary files in flight (chibi::io::remove_temporaries) before ending the process.
#include <chibi/chibi.hpp>
#include <chibi/embed/embed.hpp>
#include <chibi/error.hpp>
#include <chibi/geometry/axis.hpp>
#include <chibi/geometry/parallel.hpp>
#include <chibi/io/file.hpp>
#include <chibi/io/gltf.hpp>
#include <chibi/io/gltf_rig.hpp>
#include <chibi/io/io.hpp>
#include <chibi/io/number.hpp>
#include <chibi/render/preview.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/timings.hpp>

#include "batch.hpp"
#include "common/json.hpp"
#include "common/png.hpp"

#include <signal.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <initializer_list>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

namespace {

using Weights = decltype(chibi::StylizeParams<double>::weights);

struct Options {
  std::string input, output, skeleton, save_skeleton, save_deformed, report, preview, preview_weights, save_input;
  std::string sample;                        // "", "human" or "quadruped"
  std::optional<chibi::TemplateKind> templ;  // TemplateKind::automatic for "auto"
  chibi::Axis up = chibi::Axis::pos_y;
  std::optional<chibi::Axis> front;
  std::vector<std::pair<std::string, Eigen::Vector3d>> hints;
  std::optional<double> head_ratio, body_leg, shoulder_head, head_radius, detail_reduction, head_detail;
  bool keep_body_leg = false, keep_shoulder_head = false;        // "keep": the input skeleton's value
  bool ratio_on_bones = false;                                   // --head-ratio-on bones: Eq. 1 as printed
  std::vector<std::pair<std::string, double>> stretch, enlarge;  // vertex list file, factor
  std::string importance;
  std::optional<Weights> weights;
  chibi::SolverKind solver = chibi::SolverKind::iterative;
  int preview_w = 1024, preview_h = 512;
  int threads = 0;
  bool quiet = false, verbose = false, preview_skeleton = false, help = false;
  bool trust_skeleton = false;  // go on with a skeleton the trust check refuses
  std::string batch, format;    // --batch IN_DIR, --format EXT (examples/chibify/batch.hpp)
  std::optional<int> jobs;      // --jobs N
};

// ---- values ----------------------------------------------------------------------------------

[[noreturn]] void usage_error(const std::string& msg) {
  chibi::fail(chibi::ErrorCode::invalid_argument, "chibify", msg, " (see chibify --help)");
}

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  for (std::size_t b = 0;;) {
    const auto e = s.find(sep, b);
    parts.push_back(trim(s.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b)));
    if (e == std::string_view::npos) return parts;
    b = e + 1;
  }
}

double to_number(const std::string& flag, std::string_view text) {
  double v = 0;
  if (!chibi::io::parse_number(text, v)) usage_error(flag + " expects a number, got '" + std::string(text) + "'");
  return v;
}

// `count` comma-separated numbers, or the usage error `what`.
std::vector<double> to_numbers(const std::string& flag, std::string_view text, std::size_t count,
                               const std::string& what) {
  std::vector<double> v;
  for (const auto part : split(text, ',')) v.push_back(to_number(flag, part));
  if (v.size() != count) usage_error(flag + " expects " + what + ", got '" + std::string(text) + "'");
  return v;
}

std::pair<std::string, double> file_factor(const std::string& flag, const std::string& v) {
  const auto c = v.rfind(':');
  if (c == std::string::npos || c == 0 || c + 1 == v.size())
    usage_error(flag + " expects FILE:FACTOR, got '" + v + "'");
  return {v.substr(0, c), to_number(flag, std::string_view(v).substr(c + 1))};
}

chibi::Axis to_axis(const std::string& flag, const std::string& v, bool signed_axes) {
  const auto a = chibi::parse_axis(v);
  if (signed_axes && a) return *a;
  if (!signed_axes && a && chibi::to_string(*a)[0] == '+') return *a;
  usage_error(flag + (signed_axes ? " expects +x, -x, +y, -y, +z or -z" : " expects x, y or z") + ", got '" + v + "'");
}

// ---- the flags: parsing and --help -----------------------------------------------------------

using Setter = void (*)(Options&, const std::string& flag, const std::string& value);

struct Flag {
  const char* group;       // the heading --help lists it under
  const char* short_name;  // "-o", or nullptr
  const char* name;        // "--output"
  const char* value;       // the placeholder of its value ("FILE"), nullptr for a switch
  const char* help;        // its lines in --help ('\n' between lines)
  Setter set;
};

constexpr const char* kSkeleton = "Skeleton (default: embedded automatically):";
constexpr const char* kProportions = "Proportions (Sec. 3 of Shen et al. 2012):";
constexpr const char* kEmphasis = "Emphasis and detail:";
constexpr const char* kOutput = "Output:";
constexpr const char* kBatch = "Batch (every mesh file of a folder, each in a chibify process of its own):";

// The largest importance and energy weight accepted: far beyond any useful value, and far below
// those (1e300) whose products overflow or swamp the other terms, leaving the system singular.
constexpr double kMaxWeight = 1e6;
// The largest proportion ratio accepted (--head-ratio, --body-leg-ratio, --shoulder-head-ratio):
// 1e300 gives non-finite targets.
constexpr double kMaxRatio = 1e6;

const Flag kFlags[] = {
    {kSkeleton, nullptr, "--skeleton", "FILE", "skeleton file: chibi format, or .tgf (mapped onto --template)",
     [](Options& o, const std::string&, const std::string& v) { o.skeleton = v; }},
    {kSkeleton, nullptr, "--template", "T", "human | quadruped | auto (default: auto for embedding, human for .tgf)",
     [](Options& o, const std::string& f, const std::string& v) {
       if (v == "human")
         o.templ = chibi::TemplateKind::human;
       else if (v == "quadruped")
         o.templ = chibi::TemplateKind::quadruped;
       else if (v == "auto")
         o.templ = chibi::TemplateKind::automatic;
       else
         usage_error(f + " expects human, quadruped or auto, got '" + v + "'");
     }},
    {kSkeleton, nullptr, "--up", "x|y|z", "the character's up axis (default y)",
     [](Options& o, const std::string& f, const std::string& v) { o.up = to_axis(f, v, false); }},
    {kSkeleton, nullptr, "--front", "AXIS", "the way the character faces: +x, -x, +y, -y, +z or -z (default: detected)",
     [](Options& o, const std::string& f, const std::string& v) { o.front = to_axis(f, v, true); }},
    {kSkeleton, nullptr, "--hint", "NAME=X,Y,Z", "fix a template joint (e.g. head, wrist_l) at a position; repeatable",
     [](Options& o, const std::string& f, const std::string& v) {
       const auto eq = v.find('=');
       if (eq == std::string::npos || eq == 0) usage_error(f + " expects NAME=X,Y,Z, got '" + v + "'");
       const auto c = to_numbers(f, std::string_view(v).substr(eq + 1), 3, "NAME=X,Y,Z");
       o.hints.emplace_back(v.substr(0, eq), Eigen::Vector3d(c[0], c[1], c[2]));
     }},
    {kSkeleton, nullptr, "--trust-skeleton", nullptr,
     "use the skeleton even when it does not fit the mesh (the check's\n"
     "findings become warnings; without it chibify stops, exit 2)",
     [](Options& o, const std::string&, const std::string&) { o.trust_skeleton = true; }},
    {kSkeleton, nullptr, "--save-skeleton", "FILE", "write the skeleton used (before deformation), chibi format",
     [](Options& o, const std::string&, const std::string& v) { o.save_skeleton = v; }},
    {kSkeleton, nullptr, "--save-deformed-skeleton", "FILE", "write the deformed skeleton, chibi format",
     [](Options& o, const std::string&, const std::string& v) { o.save_deformed = v; }},
    {kProportions, nullptr, "--head-ratio", "R", "rho_H: height / head length, usually 1.5-5 (default 2.5)",
     [](Options& o, const std::string& f, const std::string& v) { o.head_ratio = to_number(f, v); }},
    {kProportions, nullptr, "--head-ratio-on", "mesh|bones",
     "what rho_H counts: 'mesh' (default) the height over the head's height\n"
     "on the mesh (a quadruped's length over its head's), 'bones' head-bone\n"
     "lengths along the skeleton (Eq. 1 as printed)",
     [](Options& o, const std::string& f, const std::string& v) {
       if (v != "mesh" && v != "bones") usage_error(f + " expects 'mesh' or 'bones', not '" + v + "'");
       o.ratio_on_bones = v == "bones";
     }},
    {kProportions, nullptr, "--body-leg-ratio", "R",
     "rho_BF: body / leg length, usually 0.5-1.5, or 'keep' (default: a human keeps it, a quadruped's "
     "legs scale like its girth)",
     [](Options& o, const std::string& f, const std::string& v) {
       if (v == "keep")
         o.keep_body_leg = true;
       else
         o.body_leg = to_number(f, v);
     }},
    {kProportions, nullptr, "--shoulder-head-ratio", "R",
     "delta_BH: shoulder width / head length, usually 0.3-1, or 'keep' (default: the shoulders and the "
     "girth scale by the square root of the body's factor; a human's at most 0.65)",
     [](Options& o, const std::string& f, const std::string& v) {
       if (v == "keep")
         o.keep_shoulder_head = true;
       else
         o.shoulder_head = to_number(f, v);
     }},
    {kProportions, nullptr, "--head-radius", "R", "radius of the head sphere r_H (default: fitted)",
     [](Options& o, const std::string& f, const std::string& v) { o.head_radius = to_number(f, v); }},
    {kEmphasis, nullptr, "--stretch", "FILE:S", "stretch the vertices listed in FILE along their bones by S (Eq. 10)",
     [](Options& o, const std::string& f, const std::string& v) { o.stretch.push_back(file_factor(f, v)); }},
    {kEmphasis, nullptr, "--enlarge", "FILE:SE",
     "enlarge the vertices listed in FILE across their bones by SE (Eq. 12)\n"
     "(FILE: vertex indices, 0-based, one per line; both repeatable)",
     [](Options& o, const std::string& f, const std::string& v) { o.enlarge.push_back(file_factor(f, v)); }},
    {kEmphasis, nullptr, "--importance", "FILE",
     "one value per vertex line: smoothing importance rho_v (Eq. 9),\n"
     "each in [0, 1e6]",
     [](Options& o, const std::string&, const std::string& v) { o.importance = v; }},
    {kEmphasis, nullptr, "--detail-reduction", "X",
     "fewer details: low-pass the input before skinning with a length of X\n"
     "times its bounding-box diagonal, in [0, 0.1] (default 0: off; 0.005\n"
     "takes a scan's fine relief away, see README)",
     [](Options& o, const std::string& f, const std::string& v) { o.detail_reduction = to_number(f, v); }},
    {kEmphasis, nullptr, "--head-detail", "X",
     "the head's low-pass length over the body's, in [0, 1] (default 0.5;\n"
     "0 keeps the head's details, 1 smooths it like the body)",
     [](Options& o, const std::string& f, const std::string& v) { o.head_detail = to_number(f, v); }},
    {kEmphasis, nullptr, "--weights", "wp,wfH,wfL,ws,wa",
     "energy weights of Eq. 13 (default 1,0.3,0.2,10,1),\n"
     "each in [0, 1e6]",
     [](Options& o, const std::string& f, const std::string& v) {
       const auto w = to_numbers(f, v, 5, "5 comma-separated numbers wp,wfH,wfL,ws,wa");
       o.weights = Weights{};
       o.weights->position = w[0];
       o.weights->head_sphere = w[1];
       o.weights->limb = w[2];
       o.weights->smoothing = w[3];
       o.weights->emphasis = w[4];
       const char* names[] = {"wp", "wfH", "wfL", "ws", "wa"};
       for (std::size_t k = 0; k < 5; ++k)
         if (!(w[k] >= 0 && w[k] <= kMaxWeight))
           usage_error(f + ": " + names[k] + " = " + chibi::io::format_number(w[k]) +
                       " is out of range; energy weights must be in [0, 1e6]");
     }},
    {kEmphasis, nullptr, "--solver", "direct|iterative", "linear solver (default iterative)",
     [](Options& o, const std::string& f, const std::string& v) {
       if (v == "direct")
         o.solver = chibi::SolverKind::direct;
       else if (v == "iterative")
         o.solver = chibi::SolverKind::iterative;
       else
         usage_error(f + " expects direct or iterative, got '" + v + "'");
     }},
    {kOutput, "-o", "--output", "FILE", "the SD mesh (required; must not be the input)",
     [](Options& o, const std::string&, const std::string& v) { o.output = v; }},
    {kOutput, nullptr, "--sample", "human|quadruped", "use a built-in character instead of INPUT",
     [](Options& o, const std::string& f, const std::string& v) {
       if (v != "human" && v != "quadruped") usage_error(f + " expects human or quadruped, got '" + v + "'");
       o.sample = v;
     }},
    {kOutput, nullptr, "--report", "FILE.json", "timings, proportions and warnings as JSON",
     [](Options& o, const std::string&, const std::string& v) { o.report = v; }},
    {kOutput, nullptr, "--preview", "FILE.png", "input and result side by side, front and side views",
     [](Options& o, const std::string&, const std::string& v) { o.preview = v; }},
    {kOutput, nullptr, "--preview-skeleton", nullptr, "draw the skeletons in the preview",
     [](Options& o, const std::string&, const std::string&) { o.preview_skeleton = true; }},
    {kOutput, nullptr, "--preview-weights", "BONE",
     "colour the input by the weight of BONE (a joint name, e.g. elbow_l)",
     [](Options& o, const std::string&, const std::string& v) { o.preview_weights = v; }},
    {kOutput, nullptr, "--preview-size", "WxH", "size of the preview picture (default 1024x512)",
     [](Options& o, const std::string& f, const std::string& v) {
       const auto x = v.find('x');
       long long w = 0, h = 0;
       if (x == std::string::npos || !chibi::io::parse_integer(std::string_view(v).substr(0, x), w) ||
           !chibi::io::parse_integer(std::string_view(v).substr(x + 1), h) || w < 64 || h < 64 || w > 8192 || h > 8192)
         usage_error(f + " expects WxH between 64 and 8192, got '" + v + "'");
       o.preview_w = static_cast<int>(w);
       o.preview_h = static_cast<int>(h);
     }},
    {kOutput, nullptr, "--save-input", "FILE", "also write the input mesh as read (e.g. the built-in sample)",
     [](Options& o, const std::string&, const std::string& v) { o.save_input = v; }},
    {kOutput, nullptr, "--threads", "N", "threads of the parallel loops (default 0: the hardware's)",
     [](Options& o, const std::string& f, const std::string& v) {
       long long n = -1;
       if (!chibi::io::parse_integer(v, n) || n < 0 || n > 4096)
         usage_error(f + " expects a whole number of threads from 0 (the hardware's) to 4096, got '" + v + "'");
       o.threads = static_cast<int>(n);
     }},
    {kOutput, "-q", "--quiet", nullptr, "no progress or warnings on stderr",
     [](Options& o, const std::string&, const std::string&) { o.quiet = true; }},
    {kOutput, "-v", "--verbose", nullptr, "progress on stderr even when it is not a terminal",
     [](Options& o, const std::string&, const std::string&) { o.verbose = true; }},
    {kOutput, "-h", "--help", nullptr, "this text",
     [](Options& o, const std::string&, const std::string&) { o.help = true; }},
    {kBatch, nullptr, "--batch", "IN_DIR",
     "stylize every file of IN_DIR chibify reads into the folder -o OUT_DIR\n"
     "(OUT_DIR/<stem>.<ext>; created if missing); one JSON line per\n"
     "character on stdout in sorted order, then a summary; exit 0 when all\n"
     "succeeded, 1 when one failed; --preview, --report and --save-* take\n"
     "a suffix (OUT_DIR/<stem><suffix>, e.g. --preview .png); the other\n"
     "flags go to every character",
     [](Options& o, const std::string&, const std::string& v) { o.batch = v; }},
    {kBatch, nullptr, "--jobs", "N", "characters at once (default 0: the core count)",
     [](Options& o, const std::string& f, const std::string& v) {
       long long n = -1;
       if (!chibi::io::parse_integer(v, n) || n < 0 || n > 256)
         usage_error(f + " expects a whole number from 0 (the core count) to 256, got '" + v + "'");
       o.jobs = static_cast<int>(n);
     }},
    {kBatch, nullptr, "--format", "EXT", "the SD meshes' format: obj (default), off, ply, stl, glb or gltf",
     [](Options& o, const std::string&, const std::string& v) { o.format = v; }},
};

std::string usage_text() {
  std::string s =
      "usage: chibify INPUT -o OUTPUT [options]\n"
      "       chibify --sample human|quadruped -o OUTPUT [options]\n"
      "       chibify --batch IN_DIR -o OUT_DIR [--jobs N] [--format EXT] [options]\n\n"
      "Turns a character mesh (OBJ, OFF, PLY, STL, glTF) into its super-deformed version. OUTPUT gets the\n"
      "format of its extension; UVs, normals, groups and materials are kept. A .glb or .gltf\n"
      "OUTPUT is a skinned glTF 2.0 mesh, +Y up: the SD skeleton in its rest pose, the bone\n"
      "weights (4 per vertex), normals, UVs and the OBJ's materials and textures, embedded.\n\n";
  constexpr std::size_t column = 29;  // where the help text starts
  const char* group = nullptr;
  for (const Flag& f : kFlags) {
    if (group != f.group) s.append(f.group).append("\n");
    group = f.group;
    std::string label = std::string("  ") + (f.short_name ? std::string(f.short_name) + ", " : "") + f.name;
    if (f.value) label.append(" ").append(f.value);
    label.append(label.size() < column ? column - label.size() : 2, ' ');
    for (const std::string_view line : split(f.help, '\n')) {
      s.append(label).append(line).append("\n");
      label.assign(column, ' ');
    }
  }
  return s;
}

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const Flag* flag = nullptr;
    for (const Flag& f : kFlags)
      if (a == f.name || (f.short_name && a == f.short_name)) flag = &f;
    if (flag) {
      if (flag->value && i + 1 >= argc) usage_error(a + " needs a value");
      flag->set(o, a, flag->value ? argv[++i] : "");
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else if (o.input.empty()) {
      o.input = a;
    } else {
      usage_error("more than one input file ('" + o.input + "' and '" + a + "')");
    }
  }
  return o;
}

// ---- checks before any work ------------------------------------------------------------------

// Where a path leads: its symbolic links followed, even a dangling one (the file it will create).
fs::path resolved(fs::path p) {
  std::error_code ec;
  for (int k = 0; k < 40 && fs::is_symlink(p, ec); ++k) {
    const fs::path t = fs::read_symlink(p, ec);
    if (ec) break;
    p = t.is_absolute() ? t : p.parent_path() / t;
  }
  return fs::weakly_canonical(p, ec);
}

// Whether two paths are one file: std::filesystem::equivalent when both exist (hard links,
// symbolic links, ..), else the same resolved path (e.g. a dangling link to the other output).
bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return resolved(a) == resolved(b);
}

// Whether a path's extension is a mesh format of chibi::io::format_from_path.
bool is_mesh_path(const std::string& path) {
  try {
    (void)chibi::io::format_from_path(path);
    return true;
  } catch (const chibi::Error&) {
    return false;
  }
}

// Everything that can be checked on the options alone; throws the usage error.
void check(const Options& o) {
  if (o.output.empty()) usage_error("no output file (-o OUTPUT)");
  if (o.jobs || !o.format.empty()) usage_error("--jobs and --format go with --batch IN_DIR");
  if (o.input.empty() && o.sample.empty()) usage_error("no input file (or --sample human|quadruped)");
  if (!o.input.empty() && !o.sample.empty()) usage_error("give either INPUT or --sample, not both");
  std::vector<std::pair<std::string, std::string>> read = {
      {o.input, "the input"}, {o.skeleton, "the skeleton file"}, {o.importance, "the importance file"}};
  for (const auto& l : o.stretch) read.emplace_back(l.first, "a vertex list (--stretch)");
  for (const auto& l : o.enlarge) read.emplace_back(l.first, "a vertex list (--enlarge)");
  const std::pair<const char*, std::string> written[] = {{"-o", o.output},
                                                         {"--preview", o.preview},
                                                         {"--report", o.report},
                                                         {"--save-skeleton", o.save_skeleton},
                                                         {"--save-deformed-skeleton", o.save_deformed},
                                                         {"--save-input", o.save_input}};
  for (std::size_t k = 0; k < std::size(written); ++k) {
    const auto& [flag, path] = written[k];
    if (path.empty()) continue;
    for (const auto& [in, what] : read)
      if (!in.empty() && same_file(in, path))
        usage_error("'" + path + "' is " + what + "; an output must not overwrite it");
    for (std::size_t j = 0; j < k; ++j)
      if (!written[j].second.empty() && same_file(written[j].second, path))
        usage_error("'" + path + "' is given to both " + written[j].first + " and " + flag);
    const fs::path folder = fs::path(path).parent_path();
    std::error_code ec;
    if (!folder.empty() && !fs::is_directory(folder, ec))
      chibi::fail(chibi::ErrorCode::io_error, "chibify", flag, ": cannot write '", path, "': the folder '",
                  folder.string(), "' does not exist");
  }
  const std::pair<const char*, std::optional<double>> ratios[] = {
      {"--head-ratio", o.head_ratio}, {"--body-leg-ratio", o.body_leg}, {"--shoulder-head-ratio", o.shoulder_head}};
  for (const auto& [flag, r] : ratios)
    if (r && *r > kMaxRatio)
      usage_error(std::string(flag) + " " + chibi::io::format_number(*r) + " is out of range; ratios must be <= 1e6");
  if (!chibi::io::is_gltf_path(o.output) && !is_mesh_path(o.output))  // an unknown extension fails here
    chibi::fail(chibi::ErrorCode::unsupported, "chibify", "-o: unknown extension '",
                fs::path(o.output).extension().string(), "' of '", o.output,
                "' (expected .obj, .off, .ply, .stl, .glb or .gltf)");
  if (!o.save_input.empty()) (void)chibi::io::format_from_path(o.save_input);
}

// ---- the working frame -----------------------------------------------------------------------

// chibi works Y-up: R is the rotation taking the user's up axis to +Y (rows: a, up, a x up).
struct Frame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // input -> working

  explicit Frame(chibi::Axis up) {
    const Eigen::Vector3d u = chibi::axis_vector<double>(up);
    const Eigen::Vector3d a = std::abs(u.x()) > 0.5 ? u.cross(Eigen::Vector3d::UnitZ()) : Eigen::Vector3d::UnitX();
    R.row(0) = a.transpose();
    R.row(1) = u.transpose();
    R.row(2) = a.cross(u).transpose();
  }
  template <class M>
  M to_work(const M& V) const {
    return (V * R.transpose()).eval();
  }
  template <class M>
  M to_input(const M& V) const {
    return (V * R).eval();
  }
  chibi::Skeleton<double> skel_to_input(chibi::Skeleton<double> s) const {
    for (auto& j : s.joints) j.position = R.transpose() * j.position;
    return s;
  }
  chibi::Skeleton<double> skel_to_work(chibi::Skeleton<double> s) const {
    for (auto& j : s.joints) j.position = R * j.position;
    return s;
  }
  // The input's axis `a` in the working frame.
  chibi::Axis axis_to_work(chibi::Axis a) const {
    const Eigen::Vector3d w = R * chibi::axis_vector<double>(a);
    for (const chibi::Axis b : {chibi::Axis::pos_x, chibi::Axis::neg_x, chibi::Axis::pos_y, chibi::Axis::neg_y,
                                chibi::Axis::pos_z, chibi::Axis::neg_z})
      if (chibi::axis_vector<double>(b).dot(w) > 0.5) return b;
    return a;  // not reached: R permutes the axes
  }
};

// Progress goes to a terminal (or with --verbose); a script sees only warnings, the summary and errors.
struct Log {
  bool show = false;
  void operator()(const std::string& s) const {
    if (show) std::cerr << "chibify: " << s << "\n";
  }
};

// ---- load ------------------------------------------------------------------------------------

struct Input {
  chibi::io::MeshFile file;                                // as read, in the input's frame
  chibi::MeshData<double> mesh;                            // working frame
  std::optional<chibi::Skeleton<double>> sample_skeleton;  // working frame
  std::optional<chibi::io::GltfModel> gltf;                // a .glb / .gltf input: its materials, skin, warnings
  double ms = 0;
};

Input load(const Options& o, const Frame& frame, const Log& log) {
  const auto t = clock_type::now();
  Input in;
  if (!o.sample.empty()) {
    log("generating the sample " + o.sample);
    auto s = o.sample == "human" ? chibi::samples::human<double>() : chibi::samples::quadruped<double>();
    in.file = chibi::io::make_mesh_file(frame.to_input(s.mesh.V), s.mesh.F);
    in.sample_skeleton = std::move(s.skeleton);
  } else {
    log("reading " + o.input);
    if (chibi::io::is_gltf_path(o.input)) {
      in.gltf = chibi::io::read_gltf(o.input);
      in.file = chibi::io::gltf_mesh_file(*in.gltf);
    } else {
      in.file = chibi::io::read_mesh(o.input);
    }
  }
  in.mesh.V = frame.to_work(in.file.V);
  in.mesh.F = in.file.F;
  if (in.mesh.V.rows() == 0 || in.mesh.F.rows() == 0)
    chibi::fail(chibi::ErrorCode::invalid_mesh, "chibify", o.input.empty() ? o.sample : o.input, " has no triangles");
  in.ms = chibi::elapsed_ms(t);
  return in;
}

// ---- parameters ------------------------------------------------------------------------------

// The non-comment, non-blank lines of a list file given to `flag`, each parsed by `parse`
// (false: a bad line, reported as not being `expected`).
template <class T, class Parse>
std::vector<T> read_list(const std::string& path, const char* flag, const std::string& expected, Parse parse) {
  const std::string where = std::string("chibify ") + flag;
  const std::string text = chibi::io::read_file(path, where.c_str());
  std::vector<T> out;
  std::size_t line_no = 0;
  for (const std::string_view line : split(text, '\n')) {
    ++line_no;
    const std::string_view t = trim(line.substr(0, line.find('#')));
    if (t.empty()) continue;
    T x{};
    if (!parse(t, x))
      chibi::fail(chibi::ErrorCode::parse_error, where.c_str(), path, " line ", line_no, ": '", t, "' is not ",
                  expected);
    out.push_back(x);
  }
  return out;
}

std::vector<int> read_vertex_list(const std::string& path, const char* flag, Eigen::Index n) {
  const auto v =
      read_list<int>(path, flag, "a vertex index in [0, " + std::to_string(n) + ")", [n](std::string_view t, int& x) {
        long long y = -1;
        if (!chibi::io::parse_integer(t, y) || y < 0 || y >= n) return false;
        x = static_cast<int>(y);
        return true;
      });
  if (v.empty()) chibi::fail(chibi::ErrorCode::parse_error, "chibify", flag, ": ", path, " lists no vertices");
  return v;
}

Eigen::VectorXd read_importance(const std::string& path, Eigen::Index n) {
  auto vals = read_list<double>(path, "--importance", "a number in [0, 1e6]", [](std::string_view t, double& x) {
    return chibi::io::parse_number(t, x) && x >= 0 && x <= kMaxWeight;
  });
  if (static_cast<Eigen::Index>(vals.size()) != n)
    chibi::fail(chibi::ErrorCode::parse_error, "chibify --importance", path, " has ", vals.size(),
                " values but the mesh has ", n, " vertices");
  return Eigen::Map<Eigen::VectorXd>(vals.data(), n);
}

chibi::StylizeParams<double> parameters(const Options& o, Eigen::Index vertices) {
  chibi::StylizeParams<double> p;
  p.proportions.head_ratio = o.head_ratio.value_or(2.5);
  p.biped_ratio_on_mesh = p.quadruped_ratio_along_length = !o.ratio_on_bones;
  p.proportions.body_leg_ratio = o.body_leg;
  p.proportions.shoulder_head_ratio = o.shoulder_head;
  p.proportions.up = chibi::Axis::pos_y;  // the working frame
  p.head_radius = o.head_radius;
  if (o.detail_reduction) p.detail_reduction = *o.detail_reduction;
  if (o.head_detail) p.head_detail_reduction = *o.head_detail;
  p.solver = o.solver;
  if (o.weights) p.weights = *o.weights;
  for (const auto& [f, s] : o.stretch) p.stretch.push_back({read_vertex_list(f, "--stretch", vertices), s});
  for (const auto& [f, s] : o.enlarge) p.enlarge.push_back({read_vertex_list(f, "--enlarge", vertices), s});
  if (!o.importance.empty()) p.importance = read_importance(o.importance, vertices);
  return p;
}

// ---- skeleton --------------------------------------------------------------------------------

struct Rig {
  chibi::Skeleton<double> skeleton;  // working frame
  std::optional<double> embed_ms;    // when it was embedded
  std::vector<std::string> warnings;
  const char* source = "embedded";                   // "file", "sample", "embedded" or "gltf_skin"
  std::optional<chibi::io::GltfRig> gltf_rig;        // a skinned glTF input's own rig (chibi/io/gltf_rig.hpp)
  std::optional<chibi::io::GltfSkin> gltf_skin;      // its skin, working frame
  std::vector<chibi::io::GltfAnimation> gltf_clips;  // its animations, working frame
};

// A skinned glTF input's skin mapped onto the template (names, else topology); false with a
// warning when it cannot be, and the skeleton is embedded.
bool gltf_skin_rig(const Options& o, const Frame& frame, const Input& in, Rig& rig, const Log& log) {
  if (!in.gltf || !in.gltf->skin) return false;
  chibi::io::GltfSkin skin = *in.gltf->skin;
  std::vector<chibi::io::GltfAnimation> clips = in.gltf->animations;
  chibi::io::rotate_gltf_skin(skin, clips, frame.R);
  const auto kind = o.templ && *o.templ == chibi::TemplateKind::quadruped ? chibi::TemplateKind::quadruped
                                                                          : chibi::TemplateKind::human;
  try {
    rig.gltf_rig = chibi::io::map_gltf_rig(skin, in.mesh.V, kind);
  } catch (const chibi::Error& e) {
    rig.warnings.push_back(std::string("the skin of ") + o.input + " is not used, a skeleton is embedded: " + e.what());
    return false;
  }
  log("using the input's skin (" + rig.gltf_rig->convention + ", " + std::to_string(skin.names.size()) + " joints)");
  rig.skeleton = rig.gltf_rig->skeleton;
  rig.gltf_skin = std::move(skin);
  rig.gltf_clips = std::move(clips);
  rig.source = "gltf_skin";
  return true;
}

Rig skeleton(const Options& o, const Frame& frame, const Input& in, const Log& log) {
  Rig rig;
  const bool automatic = !o.templ || *o.templ == chibi::TemplateKind::automatic;
  if (!o.skeleton.empty()) {
    log("reading the skeleton " + o.skeleton);
    const Eigen::Vector3d up = frame.R.transpose() * Eigen::Vector3d::UnitY();  // in the input's frame
    rig.skeleton = frame.skel_to_work(
        chibi::io::read_skeleton<double>(o.skeleton, automatic ? chibi::TemplateKind::human : *o.templ, up));
    rig.source = "file";
  } else if (in.sample_skeleton) {
    rig.skeleton = *in.sample_skeleton;
    rig.source = "sample";
  } else if (!gltf_skin_rig(o, frame, in, rig, log)) {
    log("embedding a skeleton");
    const auto t = clock_type::now();
    chibi::EmbedOptions<double> eo;
    if (o.front) eo.front = frame.axis_to_work(*o.front);
    for (const auto& [name, pos] : o.hints) eo.hints[name] = frame.R * pos;
    auto er = chibi::embed(in.mesh, automatic ? chibi::TemplateKind::automatic : *o.templ, eo);
    rig.embed_ms = chibi::elapsed_ms(t);
    rig.skeleton = std::move(er.skeleton);
    log(std::string("embedded the ") + chibi::to_string(rig.skeleton.kind) + " template" +
        (er.why.empty() ? "" : " (" + er.why + ")"));
    rig.warnings = std::move(er.warnings);
  }
  return rig;
}

// The column of the weight matrix of the bone --preview-weights names, or -1 without it.
int preview_bone(const Options& o, const chibi::Skeleton<double>& s) {
  if (o.preview.empty() || o.preview_weights.empty()) return -1;
  const auto bones = s.bones();
  std::string names;
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const auto& joint = s.joints[static_cast<std::size_t>(bones[b].child)];
    if (joint.name == o.preview_weights) return static_cast<int>(b);
    names += (names.empty() ? "" : " ") + joint.name;
  }
  usage_error("--preview-weights: no bone ends at a joint named '" + o.preview_weights + "' (bones: " + names + ")");
}

// Stops (exit 2, nothing written) when the skeleton does not fit the mesh, unless --trust-skeleton:
// one line, the first finding (it names the joint and the fix).
void check_trust(const Options& o, const chibi::SkeletonTrust<double>& trust) {
  if (trust.trusted() || o.trust_skeleton) return;
  const std::size_t more = trust.findings.size() - 1;
  chibi::fail(chibi::ErrorCode::invalid_skeleton, "chibify",
              "the skeleton does not fit the mesh: ", trust.findings.front().message,
              more ? " (and " + std::to_string(more) + " more finding" + (more > 1 ? "s" : "") + ")" : "");
}

// ---- outputs ---------------------------------------------------------------------------------

struct OutputFile {
  std::string path, bytes;
  const char* where;
};

std::string mesh_bytes(const std::string& path, const chibi::io::MeshFile& m) {
  switch (chibi::io::format_from_path(path)) {
    case chibi::io::Format::obj:
      return chibi::io::write_obj_string(m);
    case chibi::io::Format::off:
      return chibi::io::write_off_string(m);
    case chibi::io::Format::ply:
      return chibi::io::write_ply_string(m);
    case chibi::io::Format::stl:
      return chibi::io::write_stl_string(m);
  }
  return {};
}

// The preview picture as PNG bytes: input and result, front and side views.
std::string preview_png(const Options& o, const Input& in, const Rig& rig, const chibi::Stylizer<double>& st,
                        const chibi::StylizeResult<double>& res, const chibi::StylizeParams<double>& p, int bone) {
  const chibi::MeshData<double> after{res.V, in.mesh.F};
  auto before_item =
      o.preview_skeleton ? chibi::render::preview_item(in.mesh, rig.skeleton) : chibi::render::preview_item(in.mesh);
  auto after_item = o.preview_skeleton ? chibi::render::preview_item(after, res.deformed_skeleton)
                                       : chibi::render::preview_item(after);
  if (bone >= 0)
    for (Eigen::Index i = 0; i < in.mesh.V.rows(); ++i)
      before_item.colors.push_back(chibi::render::weight_color(st.weights()(i, bone)));
  for (const auto* marks : {&p.stretch, &p.enlarge})
    for (const auto& e : *marks)
      for (auto* item : {&before_item, &after_item})
        item->marked.insert(item->marked.end(), e.vertices.begin(), e.vertices.end());
  chibi::render::PreviewOptions po;
  po.width = o.preview_w;
  po.height = o.preview_h;
  po.fit_content = true;
  const auto png = chibi::render::encode_png(chibi::render::preview({before_item, after_item}, po));
  return std::string(png.begin(), png.end());
}

// The SD character as glTF (.glb or .gltf): the working frame is +Y up, as glTF wants; the
// deformed skeleton in its rest pose, the bone weights, the input's UVs and OBJ materials.
std::string gltf_bytes(const std::string& path, const Input& in, const Rig& rig, const chibi::Stylizer<double>& st,
                       const chibi::StylizeResult<double>& res, std::vector<std::string>& warnings) {
  const chibi::io::GltfSurface surface = in.gltf ? in.gltf->surface : chibi::io::gltf_surface(in.file, &warnings);
  chibi::io::GltfOptions go;
  if (in.gltf) {  // a glTF input's extras (asset, scene, mesh, primitives, skin) go through
    go.extras = in.gltf->extras;
    go.extensions_required = in.gltf->extensions_required;
  }
  if (rig.gltf_rig) {  // the input's own joints (names, hierarchy, rest rotations, extras) in the
                       // SD rest pose, its own weights, its clips
    auto sd = chibi::io::sd_gltf_rig(*rig.gltf_rig, *rig.gltf_skin, res.deformed_skeleton, rig.gltf_clips);
    go.weights_per_joint = true;
    go.joint_extras = rig.gltf_skin->extras;
    go.joint_rotations = std::move(sd.rotation);
    go.joint_scales = std::move(sd.scale);
    go.animations = std::move(sd.animations);
    return chibi::io::write_gltf_string(chibi::io::gltf_container_from_path(path), res.V, in.mesh.F, sd.joints,
                                        rig.gltf_skin->W, surface, go);
  }
  go.extras.skin.clear();  // the skin is chibi's own, not the input's
  return chibi::io::write_gltf_string(chibi::io::gltf_container_from_path(path), res.V, in.mesh.F,
                                      res.deformed_skeleton, st.weights(), surface, go);
}

// Every output but the report, encoded: the SD mesh first.
std::vector<OutputFile> outputs(const Options& o, const Frame& frame, const Input& in, const Rig& rig,
                                const chibi::Stylizer<double>& st, const chibi::StylizeResult<double>& res,
                                std::vector<std::string>& warnings) {
  std::vector<OutputFile> files;
  if (chibi::io::is_gltf_path(o.output)) {
    files.push_back({o.output, gltf_bytes(o.output, in, rig, st, res, warnings), "write_gltf"});
  } else {
    const Eigen::MatrixXd V = frame.to_input(chibi::Positions<double>(res.V));
    files.push_back({o.output, mesh_bytes(o.output, chibi::io::with_positions(in.file, V)), "write_mesh"});
  }
  if (!o.save_input.empty()) files.push_back({o.save_input, mesh_bytes(o.save_input, in.file), "write_mesh"});
  if (!o.save_skeleton.empty())
    files.push_back(
        {o.save_skeleton, chibi::io::write_skeleton_string(frame.skel_to_input(rig.skeleton)), "write_skeleton"});
  if (!o.save_deformed.empty())
    files.push_back({o.save_deformed, chibi::io::write_skeleton_string(frame.skel_to_input(res.deformed_skeleton)),
                     "write_skeleton"});
  return files;
}

// ---- report ----------------------------------------------------------------------------------

void proportions(examples::JsonWriter& js, const char* key, const chibi::Proportions<double>& q) {
  js.key(key).begin_object();
  js.field("head_ratio", q.head_ratio)
      .field("body_leg_ratio", q.body_leg_ratio)
      .field("shoulder_head_ratio", q.shoulder_head_ratio);
  js.end_object();
}

// timings: the CLI's stages in order (load, embed, weights, assemble, solve, preview, write, total).
std::string report_json(const chibi::StylizeReport<double>& r,
                        const std::vector<std::pair<const char*, double>>& timings, const Rig& rig) {
  examples::JsonWriter js(2);  // the top level and the groups one member a line
  js.begin_object().field("vertices", r.vertices).field("faces", r.faces).field("threads", chibi::thread_count());
  js.key("timings_ms").begin_object();
  for (const auto& [stage, ms] : timings) js.field(stage, ms);
  js.end_object();
  js.key("proportions").begin_object();
  proportions(js, "input", r.input);
  proportions(js, "requested", r.requested);
  proportions(js, "achieved", r.achieved);
  js.end_object();
  // measured on the meshes themselves (the proportions above are the skeleton's)
  js.key("mesh")
      .begin_object()
      .field("input_head_ratio", r.mesh_input_head_ratio)
      .field("head_ratio", r.mesh_head_ratio)
      .end_object();
  js.field("template", chibi::to_string(rig.skeleton.kind)).field("skeleton_source", rig.source);
  if (rig.gltf_rig) {  // which joint of the input's skin became which template joint
    js.field("rig_convention", rig.gltf_rig->convention).key("rig_mapping").begin_object();
    for (std::size_t t = 0; t < rig.skeleton.joints.size(); ++t) {
      const int j = rig.gltf_rig->rig_joint[t];
      js.field(rig.skeleton.joints[t].name, j < 0 ? std::string() : rig.gltf_skin->names[static_cast<std::size_t>(j)]);
    }
    js.end_object();
  }
  // the skeleton against the mesh (chibi/weights/trust.hpp); findings only with --trust-skeleton
  js.key("skeleton_trust").begin_object().field("trusted", r.trust.trusted());
  js.key("measurements").begin_array();
  for (const auto& m : r.trust.measurements) {
    js.begin_object().field("check", chibi::to_string(m.check)).field("joint", m.joint).field("value", m.value);
    js.field("low", m.low).field("high", m.high).field("passed", m.passed()).end_object();
  }
  js.end_array().key("findings").begin_array();
  for (const auto& f : r.trust.findings) js.value(f.message);
  js.end_array().end_object();
  js.key("warnings").begin_array();
  for (const auto* list : {&rig.warnings, &r.warnings})
    for (const auto& w : *list) js.value(w);
  js.end_array().end_object();
  return js.str();
}

// ---- run -------------------------------------------------------------------------------------

// The CLI's stages from the library's timings: weights, assemble (+ factorize), solve (+ skin, targets).
void add_stylize_timings(std::vector<std::pair<const char*, double>>& timings, const chibi::Timings& t) {
  auto sum = [&t](std::initializer_list<const char*> names) {
    double ms = 0;
    for (const char* n : names)
      if (const auto it = t.find(n); it != t.end()) ms += it->second;
    return ms;
  };
  timings.emplace_back("weights", sum({"weights"}));
  timings.emplace_back("assemble", sum({"assemble", "factorize"}));
  timings.emplace_back("solve", sum({"skin", "targets", "solve"}));
}

// Writes the files in order; returns the milliseconds taken.
double write_files(const std::vector<OutputFile>& files, const Log& log) {
  const auto t = clock_type::now();
  for (const auto& f : files) {
    log("writing " + f.path);
    chibi::io::write_file_atomic(f.path, f.bytes, f.where);
  }
  return chibi::elapsed_ms(t);
}

void summary(const Options& o, const Log& log, const Rig& rig, const chibi::StylizeReport<double>& r, double total_ms) {
  if (o.quiet) return;
  for (const auto* list : {&rig.warnings, &r.warnings})
    for (const auto& w : *list) std::cerr << "chibify: warning: " << w << "\n";
  if (log.show)
    std::cerr << "chibify: wrote " << o.output << " (" << r.vertices << " vertices; head ratio " << r.input.head_ratio
              << " -> " << r.achieved.head_ratio << ", on the mesh " << r.mesh_input_head_ratio << " -> "
              << r.mesh_head_ratio << ") in " << static_cast<long>(total_ms) << " ms\n";
}

int run(const Options& o) {
  const auto t_start = clock_type::now();
  const Log log{!o.quiet && (o.verbose || ::isatty(2))};
  check(o);
  const Frame frame(o.up);
  const Input in = load(o, frame, log);
  auto p = parameters(o, in.mesh.V.rows());
  Rig rig = skeleton(o, frame, in, log);
  if (o.keep_body_leg || o.keep_shoulder_head) {  // the paper's "keep": the input skeleton's values
    const auto kept = chibi::measure_proportions(rig.skeleton);
    if (o.keep_body_leg) p.proportions.body_leg_ratio = kept.body_leg_ratio;
    if (o.keep_shoulder_head) p.proportions.shoulder_head_ratio = kept.shoulder_head_ratio;
  }
  if (in.gltf) rig.warnings.insert(rig.warnings.begin(), in.gltf->warnings.begin(), in.gltf->warnings.end());
  const int bone = preview_bone(o, rig.skeleton);

  log(std::string(rig.gltf_rig ? "folding the skin's weights onto the bones (" : "computing bone weights (") +
      std::to_string(in.mesh.V.rows()) + " vertices, " + std::to_string(rig.skeleton.bone_count()) + " bones)");
  chibi::Stylizer<double> st = rig.gltf_rig ? chibi::Stylizer<double>(in.mesh, rig.skeleton, rig.gltf_rig->W)
                                            : chibi::Stylizer<double>(in.mesh, rig.skeleton);
  check_trust(o, st.trust());
  log("solving");
  const auto res = [&] {
    try {
      return st.run(p);
    } catch (const chibi::SolverError& e) {
      if (o.solver != chibi::SolverKind::iterative ||
          std::string(e.what()).find("did not converge") == std::string::npos)
        throw;
      chibi::fail(chibi::ErrorCode::solver_failure, "chibify", e.what(), "; try --solver direct");
    }
  }();
  std::vector<std::pair<const char*, double>> timings = {{"load", in.ms}};
  if (rig.embed_ms) timings.emplace_back("embed", *rig.embed_ms);
  add_stylize_timings(timings, res.report.timings_ms);

  auto t = clock_type::now();
  std::vector<OutputFile> files = outputs(o, frame, in, rig, st, res, rig.warnings);
  const double encode_ms = chibi::elapsed_ms(t);
  if (!o.preview.empty()) {
    log("rendering " + o.preview);
    t = clock_type::now();
    files.push_back({o.preview, preview_png(o, in, rig, st, res, p, bone), "write_png"});
    timings.emplace_back("preview", chibi::elapsed_ms(t));
  }
  // nothing has been written so far
  timings.emplace_back("write", encode_ms + write_files(files, log));
  const double total_ms = chibi::elapsed_ms(t_start);
  timings.emplace_back("total", total_ms);
  if (!o.report.empty()) chibi::io::write_file_atomic(o.report, report_json(res.report, timings, rig), "chibify");
  summary(o, log, rig, res.report, total_ms);
  return 0;
}

// ---- batch (examples/chibify/batch.hpp) ------------------------------------------------------

// What chibify --batch needs of this file: the flags, which files are characters (those load() reads),
// the checks.
chibify::BatchTool batch_tool() {
  chibify::BatchTool tool;
  for (const Flag& f : kFlags) tool.flags.push_back({f.name, f.short_name ? f.short_name : "", f.value != nullptr});
  tool.reads = [](const std::string& name) { return is_mesh_path(name) || chibi::io::is_gltf_path(name); };
  tool.check = [](const std::vector<std::string>& args) {
    std::vector<char*> argv = {const_cast<char*>("chibify")};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    check(parse_args(static_cast<int>(argv.size()), argv.data()));
  };
  return tool;
}

// ---- signals -------------------------------------------------------------------------------

// SIGINT, SIGTERM, SIGHUP: remove the temporary files in flight, then end as the signal would.
void on_signal(int sig) {
  chibi::io::remove_temporaries();  // async-signal-safe: unlink() only
  ::signal(sig, SIG_DFL);
  ::raise(sig);  // delivered when the handler returns
}

void install_signal_handlers() {
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;  // e.g. under nohup
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    for (const int other : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&sa.sa_mask, other);
    ::sigaction(sig, &sa, nullptr);
  }
}

}  // namespace

int main(int argc, char** argv) {
  install_signal_handlers();
  try {
    if (argc <= 1) {
      std::cerr << usage_text();
      return 2;
    }
    const Options o = parse_args(argc, argv);
    if (o.help) {
      std::cout << usage_text();
      return 0;
    }
    if (!o.batch.empty()) {
      if (!o.input.empty() || !o.sample.empty()) usage_error("--batch reads IN_DIR: give no INPUT and no --sample");
      return chibify::run_batch({o.batch, o.output, o.format, o.jobs.value_or(0)}, argc, argv, batch_tool());
    }
    chibi::set_thread_count(o.threads);
    return run(o);
  } catch (const std::exception& e) {
    std::cerr << chibify::error_line(e.what()) << "\n";
    return 2;
  }
}
