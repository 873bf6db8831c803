// libFuzzer harness for the stages after the readers: the input becomes a small mesh, which goes
// through the whole pipeline as chibify runs it: OBJ text -> read -> check -> embed (automatic,
// human and quadruped) -> heat weights -> one stylization -> OBJ text -> read back. Without an
// embedding, a skeleton of the user's (the human template stretched over the bounding box) is
// used half of the time, so the weights and the solve see the degenerate meshes too.
//
// The first byte picks the source: seven times in eight a mesh of up to 64 vertices whose
// coordinates come from a small set (0, equal values, +-1e-30, +-1e30, small fractions) and whose
// faces are any index triples; once in eight a built-in sample (human or quadruped, built once at
// low resolution) with up to 8 perturbations (a vertex moved, a face collapsed or added, the mesh
// scaled, shifted or flattened, a second copy, faces dropped), embedded with one template chosen
// by the first byte. The embedding runs at 32-48 cells, so one input takes milliseconds in a
// Release build (a sample about 100-300 ms; under the sanitizers about ten times that).
//
// chibi::Error is the only acceptable failure. A crash, a sanitizer report, any other exception
// (libFuzzer reports it as a deadly signal), a hang (-timeout) or a non-finite result (abort())
// is a finding. Run with `tools/fuzz.sh pipeline SECONDS`; tools/fuzz/replay.cpp replays a
// corpus through the same function without libFuzzer (the CTest fuzz_pipeline_corpus).
#include <chibi/chibi.hpp>
#include <chibi/samples/samples.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

using Mesh = chibi::MeshData<double>;

struct Bytes {
  const std::uint8_t* data;
  std::size_t size, at = 0;
  unsigned next() { return at < size ? data[at++] : 0u; }
  unsigned next16() { return next() | next() << 8; }
};

// a coordinate: few distinct values, so that equal coordinates, flat and collinear sets are common
double value(unsigned b) {
  static const double special[] = {0, 1, -1, 1e-30, -1e-30, 1e30, -1e30, 0.5, 2, 1e-6, 1e6, 3, -0.5, 10, 0.25, 0.1};
  return b < 16 ? special[b] : 0.25 * (static_cast<int>(b % 32) - 16);
}

Mesh random_mesh(Bytes& in) {
  Mesh m;
  const int nv = 1 + static_cast<int>(in.next() % 64), nf = 1 + static_cast<int>(in.next() % 96);
  m.V.resize(nv, 3);
  for (int i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k) m.V(i, k) = value(in.next() % 32);
  m.F.resize(nf, 3);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) m.F(f, k) = static_cast<int>(in.next() % static_cast<unsigned>(nv));
  return m;
}

const chibi::samples::Sample<double>& sample(bool quadruped) {
  static const auto human = [] {
    chibi::samples::HumanParams p;
    p.resolution = 48;
    return chibi::samples::human<double>(p);
  }();
  static const auto quad = [] {
    chibi::samples::QuadrupedParams p;
    p.resolution = 48;
    return chibi::samples::quadruped<double>(p);
  }();
  return quadruped ? quad : human;
}

Mesh perturbed_sample(Bytes& in) {
  Mesh m = sample(in.next() & 1).mesh;
  const unsigned ops = in.next() % 9;
  for (unsigned op = 0; op < ops; ++op) {
    const int nv = static_cast<int>(m.V.rows()), nf = static_cast<int>(m.F.rows());
    switch (in.next() % 8) {
      case 0: {  // a vertex moved to a point of the value set
        const int v = static_cast<int>(in.next16() % static_cast<unsigned>(nv));
        for (int k = 0; k < 3; ++k) m.V(v, k) = value(in.next() % 32);
        break;
      }
      case 1: {  // scaled
        const double s = value(in.next() % 32);
        if (s != 0) m.V *= s;
        break;
      }
      case 2: {  // a face collapsed onto one corner
        const int f = static_cast<int>(in.next16() % static_cast<unsigned>(nf));
        m.F(f, 1) = m.F(f, 2) = m.F(f, 0);
        break;
      }
      case 3: {  // a face added between any three vertices
        m.F.conservativeResize(nf + 1, 3);
        for (int k = 0; k < 3; ++k) m.F(nf, k) = static_cast<int>(in.next16() % static_cast<unsigned>(nv));
        break;
      }
      case 4: {  // shifted along one axis
        m.V.col(in.next() % 3).array() += value(in.next() % 32);
        break;
      }
      case 5:  // flattened along one axis
        m.V.col(in.next() % 3).setZero();
        break;
      case 6: {  // a second copy, shifted
        if (nv > 20000) break;
        Mesh two;
        two.V.resize(2 * nv, 3);
        two.V << m.V, m.V;
        two.V.block(nv, 0, nv, 1).array() += value(in.next() % 32);
        two.F.resize(2 * nf, 3);
        two.F << m.F, (m.F.array() + nv).matrix();
        m = two;
        break;
      }
      default: {  // faces dropped from the end
        const int keep = 1 + static_cast<int>(in.next16() % static_cast<unsigned>(nf));
        m.F.conservativeResize(keep, 3);
        break;
      }
    }
  }
  return m;
}

/// The human template stretched over the bounding box of the faces' corners.
chibi::Skeleton<double> template_over(const Mesh& m) {
  auto sk = chibi::human_template<double>();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo, tlo = lo, thi = hi;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(m.V.row(m.F(f, k)).transpose());
      hi = hi.cwiseMax(m.V.row(m.F(f, k)).transpose());
    }
  for (const auto& j : sk.joints) tlo = tlo.cwiseMin(j.position), thi = thi.cwiseMax(j.position);
  for (auto& j : sk.joints)
    for (int a = 0; a < 3; ++a) j.position[a] = lo[a] + (hi[a] - lo[a]) * (j.position[a] - tlo[a]) / (thi[a] - tlo[a]);
  return sk;
}

// CHIBI_FUZZ_TRACE=1 prints where each input ended (to check what a corpus covers)
void trace(const std::string& what) {
  static const bool on = std::getenv("CHIBI_FUZZ_TRACE") != nullptr;
  if (on) std::fprintf(stderr, "%s\n", what.c_str());
}

void require(bool ok) {
  if (!ok) std::abort();  // a finding: a stage returned non-finite or inconsistent output
}

void pipeline(const Mesh& source, Bytes& in, unsigned mode, bool sampled) {
  // === read: through the OBJ writer and reader, as a file would come
  const chibi::io::MeshFile file = chibi::io::read_obj_string(
      chibi::io::write_obj_string(chibi::io::make_mesh_file(source.V, source.F)), "fuzz.obj");
  const Mesh mesh = chibi::to_mesh_data<double>(file);
  // === check
  (void)chibi::check(mesh);
  // === embed, every template
  chibi::EmbedOptions<double> eo;
  eo.resolution = 32 + static_cast<int>(in.next() % 17);
  if (mode & 8) eo.up = static_cast<chibi::Axis>(in.next() % 6);
  chibi::Skeleton<double> skel;
  bool have = false;
  std::vector<chibi::TemplateKind> kinds = {chibi::TemplateKind::automatic, chibi::TemplateKind::human,
                                            chibi::TemplateKind::quadruped};
  if (sampled) kinds = {kinds[(mode >> 4) % 3]};  // a sample costs more: one template
  for (auto kind : kinds) {
    try {
      const auto r = chibi::embed(mesh, kind, eo);
      for (const auto& j : r.skeleton.joints) require(j.position.allFinite());
      if (!have) skel = r.skeleton;
      have = true;
    } catch (const chibi::Error&) {
    }
  }
  if (!have) {
    if (!(mode & 4)) return trace("not embedded");
    skel = template_over(mesh);  // a skeleton of the user's
  }
  // === heat weights
  const auto w = chibi::heat_weights(mesh, skel);
  require(w.W.rows() == mesh.V.rows() && w.W.allFinite());
  // === one stylization
  chibi::Stylizer<double> st(mesh, skel);
  chibi::StylizeParams<double> p;
  p.proportions.head_ratio = 1.5 + 0.05 * (in.next() % 64);
  const auto r = st.run(p);
  require(r.V.rows() == mesh.V.rows() && r.V.allFinite());
  // === write, and read back
  const auto back = chibi::io::read_obj_string(chibi::io::write_obj_string(chibi::io::make_mesh_file(r.V, mesh.F)));
  require(back.V.rows() == mesh.V.rows());
  trace(have ? "stylized (embedded)" : "stylized (the template's skeleton)");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool once = [] {
    chibi::set_thread_count(1);  // one thread: reproducible, and the sanitizers see everything
    return true;
  }();
  (void)once;
  Bytes in{data, size};
  const unsigned mode = in.next();
  try {
    const bool sampled = mode % 8 == 0;
    const Mesh m = sampled ? perturbed_sample(in) : random_mesh(in);
    pipeline(m, in, mode, sampled);
  } catch (const chibi::Error& e) {
    trace(e.what());
  }
  return 0;
}
