// chibi-bench: runs every stage several times on the test characters and the built-in samples
// and prints a table of medians (and minima) in milliseconds.
//
//   chibi-bench [--runs N] [--mesh FILE] [--json FILE] [--scaling] [--no-samples]
//
// Each mesh is measured in a child process (fork), so its peak resident memory is its own.
#include <chibi/chibi.hpp>
#include <chibi/io/io.hpp>
#include <chibi/render/preview.hpp>
#include <chibi/samples/samples.hpp>
#include <chibi/embed/embed.hpp>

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
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

namespace {

// Table 1 of Shen et al. 2012: optimization time per vertex on their i7 3.5 GHz with TAUCS
// (armadillo 25,273 vertices in 16.287 s).
constexpr double kPaperMsPerVertex = 16287.0 / 25273.0;

const std::vector<std::string> kStages = {"load", "embed", "weights", "assemble", "solve", "write", "total",
                                          "resolve_head_ratio", "resolve_shoulder_head_ratio", "render"};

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
  fs::path path;                 // empty for samples
  std::string sample;            // "human" / "quadruped" for samples
};

struct Result {
  std::string name;
  long vertices = 0;
  double peak_rss_mb = 0;
  std::map<std::string, Stat> stages;
  std::string error;
};

std::string file_extension(const Input& in) { return in.path.empty() ? std::string(".obj") : in.path.extension().string(); }

// Runs the measurements of one mesh (in the child process).
Result measure(const Input& in, int runs) {
  Result r;
  r.name = in.name;
  chibi::io::MeshFile file;
  std::vector<double> t_load, t_embed, t_weights, t_assemble, t_solve, t_write, t_rh, t_rs, t_render;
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
    t_assemble.push_back(res.report.timings_ms["assemble"] + res.report.timings_ms["factorize"]);
    t_solve.push_back(res.report.timings_ms["skin"] + res.report.timings_ms["targets"] + res.report.timings_ms["solve"]);
    // a slider: the result is passed back in, so its storage is re-used (Stylizer::run(p, out))
    p.proportions.head_ratio = 3.0;
    t_rh.push_back(time_ms([&] { st->run(p, res); }));
    p.proportions.shoulder_head_ratio = 0.6;
    t_rs.push_back(time_ms([&] { st->run(p, res); }));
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
  r.stages["render"] = stat(t_render);
  Stat total;
  for (const char* s : {"load", "embed", "weights", "assemble", "solve", "write"}) {
    total.median += r.stages[s].median;
    total.min += r.stages[s].min;
  }
  r.stages["total"] = total;
  return r;
}

// Serializes a Result through a pipe from the child.
std::string encode(const Result& r) {
  std::ostringstream os;
  os.precision(17);
  os << r.vertices << ' ' << r.peak_rss_mb << ' ' << (r.error.empty() ? "-" : "E") << '\n';
  for (const auto& s : kStages) os << s << ' ' << r.stages.at(s).median << ' ' << r.stages.at(s).min << '\n';
  os << r.error;
  return os.str();
}

Result decode(const std::string& name, const std::string& text) {
  Result r;
  r.name = name;
  std::istringstream is(text);
  std::string flag;
  is >> r.vertices >> r.peak_rss_mb >> flag;
  if (flag == "E") {
    std::string line;
    std::getline(is, line);
    for (std::size_t k = 0; k < kStages.size(); ++k) std::getline(is, line);
    std::getline(is, r.error, '\0');
    return r;
  }
  for (std::size_t k = 0; k < kStages.size(); ++k) {
    std::string s;
    Stat st;
    is >> s >> st.median >> st.min;
    r.stages[s] = st;
  }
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
  std::ifstream ci("/proc/cpuinfo");
  std::string line;
  while (std::getline(ci, line))
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  const long cores = ::sysconf(_SC_NPROCESSORS_ONLN);
  utsname u{};
  ::uname(&u);
  return cpu + ", " + std::to_string(cores) + " cores, " + u.sysname + " " + u.machine;
}

void print_table(const std::vector<Result>& results) {
  std::printf("%-22s %8s %7s", "mesh", "vertices", "MB");
  for (const char* s : {"load", "embed", "weights", "assemble", "solve", "write", "total"}) std::printf(" %15s", s);
  std::printf(" %9s %9s %8s %8s %8s\n", "ms/vert", "paper", "re-rhoH", "re-dBH", "render");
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
    std::printf(" %9.4f %9.3f %8.1f %8.1f %8.1f\n", r.stages.at("total").median / double(r.vertices), kPaperMsPerVertex,
                r.stages.at("resolve_head_ratio").median, r.stages.at("resolve_shoulder_head_ratio").median, r.stages.at("render").median);
  }
  std::printf("cells: median (min) in ms over the runs; total = load + embed + weights + assemble + solve + write;\n"
              "paper: Table 1 of Shen et al. 2012, optimization only, their i7 3.5 GHz with TAUCS (armadillo, 25,273 vertices);\n"
              "re-rhoH / re-dBH: a whole run(p, result) after changing only rho_H / delta_BH (kept matrix, warm start, result storage re-used).\n");
}

void write_json(const fs::path& path, const std::vector<Result>& results) {
  std::ostringstream js;
  js.precision(6);
  js << "{\"machine\": \"" << machine() << "\", \"meshes\": [";
  bool first = true;
  for (const auto& r : results) {
    js << (first ? "\n" : ",\n") << "  {\"name\": \"" << r.name << "\", \"vertices\": " << r.vertices << ", \"peak_rss_mb\": " << r.peak_rss_mb;
    if (!r.error.empty()) {
      std::string e = r.error;
      std::replace(e.begin(), e.end(), '"', '\'');
      js << ", \"error\": \"" << e << "\"}";
    } else {
      js << ", \"stages_ms\": {";
      bool f2 = true;
      for (const auto& s : kStages) {
        js << (f2 ? "" : ", ") << "\"" << s << "\": " << r.stages.at(s).median;
        f2 = false;
      }
      js << "}}";
    }
    first = false;
  }
  js << "\n]}\n";
  chibi::io::write_file_atomic(path, js.str(), "chibi-bench");
}

// Midpoint subdivision: every triangle into four (shared edge midpoints).
chibi::MeshData<double> subdivide(const chibi::MeshData<double>& m) {
  std::map<std::pair<int, int>, int> mid;
  std::vector<Eigen::RowVector3d> V;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) V.push_back(m.V.row(i));
  auto get = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    V.push_back(0.5 * (m.V.row(a) + m.V.row(b)));
    const int id = static_cast<int>(V.size()) - 1;
    mid.emplace(key, id);
    return id;
  };
  chibi::MeshData<double> out;
  out.F.resize(m.F.rows() * 4, 3);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2);
    const int ab = get(a, b), bc = get(b, c), ca = get(c, a);
    out.F.row(4 * f) << a, ab, ca;
    out.F.row(4 * f + 1) << ab, b, bc;
    out.F.row(4 * f + 2) << ca, bc, c;
    out.F.row(4 * f + 3) << ab, bc, ca;
  }
  out.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i) out.V.row(static_cast<Eigen::Index>(i)) = V[i];
  return out;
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
    if (level > 0) m = subdivide(m);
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
    std::printf("%10ld %10.1f %10.1f %10.1f %12.1f %12.1f\n", long(m.V.rows()), tw.back(), ta.back(), ts.back(), tr.back(),
                double(ru.ru_maxrss) / 1024.0);
    std::fflush(stdout);
  }
  auto expo = [&](const std::vector<double>& t) {
    // least-squares slope of log t against log n
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = double(ns.size());
    for (std::size_t k = 0; k < ns.size(); ++k) {
      const double x = std::log(ns[k]), y = std::log(std::max(t[k], 1e-6));
      sx += x; sy += y; sxx += x * x; sxy += x * y;
    }
    return (n * sxy - sx * sy) / (n * sxx - sx * sx);
  };
  std::printf("fitted exponent t ~ n^k: weights %.2f, assemble %.2f, solve %.2f, re-solve %.2f\n", expo(tw), expo(ta), expo(ts), expo(tr));
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  std::string only, json;
  bool do_scaling = false, samples = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) { std::cerr << "chibi-bench: " << a << " needs a value\n"; std::exit(2); }
      return argv[++i];
    };
    if (a == "--runs") runs = std::max(1, std::atoi(next().c_str()));
    else if (a == "--mesh") only = next();
    else if (a == "--json") json = next();
    else if (a == "--scaling") do_scaling = true;
    else if (a == "--no-samples") samples = false;
    else if (a == "--help" || a == "-h") {
      std::cout << "usage: chibi-bench [--runs N] [--mesh FILE] [--json FILE] [--scaling] [--no-samples]\n";
      return 0;
    } else {
      std::cerr << "chibi-bench: unknown option '" << a << "'\n";
      return 2;
    }
  }
  std::vector<Input> inputs;
  const fs::path dir = CHIBI_BENCH_MESHES;
  if (!only.empty()) {
    inputs.push_back({fs::path(only).filename().string(), only, ""});
  } else {
    if (samples) {
      inputs.push_back({"sample human", {}, "human"});
      inputs.push_back({"sample quadruped", {}, "quadruped"});
    }
    if (fs::exists(dir)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(dir)) {
        const auto ext = e.path().extension().string();
        if (ext == ".obj" || ext == ".off" || ext == ".ply" || ext == ".stl") files.push_back(e.path());
      }
      std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) { return fs::file_size(a) < fs::file_size(b); });
      for (const auto& f : files) inputs.push_back({f.filename().string(), f, ""});
    } else {
      std::printf("(%s not found: only the built-in samples are measured)\n", dir.string().c_str());
    }
  }
  std::printf("chibi-bench on %s, %d runs per stage\n\n", machine().c_str(), runs);
  std::vector<Result> results;
  for (const auto& in : inputs) {
    std::fprintf(stderr, "chibi-bench: %s...\n", in.name.c_str());
    results.push_back(measure_isolated(in, runs));
  }
  print_table(results);
  if (!json.empty()) write_json(json, results);
  if (do_scaling) scaling(dir / "armadillo.obj", std::min(runs, 3));
  return 0;
}
