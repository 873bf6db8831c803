// libFuzzer harness for the file readers: the first byte picks OBJ, OFF, PLY, STL, a chibi
// skeleton, a TGF skeleton, glTF (.glb or .gltf, told apart by its first bytes) or bare JSON; the
// rest is the file. Every input must either parse (into a mesh that to_mesh_data and check() accept,
// or a skeleton that validates) or throw chibi::Error; anything else (a crash, a sanitizer report, a
// hang) is a bug. A glTF that reads is also written back as glTF (the SD rig of its skin, as
// chibify writes it, with its clips, materials and extras; or a one-joint rig) and that output must
// read again without an error; JSON that parses (and is UTF-8) must give the same value when
// written and parsed again, and the same text when written again. Run with tools/fuzz.sh.
#include <chibi/chibi.hpp>
#include <chibi/io/gltf.hpp>
#include <chibi/io/gltf_rig.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

namespace json = chibi::detail::io::json;  // (through chibi/io/gltf.hpp)

bool same(const json::Value& a, const json::Value& b) {
  if (a.type != b.type) return false;
  if (a.type == json::Value::Type::number)
    return a.number == b.number && std::signbit(a.number) == std::signbit(b.number);
  if (a.type == json::Value::Type::boolean) return a.boolean == b.boolean;
  if (a.type == json::Value::Type::string) return a.string == b.string;
  if (a.items.size() != b.items.size() || a.members.size() != b.members.size()) return false;
  for (std::size_t k = 0; k < a.items.size(); ++k)
    if (!same(a.items[k], b.items[k])) return false;
  for (std::size_t k = 0; k < a.members.size(); ++k)
    if (a.members[k].first != b.members[k].first || !same(a.members[k].second, b.members[k].second)) return false;
  return true;
}

// What chibify writes for a read glTF: the SD rig of its skin (here: its own rest pose) with its
// clips, or a one-joint rig; materials, UVs and extras as read. A chibi::Error from the writer is a
// refusal (e.g. a zero joint scale); the bytes it does give must read back.
void write_back(const chibi::io::GltfModel& g) {
  chibi::io::GltfOptions o;
  o.extras = g.extras;
  o.extensions_required = g.extensions_required;
  std::string bytes;
  try {
    if (g.skin) {
      const auto rig = chibi::io::map_gltf_rig(*g.skin, g.V);
      auto sd = chibi::io::sd_gltf_rig(rig, *g.skin, rig.skeleton, g.animations);
      chibi::io::GltfOptions so = o;
      so.weights_per_joint = true;
      so.joint_rotations = sd.rotation;
      so.joint_scales = sd.scale;
      so.animations = sd.animations;
      so.joint_extras = g.skin->extras;
      bytes =
          chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, g.V, g.F, sd.joints, g.skin->W, g.surface, so);
    }
  } catch (const chibi::Error&) {  // a skin chibify would not use (embedded instead), or refused
  }
  try {
    if (bytes.empty()) {
      chibi::Skeleton<double> one;
      one.add("root", Eigen::Vector3d::Zero(), -1, chibi::BoneLabel::other);
      const Eigen::MatrixXd W(g.V.rows(), 0);
      bytes = chibi::io::write_gltf_string(chibi::io::GltfContainer::gltf, g.V, g.F, one, W, g.surface, o);
    }
  } catch (const chibi::Error&) {
    return;
  }
  try {
    (void)chibi::io::read_gltf_string(bytes, "written.glb");
  } catch (const chibi::Error& e) {
    // triangles smaller than a float's step collapse when written: none left is the one refusal
    if (std::string(e.what()).find("has no triangles") != std::string::npos) return;
    std::fprintf(stderr, "the glTF written does not read back: %s\n", e.what());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const int which = data[0] % 8;
  std::string s(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    if (which == 7) {  // JSON: parse -> write -> parse gives the same value, and the same text again
      const json::Value v = json::parse(s, "fuzz", "f.json");
      if (!json::valid_utf8(s)) return 0;  // the writer puts '_' for bytes that are not UTF-8
      const std::string t = json::to_text(v);
      const json::Value w = json::parse(t, "fuzz", "written.json");
      if (!same(v, w) || json::to_text(w) != t) {
        std::fprintf(stderr, "JSON round trip differs: %s\n", t.substr(0, 200).c_str());
        std::abort();
      }
      return 0;
    }
    if (which == 6) {  // glTF: one surface that to_mesh_data and check() accept
      const auto g = chibi::io::read_gltf_string(s, "f.glb");
      (void)chibi::check(chibi::to_mesh_data<double>(chibi::io::gltf_mesh_file(g)));
      if (g.skin) {  // the skin onto the template, and carried (by its own rest pose)
        try {
          const auto rig = chibi::io::map_gltf_rig(*g.skin, g.V);
          (void)chibi::io::carry_gltf_rig(rig, *g.skin, rig.skeleton);
        } catch (const chibi::Error&) {}
      }
      write_back(g);
      return 0;
    }
    if (which >= 4) {
      const auto sk = which == 4 ? chibi::io::read_skeleton_string<double>(s, "f.skel")
                                 : chibi::io::read_tgf_string<double>(s, chibi::TemplateKind::human);
      sk.validate();
      return 0;
    }
    chibi::io::MeshFile m;
    switch (which) {
      case 0:
        m = chibi::detail::io::parse_obj(s, "f.obj");
        break;
      case 1:
        m = chibi::detail::io::parse_off(s, "f.off");
        break;
      case 2:
        m = chibi::detail::io::parse_ply(s, "f.ply");
        break;
      default:
        m = chibi::detail::io::parse_stl(s, "f.stl");
        break;
    }
    auto md = chibi::to_mesh_data<double>(m);
    (void)chibi::check(md);
    // round trip through the writer of the same format
    std::string out = which == 0 ? chibi::io::write_obj_string(m) : std::string();
    if (which == 0) (void)chibi::detail::io::parse_obj(out, "rt.obj");
  } catch (const chibi::Error&) {}
  return 0;
}
