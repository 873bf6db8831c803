// glTF animations (chibi/io/gltf.hpp, gltf_rig.hpp): a hand-made skinned file whose root joint
// sits under a turned and scaled armature node, with a clip (LINEAR rotation, CUBICSPLINE
// translation, channels on a non-joint node and on morph weights, a malformed clip): the rest
// transforms and channels relative to the parent joints (the armature folded in, worked out by
// hand), the warnings naming the element; written back with its rest rotations and clip and read
// again (same rest, same channels, the mesh in its bind pose); turned into another frame
// (rotate_gltf_skin); sd_gltf_rig's translation rule.
#include "support/bytes.hpp"

#include <chibi/io/gltf.hpp>
#include <chibi/io/gltf_rig.hpp>
#include <chibi/samples/samples.hpp>

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace {

using chibi_test::base64;
using chibi_test::put;

Eigen::Matrix4d trs(const Eigen::Vector3d& t, const Eigen::Quaterniond& q, double s) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.block<3, 3>(0, 0) = q.toRotationMatrix() * s;
  M.block<3, 1>(0, 3) = t;
  return M;
}

bool same_rotation(const Eigen::RowVector4d& a, const Eigen::Quaterniond& b, double tol) {
  const Eigen::RowVector4d v(b.x(), b.y(), b.z(), b.w());
  return std::min((a - v).norm(), (a + v).norm()) < tol;
}

const Eigen::Quaterniond q_arm(Eigen::AngleAxisd(EIGEN_PI / 2, Eigen::Vector3d::UnitX()));
const Eigen::Quaterniond q_root(Eigen::AngleAxisd(EIGEN_PI / 2, Eigen::Vector3d::UnitZ()));
const Eigen::Quaterniond q_child(Eigen::AngleAxisd(EIGEN_PI / 6, Eigen::Vector3d::UnitY()));
const Eigen::Quaterniond q_key(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 0).normalized()));

/// A triangle skinned to two joints: nodes 0 mesh, 1 armature (Rx 90, scale 2), 2 root
/// (T(0,1,0) Rz 90), 3 child (T(1,0,0) Ry 30); inverse bind matrices of that rest pose.
std::string animated_file() {
  std::string bin;
  for (float x : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(bin, x);                 // 0: positions (36)
  for (std::uint8_t j : {0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0}) put(bin, j);                   // 36: joints (12)
  for (float w : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f}) put(bin, w);  // 48: weights (48)
  const Eigen::Matrix4d arm = trs(Eigen::Vector3d::Zero(), q_arm, 2);
  const Eigen::Matrix4d root = arm * trs(Eigen::Vector3d(0, 1, 0), q_root, 1);
  const Eigen::Matrix4d child = root * trs(Eigen::Vector3d(1, 0, 0), q_child, 1);
  for (const Eigen::Matrix4d& W : {root, child}) {  // 96: inverse bind matrices (128)
    const Eigen::Matrix4d inv = W.inverse();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) put(bin, static_cast<float>(r == 3 ? (c == 3 ? 1.0 : 0.0) : inv(r, c)));
  }
  for (float t : {0.f, 1.f}) put(bin, t);                                             // 224: key times (8)
  for (const Eigen::Quaterniond& q : {q_child, Eigen::Quaterniond(q_child * q_key)})  // 232: rotations (32)
    for (double x : {q.x(), q.y(), q.z(), q.w()}) put(bin, static_cast<float>(x));
  // 264: CUBICSPLINE translations (6 VEC3: in-tangent, value, out-tangent per key) (72)
  for (float x : {0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 1.f, 1.f, 0.f, 0.f, 0.f})
    put(bin, x);
  const std::string text =
      "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"byteLength\":" + std::to_string(bin.size()) +
      ",\"uri\":\"data:application/octet-stream;base64," + base64(bin) +
      "\"}],\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":12},"
      "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":96,\"byteLength\":128},"
      "{\"buffer\":0,\"byteOffset\":224,\"byteLength\":8},{\"buffer\":0,\"byteOffset\":232,\"byteLength\":32},"
      "{\"buffer\":0,\"byteOffset\":264,\"byteLength\":72}],"
      "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
      "{\"bufferView\":1,\"componentType\":5121,\"count\":3,\"type\":\"VEC4\"},"
      "{\"bufferView\":2,\"componentType\":5126,\"count\":3,\"type\":\"VEC4\"},"
      "{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"MAT4\"},"
      "{\"bufferView\":4,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],\"max\":[1]},"
      "{\"bufferView\":5,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"},"
      "{\"bufferView\":6,\"componentType\":5126,\"count\":6,\"type\":\"VEC3\"}],"
      "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"JOINTS_0\":1,\"WEIGHTS_0\":2}}]}],"
      "\"skins\":[{\"joints\":[2,3],\"inverseBindMatrices\":3}],"
      "\"nodes\":[{\"mesh\":0,\"skin\":0},{\"name\":\"Armature\",\"rotation\":[0.7071067811865476,0,0,"
      "0.7071067811865476],\"scale\":[2,2,2],\"children\":[2]},{\"name\":\"root\",\"translation\":[0,1,0],"
      "\"rotation\":[0,0,0.7071067811865476,0.7071067811865476],\"children\":[3]},{\"name\":\"child\","
      "\"translation\":[1,0,0],\"rotation\":[0,0.25881904510252074,0,0.9659258262890683]}],"
      "\"scene\":0,\"scenes\":[{\"nodes\":[0,1]}],"
      "\"animations\":[{\"name\":\"clip\",\"samplers\":[{\"input\":4,\"output\":5},{\"input\":4,\"output\":6,"
      "\"interpolation\":\"CUBICSPLINE\"}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":3,\"path\":\"rotation\"}},"
      "{\"sampler\":1,\"target\":{\"node\":2,\"path\":\"translation\"}},{\"sampler\":0,\"target\":{\"node\":1,"
      "\"path\":\"rotation\"}},{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"weights\"}}]},"
      "{\"name\":\"bad\",\"samplers\":[{\"input\":4,\"output\":6}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":2,"
      "\"path\":\"translation\"}}]}]}";
  return text;
}

}  // namespace

TEST_CASE("glTF animations: read relative to the parent joints (an armature folded in), written and read back") {
  const auto m = chibi::io::read_gltf_string(animated_file(), "anim.gltf");
  REQUIRE(m.skin);
  const auto& s = *m.skin;
  // === the rest: the root relative to the world with the armature folded in, the child as its node
  REQUIRE(s.rotation.rows() == 2);
  CHECK(same_rotation(s.rotation.row(0), q_arm * q_root, 1e-12));
  CHECK((s.scale.row(0) - Eigen::RowVector3d(2, 2, 2)).norm() < 1e-12);
  CHECK((s.translation.row(0) - Eigen::RowVector3d(0, 0, 2)).norm() < 1e-12);  // Rx90 * 2 * (0, 1, 0)
  CHECK(same_rotation(s.rotation.row(1), q_child, 1e-12));
  CHECK((s.scale.row(1) - Eigen::RowVector3d(1, 1, 1)).norm() < 1e-12);
  CHECK((s.translation.row(1) - Eigen::RowVector3d(1, 0, 0)).norm() < 1e-12);
  // === the clip: the two joint channels; the armature's, the weights and the bad clip left out, named
  REQUIRE(m.animations.size() == 1);
  const auto& clip = m.animations[0];
  CHECK(clip.name == "clip");
  REQUIRE(clip.channels.size() == 2);
  const auto& rot = clip.channels[0];
  CHECK(rot.joint == 1);
  CHECK(rot.path == "rotation");
  CHECK(rot.interpolation == "LINEAR");
  CHECK(rot.times == std::vector<double>{0, 1});
  REQUIRE(rot.values.rows() == 2);
  CHECK(same_rotation(rot.values.row(1), q_child * q_key, 1e-6));
  const auto& tr = clip.channels[1];
  CHECK(tr.joint == 0);
  CHECK(tr.interpolation == "CUBICSPLINE");
  REQUIRE(tr.values.rows() == 6);
  // values: Rx90 * 2 * v (the armature's linear part; no translation); tangents the same
  CHECK((tr.values.row(1) - Eigen::RowVector3d(0, 0, 2)).norm() < 1e-12);   // (0, 1, 0)
  CHECK((tr.values.row(2) - Eigen::RowVector3d(2, 0, 0)).norm() < 1e-12);   // out-tangent (1, 0, 0)
  CHECK((tr.values.row(4) - Eigen::RowVector3d(0, -2, 2)).norm() < 1e-12);  // (0, 1, 1)
  std::string all;
  for (const auto& w : m.warnings) all += w + "\n";
  CAPTURE(all);
  CHECK(all.find("animations[0].channels[2] animates nodes[1], which is not a joint of the skin") != std::string::npos);
  CHECK(all.find("animations[0].channels[3] animates 'weights'") != std::string::npos);
  CHECK(all.find("animations[1] is left out") != std::string::npos);
  CHECK(all.find("bind pose") == std::string::npos);

  // === written with its rest rotations and the clip, read back: the same rest, channels and mesh
  chibi::Skeleton<double> joints;
  joints.add("root", s.positions.row(0).transpose(), -1, chibi::BoneLabel::other);
  joints.add("child", s.positions.row(1).transpose(), 0, chibi::BoneLabel::other);
  chibi::io::GltfOptions go;
  go.weights_per_joint = true;
  go.joint_rotations = s.rotation;
  go.joint_scales = s.scale;
  go.animations = m.animations;
  for (const auto c : {chibi::io::GltfContainer::glb, chibi::io::GltfContainer::gltf}) {
    const auto back =
        chibi::io::read_gltf_string(chibi::io::write_gltf_string(c, m.V, m.F, joints, s.W, {}, go), "back");
    CHECK(back.warnings.empty());
    REQUIRE(back.skin);
    CHECK((back.V - m.V).cwiseAbs().maxCoeff() < 1e-6);  // the inverse bind matrices undo the rest
    CHECK((back.skin->positions - s.positions).cwiseAbs().maxCoeff() < 1e-6);
    for (int j = 0; j < 2; ++j) {
      const Eigen::RowVector4d q = s.rotation.row(j);
      CHECK(same_rotation(back.skin->rotation.row(j), Eigen::Quaterniond(q(3), q(0), q(1), q(2)), 1e-6));
      CHECK((back.skin->scale.row(j) - s.scale.row(j)).norm() < 1e-6);
    }
    REQUIRE(back.animations.size() == 1);
    REQUIRE(back.animations[0].channels.size() == 2);
    for (int c2 = 0; c2 < 2; ++c2) {
      const auto &a = m.animations[0].channels[static_cast<std::size_t>(c2)],
                 &b = back.animations[0].channels[static_cast<std::size_t>(c2)];
      CHECK(a.joint == b.joint);
      CHECK(a.path == b.path);
      CHECK(a.interpolation == b.interpolation);
      CHECK(a.times == b.times);
      REQUIRE(a.values.rows() == b.values.rows());
      CHECK((a.values - b.values).cwiseAbs().maxCoeff() < 1e-6);
    }
  }
  // a channel on a joint that is not there, or times that do not increase, are refused
  go.animations[0].channels[0].joint = 5;
  CHECK_THROWS_WITH(chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, m.V, m.F, joints, s.W, {}, go),
                    doctest::Contains("animates joint 5 but there are 2 joints"));
  go.animations = m.animations;
  go.animations[0].channels[0].times = {1, 1};
  CHECK_THROWS_WITH(chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, m.V, m.F, joints, s.W, {}, go),
                    doctest::Contains("do not increase"));
  go.animations = m.animations;
  go.animations[0].channels[1].values.conservativeResize(5, 3);
  CHECK_THROWS_WITH(chibi::io::write_gltf_string(chibi::io::GltfContainer::glb, m.V, m.F, joints, s.W, {}, go),
                    doctest::Contains("has 5 by 3 values (expected 6 by 3)"));

  // === turned into another frame (rotate_gltf_skin): positions, the root's rest and channels turn
  auto s2 = s;
  auto clips = m.animations;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-EIGEN_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  chibi::io::rotate_gltf_skin(s2, clips, R);
  CHECK((s2.positions - s.positions * R.transpose()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(same_rotation(s2.rotation.row(0), q_root, 1e-12));  // R undoes the armature's turn
  CHECK((s2.translation.row(0) - (R * s.translation.row(0).transpose()).transpose()).norm() < 1e-12);
  CHECK(s2.rotation.row(1) == s.rotation.row(1));  // relative to its parent: unchanged
  CHECK((clips[0].channels[1].values.row(1) - Eigen::RowVector3d(0, 2, 0)).norm() < 1e-12);  // R (0, 0, 2)
  CHECK(clips[0].channels[0].values == m.animations[0].channels[0].values);                  // not the root's
}

TEST_CASE("glTF animations: sd_gltf_rig keeps rotations, scales the hips' moves by the legs, constant offsets SD") {
  const auto sample = chibi::samples::human<double>();
  const auto& t = sample.skeleton;
  chibi::io::GltfSkin skin;
  for (const auto& j : t.joints) {
    skin.names.push_back(j.name);
    skin.parent.push_back(j.parent);
  }
  const auto nj = static_cast<Eigen::Index>(t.joints.size());
  skin.positions.resize(nj, 3);
  for (Eigen::Index j = 0; j < nj; ++j)
    skin.positions.row(j) = t.joints[static_cast<std::size_t>(j)].position.transpose();
  skin.W = Eigen::MatrixXd::Zero(sample.mesh.V.rows(), nj);
  skin.W.col(0).setOnes();
  const auto rig = chibi::io::map_gltf_rig(skin, sample.mesh.V);
  // an SD skeleton: the legs (hip -> knee -> ankle) at 0.6 of their length, the rest as it was
  chibi::Skeleton<double> sd = rig.skeleton;
  for (const char* side : {"_l", "_r"}) {
    const int hip = sd.find(std::string("hip") + side), knee = sd.find(std::string("knee") + side),
              ankle = sd.find(std::string("ankle") + side);
    const Eigen::Vector3d h = sd.joints[static_cast<std::size_t>(hip)].position;
    for (const int k : {knee, ankle})
      sd.joints[static_cast<std::size_t>(k)].position = h + 0.6 * (sd.joints[static_cast<std::size_t>(k)].position - h);
  }
  const int pelvis = t.find("pelvis"), elbow = t.find("elbow_l"), wrist = t.find("wrist_l");
  chibi::io::GltfAnimation clip;
  clip.name = "walk";
  chibi::io::GltfChannel move{pelvis, "translation", "LINEAR", {0, 1}, Eigen::MatrixXd(2, 3)};
  move.values.row(0) = skin.positions.row(pelvis);
  move.values.row(1) = skin.positions.row(pelvis) + Eigen::RowVector3d(0.1, -0.05, 0.5);
  chibi::io::GltfChannel offset{wrist, "translation", "STEP", {0}, Eigen::MatrixXd(1, 3)};
  offset.values.row(0) = skin.positions.row(wrist) - skin.positions.row(elbow);  // the rest offset
  chibi::io::GltfChannel turn{elbow, "rotation", "LINEAR", {0, 1}, Eigen::MatrixXd(2, 4)};
  turn.values << 0, 0, 0, 1, 0, 0.6, 0, 0.8;
  clip.channels = {move, offset, turn};
  // the wrist a little further out on the SD rig: its constant channel gives the SD offset
  sd.joints[static_cast<std::size_t>(rig.skeleton.find("wrist_l"))].position += Eigen::Vector3d(0.02, 0, 0);
  const auto out = chibi::io::sd_gltf_rig(rig, skin, sd, {clip});
  CHECK(out.leg_scale == doctest::Approx(0.6).epsilon(1e-12));
  REQUIRE(out.animations.size() == 1);
  const auto& c = out.animations[0].channels;
  REQUIRE(c.size() == 3);
  const Eigen::RowVector3d p_sd = sd.joints[static_cast<std::size_t>(rig.skeleton.find("pelvis"))].position.transpose();
  CHECK((c[0].values.row(0) - p_sd).norm() < 1e-12);
  CHECK((c[0].values.row(1) - p_sd - 0.6 * Eigen::RowVector3d(0.1, -0.05, 0.5)).norm() < 1e-12);
  const Eigen::RowVector3d sd_offset = (sd.joints[static_cast<std::size_t>(rig.skeleton.find("wrist_l"))].position -
                                        sd.joints[static_cast<std::size_t>(rig.skeleton.find("elbow_l"))].position)
                                           .transpose();
  CHECK((c[1].values.row(0) - sd_offset).norm() < 1e-12);
  CHECK(c[2].values == turn.values);           // rotations as they are
  CHECK(out.rotation.col(3).minCoeff() == 1);  // no rest rotation in, none out
}
