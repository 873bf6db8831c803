// chibi-bench: runs every stage several times on the test characters and the built-in samples
// and prints a table of medians (and minima) in milliseconds.
//
//   chibi-bench [--runs N] [--mesh FILE] [--json FILE] [--scaling] [--no-samples] [--threads N]
//
// Each mesh is measured in a child process (fork), so its peak resident memory is its own.
#include <chibi/chibi.hpp>
#include <chibi/embed/embed.hpp>
#include <chibi/error.hpp>
#include <chibi/geometry/parallel.hpp>
#include <chibi/io/file.hpp>
#include <chibi/io/io.hpp>
#include <chibi/io/number.hpp>
#include <chibi/render/preview.hpp>
#include <chibi/samples/samples.hpp>

#include "common/json.hpp"

#include <sys/resource.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

namespace {

// Table 1 of Shen et al. 2012: optimization time per vertex on their i7 3.5 GHz with TAUCS
// (armadillo 25,273 vertices in 16.287 s).
constexpr double kPaperMsPerVertex = 16287.0 / 25273.0;

const std::vector<std::string> kStages = {"load",
                                          "embed",
                                          "weights",
                                          "assemble",
                                          "solve",
                                          "write",
                                          "total",
                                          "resolve_head_ratio",
                                          "resolve_shoulder_head_ratio",
                                          "slider_head_ratio",
                                          "render"};

struct Stat {
  double median = 0, min = 0;
};

Stat stat(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return {n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front()};
}

double time_ms(const std::function<void()>& f) {
  const auto t0 = clock_type::now();
  f();
  return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}

struct Input {
  std::string name;
  fs::path path;       // empty for samples
  std::string sample;  // "human" / "quadruped" for samples
};

struct Result {
  std::string name;
  long vertices = 0;
  double peak_rss_mb = 0;
  std::map<std::string, Stat> stages;
  std::string error;
};

std::string file_extension(const Input& in) {
  return in.path.empty() ? std::string(".obj") : in.path.extension().string();
}

// Runs the measurements of one mesh (in the child process).
Result measure(const Input& in, int runs) {
  Result r;
  r.name = in.name;
  chibi::io::MeshFile file;
  std::vector<double> t_load, t_embed, t_weights, t_assemble, t_solve, t_write, t_rh, t_rs, t_slide, t_render;
  chibi::Skeleton<double> skel;
  chibi::MeshData<double> mesh;
  for (int k = 0; k < runs; ++k) {
    t_load.push_back(time_ms([&] {
      if (in.path.empty()) {
        auto s = in.sample == "human" ? chibi::samples::human<double>() : chibi::samples::quadruped<double>();
        file = chibi::io::make_mesh_file(s.mesh.V, s.mesh.F);
      } else {
        file = chibi::io::read_mesh(in.path);
      }
    }));
  }
  mesh.V = file.V;
  mesh.F = file.F;
  r.vertices = static_cast<long>(mesh.V.rows());
  for (int k = 0; k < runs; ++k) {
    t_embed.push_back(time_ms([&] { skel = chibi::embed(mesh, chibi::TemplateKind::automatic).skeleton; }));
  }
  const auto tmp = fs::temp_directory_path() / ("chibi-bench-" + std::to_string(::getpid()) + file_extension(in));
  for (int k = 0; k < runs; ++k) {
    std::unique_ptr<chibi::Stylizer<double>> st;
    t_weights.push_back(time_ms([&] { st = std::make_unique<chibi::Stylizer<double>>(mesh, skel); }));
    chibi::StylizeParams<double> p;
    p.proportions.head_ratio = 2.5;
    auto res = st->run(p);
    // the first run's low-pass of the rest shape (StylizeParams::detail_reduction) is set-up: with the weights
    t_weights.back() += res.report.timings_ms["detail"];
    t_assemble.push_back(res.report.timings_ms["assemble"] + res.report.timings_ms["factorize"]);
    t_solve.push_back(res.report.timings_ms["skin"] + res.report.timings_ms["targets"] +
                      res.report.timings_ms["solve"]);
    // a slider: the result is passed back in, so its storage is re-used (Stylizer::run(p, out))
    p.proportions.head_ratio = 3.0;
    t_rh.push_back(time_ms([&] { st->run(p, res); }));
    p.proportions.shoulder_head_ratio = 0.6;
    t_rs.push_back(time_ms([&] { st->run(p, res); }));
    // dragging a slider: rho_H from 3 down to 2.5 and up again in steps of 0.05, a run per step
    for (int step = 1; step <= 20; ++step) {
      p.proportions.head_ratio = 3.0 - 0.05 * (step <= 10 ? step : 20 - step);
      t_slide.push_back(time_ms([&] { st->run(p, res); }));
    }
    t_write.push_back(time_ms([&] { chibi::io::write_mesh(tmp, file, res.V); }));
    chibi::MeshData<double> after{res.V, mesh.F};
    t_render.push_back(time_ms([&] {
      chibi::render::PreviewOptions po;
      po.width = 1024;
      po.height = 512;
      (void)chibi::render::preview({chibi::render::preview_item(mesh), chibi::render::preview_item(after)}, po);
    }));
  }
  std::error_code ec;
  fs::remove(tmp, ec);
  r.stages["load"] = stat(t_load);
  r.stages["embed"] = stat(t_embed);
  r.stages["weights"] = stat(t_weights);
  r.stages["assemble"] = stat(t_assemble);
  r.stages["solve"] = stat(t_solve);
  r.stages["write"] = stat(t_write);
  r.stages["resolve_head_ratio"] = stat(t_rh);
  r.stages["resolve_shoulder_head_ratio"] = stat(t_rs);
  r.stages["slider_head_ratio"] = stat(t_slide);
  r.stages["render"] = stat(t_render);
  Stat total;
  for (const char* s : {"load", "embed", "weights", "assemble", "solve", "write"}) {
    total.median += r.stages[s].median;
    total.min += r.stages[s].min;
  }
  r.stages["total"] = total;
  return r;
}

// Serializes a Result through a pipe from the child: "vertices N", "peak_rss_mb X",
// "stage NAME MEDIAN MIN" lines, then "error" and the error text to the end.
std::string encode(const Result& r) {
  std::string s = "vertices ";
  chibi::io::append_number(s, r.vertices);
  s += "\npeak_rss_mb ";
  chibi::io::append_number(s, r.peak_rss_mb);
  s += '\n';
  for (const auto& [name, st] : r.stages) {
    s += "stage " + name + ' ';
    chibi::io::append_number(s, st.median);
    s += ' ';
    chibi::io::append_number(s, st.min);
    s += '\n';
  }
  if (!r.error.empty()) s += "error\n" + r.error;
  return s;
}

// The words of one line of the encoded text.
std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> w;
  for (std::size_t b = 0; b <= line.size();) {
    const std::size_t e = std::min(line.find(' ', b), line.size());
    w.push_back(line.substr(b, e - b));
    b = e + 1;
  }
  return w;
}

// Reads one line of the encoded text into r; false if it is not one encode() writes.
bool decode_line(std::string_view line, Result& r) {
  const auto w = words(line);
  long long n = 0;
  Stat st;
  if (w.size() == 2 && w[0] == "vertices" && chibi::io::parse_integer(w[1], n)) {
    r.vertices = static_cast<long>(n);
    return true;
  }
  if (w.size() == 2 && w[0] == "peak_rss_mb") return chibi::io::parse_number(w[1], r.peak_rss_mb);
  if (w.size() != 4 || w[0] != "stage" || !chibi::io::parse_number(w[2], st.median) ||
      !chibi::io::parse_number(w[3], st.min))
    return false;
  r.stages[std::string(w[1])] = st;
  return true;
}

Result decode(const std::string& name, const std::string& text) {
  Result r;
  r.name = name;
  for (std::size_t pos = 0; pos < text.size();) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    if (line == "error") {
      r.error = pos < text.size() ? text.substr(pos) : std::string("unknown error");
      return r;
    }
    if (!decode_line(line, r)) {
      r.error = "the measuring process sent '" + std::string(line) + "'";
      return r;
    }
  }
  if (r.stages.size() != kStages.size())
    r.error = "the measuring process sent " + std::to_string(r.stages.size()) + " stages";
  return r;
}

Result measure_isolated(const Input& in, int runs) {
  int fd[2];
  if (::pipe(fd) != 0) return measure(in, runs);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fd[0]);
    Result r;
    try {
      r = measure(in, runs);
    } catch (const std::exception& e) {
      r.name = in.name;
      r.error = e.what();
      for (const auto& s : kStages) r.stages[s] = {};
    }
    rusage ru{};
    ::getrusage(RUSAGE_SELF, &ru);
    r.peak_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;
    const std::string msg = encode(r);
    std::size_t off = 0;
    while (off < msg.size()) {
      const auto w = ::write(fd[1], msg.data() + off, msg.size() - off);
      if (w <= 0) break;
      off += static_cast<std::size_t>(w);
    }
    ::close(fd[1]);
    ::_exit(0);
  }
  ::close(fd[1]);
  std::string text;
  char buf[4096];
  for (;;) {
    const auto n = ::read(fd[0], buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (text.empty()) {
    Result r;
    r.name = in.name;
    r.error = "the measuring process died";
    return r;
  }
  return decode(in.name, text);
}

std::string machine() {
  std::string cpu = "unknown CPU";
  try {
    const std::string info = chibi::io::read_file("/proc/cpuinfo", "chibi-bench");
    const auto at = info.find("model name");
    const auto colon = info.find(':', at);
    if (at != std::string::npos && colon != std::string::npos)
      cpu = info.substr(colon + 2, info.find('\n', colon) - colon - 2);
  } catch (const chibi::Error&) {
    // not Linux: the CPU stays unknown
  }
  const long cores = ::sysconf(_SC_NPROCESSORS_ONLN);
  utsname u{};
  ::uname(&u);
  return cpu + ", " + std::to_string(cores) + " cores, " + u.sysname + " " + u.machine;
}

void print_table(const std::vector<Result>& results) {
  std::printf("%-22s %8s %7s", "mesh", "vertices", "MB");
  for (const char* s : {"load", "embed", "weights", "assemble", "solve", "write", "total"}) std::printf(" %15s", s);
  std::printf(" %9s %9s %8s %8s %8s %8s\n", "ms/vert", "paper", "re-rhoH", "re-dBH", "slide", "render");
  for (const auto& r : results) {
    if (!r.error.empty()) {
      std::printf("%-22s %8ld  FAILED: %s\n", r.name.c_str(), r.vertices, r.error.c_str());
      continue;
    }
    std::printf("%-22s %8ld %7.1f", r.name.c_str(), r.vertices, r.peak_rss_mb);
    for (const char* s : {"load", "embed", "weights", "assemble", "solve", "write", "total"}) {
      char cell[32];
      std::snprintf(cell, sizeof cell, "%.1f (%.1f)", r.stages.at(s).median, r.stages.at(s).min);
      std::printf(" %15s", cell);
    }
    std::printf(" %9.4f %9.3f %8.1f %8.1f %8.1f %8.1f\n", r.stages.at("total").median / double(r.vertices),
                kPaperMsPerVertex, r.stages.at("resolve_head_ratio").median,
                r.stages.at("resolve_shoulder_head_ratio").median, r.stages.at("slider_head_ratio").median,
                r.stages.at("render").median);
  }
  std::printf(
      "cells: median (min) in ms over the runs; total = load + embed + weights + assemble + solve + write;\n"
      "weights: the Stylizer's set-up, with the first run's low-pass of the input (detail_reduction, if on);\n"
      "paper: Table 1 of Shen et al. 2012, optimization only, their i7 3.5 GHz with TAUCS (armadillo, 25,273 "
      "vertices);\n"
      "re-rhoH / re-dBH: a whole run(p, result) after changing only rho_H / delta_BH (kept matrix, warm start, result "
      "storage re-used);\n"
      "slide: median of a run per step of 0.05 while rho_H is dragged from 3 to 2.5 and back.\n");
}

void write_json(const fs::path& path, const std::vector<Result>& results, int runs) {
  examples::JsonWriter js(2);  // one line per mesh
  js.begin_object().field("machine", machine()).field("threads", chibi::thread_count()).field("runs", runs);
  js.key("meshes").begin_array();
  for (const auto& r : results) {
    js.begin_object().field("name", r.name).field("vertices", r.vertices).field("peak_rss_mb", r.peak_rss_mb);
    if (!r.error.empty()) {
      js.field("error", r.error);
    } else {
      js.key("stages_ms").begin_object();
      for (const auto& s : kStages) js.field(s, r.stages.at(s).median);
      js.end_object();
    }
    js.end_object();
  }
  js.end_array().end_object();
  chibi::io::write_file_atomic(path, js.str(), "chibi-bench");
}

void scaling(const fs::path& armadillo, int runs) {
  if (!fs::exists(armadillo)) {
    std::printf("scaling: %s not found, skipped\n", armadillo.string().c_str());
    return;
  }
  const auto file = chibi::io::read_mesh(armadillo);
  chibi::MeshData<double> m{file.V, file.F};
  const auto skel = chibi::embed(m, chibi::TemplateKind::human).skeleton;
  std::printf("\nscaling on the armadillo (midpoint subdivision; medians of %d runs, ms)\n", runs);
  std::printf("%10s %10s %10s %10s %12s %12s\n", "vertices", "weights", "assemble", "solve", "re-rhoH", "peak MB");
  std::vector<double> ns, tw, ta, ts, tr;
  for (int level = 0; level < 3; ++level) {
    if (level > 0) m = chibi::subdivide_midpoint(m);
    std::vector<double> w, a, s, r;
    for (int k = 0; k < runs; ++k) {
      std::unique_ptr<chibi::Stylizer<double>> st;
      w.push_back(time_ms([&] { st = std::make_unique<chibi::Stylizer<double>>(m, skel); }));
      chibi::StylizeParams<double> p;
      p.proportions.head_ratio = 2.5;
      auto res = st->run(p);
      a.push_back(res.report.timings_ms["assemble"] + res.report.timings_ms["factorize"]);
      s.push_back(res.report.timings_ms["skin"] + res.report.timings_ms["targets"] + res.report.timings_ms["solve"]);
      p.proportions.head_ratio = 3;
      r.push_back(time_ms([&] { st->run(p, res); }));
    }
    rusage ru{};
    ::getrusage(RUSAGE_SELF, &ru);
    ns.push_back(double(m.V.rows()));
    tw.push_back(stat(w).median);
    ta.push_back(stat(a).median);
    ts.push_back(stat(s).median);
    tr.push_back(stat(r).median);
    std::printf("%10ld %10.1f %10.1f %10.1f %12.1f %12.1f\n", long(m.V.rows()), tw.back(), ta.back(), ts.back(),
                tr.back(), double(ru.ru_maxrss) / 1024.0);
    std::fflush(stdout);
  }
  auto expo = [&](const std::vector<double>& t) {
    // least-squares slope of log t against log n
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = double(ns.size());
    for (std::size_t k = 0; k < ns.size(); ++k) {
      const double x = std::log(ns[k]), y = std::log(std::max(t[k], 1e-6));
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
    }
    return (n * sxy - sx * sy) / (n * sxx - sx * sx);
  };
  std::printf("fitted exponent t ~ n^k: weights %.2f, assemble %.2f, solve %.2f, re-solve %.2f\n", expo(tw), expo(ta),
              expo(ts), expo(tr));
}

const char* kUsage =
    "usage: chibi-bench [--runs N] [--mesh FILE] [--json FILE] [--scaling] [--no-samples] [--threads N]\n"
    "  --runs N       runs per stage, N >= 1 (default 5); medians and minima are reported\n"
    "  --mesh FILE    measure only this mesh (default: the built-in samples and every mesh in\n"
    "                 " CHIBI_BENCH_MESHES
    ")\n"
    "  --json FILE    also write the medians as JSON\n"
    "  --scaling      also measure the growth with the mesh size (the armadillo, subdivided)\n"
    "  --no-samples   leave out the built-in samples\n"
    "  --threads N    threads of chibi's parallel loops, N >= 0 (default 0: the hardware's)\n"
    "  -h, --help     this text\n";

[[noreturn]] void usage_error(const std::string& msg) {
  chibi::fail(chibi::ErrorCode::invalid_argument, "chibi-bench", msg, " (see chibi-bench --help)");
}

int to_count(const std::string& flag, const std::string& v, long long lo) {
  long long n = 0;
  if (!chibi::io::parse_integer(v, n) || n < lo || n > 100000)
    usage_error(flag + " expects a whole number from " + std::to_string(lo) + " to 100000, got '" + v + "'");
  return static_cast<int>(n);
}

struct Options {
  int runs = 5, threads = 0;
  std::string only, json;
  bool scaling = false, samples = true, help = false;
};

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--runs")
      o.runs = to_count(a, next(), 1);
    else if (a == "--threads")
      o.threads = to_count(a, next(), 0);
    else if (a == "--mesh")
      o.only = next();
    else if (a == "--json")
      o.json = next();
    else if (a == "--scaling")
      o.scaling = true;
    else if (a == "--no-samples")
      o.samples = false;
    else if (a == "--help" || a == "-h")
      o.help = true;
    else
      usage_error("unknown option '" + a + "'");
  }
  const fs::path folder = fs::path(o.json).parent_path();
  std::error_code ec;
  if (!folder.empty() && !fs::is_directory(folder, ec))  // found before the measurements, not after
    usage_error("--json: the folder '" + folder.string() + "' of '" + o.json + "' does not exist");
  return o;
}

// The built-in samples (unless --no-samples) and the meshes of CHIBI_BENCH_MESHES, smallest first; or --mesh.
std::vector<Input> inputs(const Options& o, const fs::path& dir) {
  std::vector<Input> in;
  if (!o.only.empty()) return {Input{fs::path(o.only).filename().string(), o.only, ""}};
  if (o.samples) {
    in.push_back({"sample human", {}, "human"});
    in.push_back({"sample quadruped", {}, "quadruped"});
  }
  if (!fs::exists(dir)) {
    std::printf("(%s not found: only the built-in samples are measured)\n", dir.string().c_str());
    return in;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const auto ext = e.path().extension().string();
    if (ext == ".obj" || ext == ".off" || ext == ".ply" || ext == ".stl") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end(),
            [](const fs::path& a, const fs::path& b) { return fs::file_size(a) < fs::file_size(b); });
  for (const auto& f : files) in.push_back({f.filename().string(), f, ""});
  return in;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse_args(argc, argv);
    if (o.help) {
      std::cout << kUsage;
      return 0;
    }
    chibi::set_thread_count(o.threads);
    const fs::path dir = CHIBI_BENCH_MESHES;
    const std::vector<Input> meshes = inputs(o, dir);
    std::printf("chibi-bench on %s, %d runs per stage, %d threads\n\n", machine().c_str(), o.runs,
                chibi::thread_count());
    std::vector<Result> results;
    for (const auto& in : meshes) {
      std::fprintf(stderr, "chibi-bench: %s...\n", in.name.c_str());
      results.push_back(measure_isolated(in, o.runs));
    }
    print_table(results);
    if (!o.json.empty()) write_json(o.json, results, o.runs);
    if (o.scaling) scaling(dir / "armadillo.obj", std::min(o.runs, 3));
    return 0;
  } catch (const std::exception& e) {
    std::string msg = e.what();
    if (msg.rfind("chibi::chibi-bench", 0) == 0) msg.erase(0, 7);  // its own errors, thrown with chibi::fail
    if (msg.rfind("chibi-bench", 0) != 0) msg = "chibi-bench: " + msg;
    std::cerr << msg << "\n";
    return 2;
  }
}
