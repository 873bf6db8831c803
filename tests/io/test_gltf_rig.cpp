// A glTF skin mapped onto the human template (chibi/io/gltf_rig.hpp): the sample human's rig
// written as .glb / .gltf with its joints renamed to the Mixamo, rigify and VRM conventions (with
// a clavicle, an extra neck joint, a two-joint finger and, for rigify and VRM, no head-top
// joint), read back, mapped by name; the finger's weight folded onto the forearm; the extra
// joints carried with their bone by a known rotation and scale.
#include <chibi/io/gltf.hpp>
#include <chibi/io/gltf_rig.hpp>
#include <chibi/samples/samples.hpp>

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <map>
#include <string>
#include <vector>

namespace {

struct InputRig {
  chibi::Skeleton<double> skeleton;            // custom: names and positions only
  Eigen::MatrixXd W;                           // #V by #joints
  std::map<std::string, std::string> renamed;  // template joint -> rig name
};

/// The sample human's skeleton renamed, with a clavicle before each shoulder, a joint halfway up
/// the neck, a two-joint index finger on the left hand and (without head top) no head joint.
/// Weights: each vertex wholly on the joint its nearest bone turns about (the finger's vertices,
/// those past the left wrist, on the finger).
InputRig make_rig(const chibi::samples::Sample<double>& s, const std::map<std::string, std::string>& names,
                  const std::string& clavicle_l, const std::string& mid_neck, const std::string& finger1,
                  const std::string& finger2, bool head_top) {
  const auto& t = s.skeleton;
  InputRig in;
  auto& k = in.skeleton;
  std::map<std::string, int> idx;
  auto add = [&](const std::string& key, const std::string& name, const Eigen::Vector3d& p, int parent) {
    idx[key] = k.add(name, p, parent, chibi::BoneLabel::other);
    in.renamed[key] = name;
  };
  auto pos = [&](const char* n) { return t.joints[static_cast<std::size_t>(t.at(n))].position; };
  add("pelvis", names.at("pelvis"), pos("pelvis"), -1);
  add("spine", names.at("spine"), pos("spine"), idx["pelvis"]);
  add("chest", names.at("chest"), pos("chest"), idx["spine"]);
  add("mid_neck", mid_neck, 0.5 * (pos("chest") + pos("neck")), idx["chest"]);
  add("neck", names.at("neck"), pos("neck"), idx["mid_neck"]);
  if (head_top) add("head", names.at("head"), pos("head"), idx["neck"]);
  for (const std::string sd : {"_l", "_r"}) {
    const std::string clav = sd == "_l" ? clavicle_l : clavicle_l + "R";
    add("clavicle" + sd, clav, 0.5 * (pos("chest") + pos(("shoulder" + sd).c_str())), idx["chest"]);
    add("shoulder" + sd, names.at("shoulder" + sd), pos(("shoulder" + sd).c_str()), idx["clavicle" + sd]);
    add("elbow" + sd, names.at("elbow" + sd), pos(("elbow" + sd).c_str()), idx["shoulder" + sd]);
    add("wrist" + sd, names.at("wrist" + sd), pos(("wrist" + sd).c_str()), idx["elbow" + sd]);
    add("hip" + sd, names.at("hip" + sd), pos(("hip" + sd).c_str()), idx["pelvis"]);
    add("knee" + sd, names.at("knee" + sd), pos(("knee" + sd).c_str()), idx["hip" + sd]);
    add("ankle" + sd, names.at("ankle" + sd), pos(("ankle" + sd).c_str()), idx["knee" + sd]);
  }
  const Eigen::Vector3d wrist = pos("wrist_l"), arm = (pos("wrist_l") - pos("elbow_l")).normalized();
  add("finger1", finger1, wrist + 0.03 * arm + Eigen::Vector3d(0, 0, 0.01), idx["wrist_l"]);
  add("finger2", finger2, wrist + 0.07 * arm + Eigen::Vector3d(0, 0, 0.01), idx["finger1"]);
  // weights: the nearest bone of the sample's skeleton, on its parent joint
  const auto& V = s.mesh.V;
  in.W = Eigen::MatrixXd::Zero(V.rows(), static_cast<Eigen::Index>(k.joints.size()));
  const auto bones = t.bones();
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const Eigen::Vector3d x = V.row(v).transpose();
    double best = 1e300;
    std::string joint;
    for (const auto& b : bones) {
      const Eigen::Vector3d a = t.joints[static_cast<std::size_t>(b.parent)].position,
                            c = t.joints[static_cast<std::size_t>(b.child)].position;
      const double u = std::clamp((x - a).dot(c - a) / (c - a).squaredNorm(), 0.0, 1.0);
      const double d = (x - a - u * (c - a)).norm();
      if (d < best) best = d, joint = t.joints[static_cast<std::size_t>(b.parent)].name;
    }
    if ((x - wrist).dot(arm) > 0.02 && joint == "elbow_l") joint = "finger1";
    in.W(v, idx.at(joint)) = 1;
  }
  return in;
}

std::map<std::string, std::string> mixamo() {
  std::map<std::string, std::string> n = {
      {"pelvis", "Hips"}, {"spine", "Spine"}, {"chest", "Spine2"}, {"neck", "Head"}, {"head", "HeadTop_End"}};
  for (const std::string sd : {"_l", "_r"}) {
    const std::string side = sd == "_l" ? "Left" : "Right";
    n["shoulder" + sd] = side + "Arm";
    n["elbow" + sd] = side + "ForeArm";
    n["wrist" + sd] = side + "Hand";
    n["hip" + sd] = side + "UpLeg";
    n["knee" + sd] = side + "Leg";
    n["ankle" + sd] = side + "Foot";
  }
  for (auto& [k, v] : n) v = "mixamorig:" + v;
  return n;
}

std::map<std::string, std::string> rigify() {
  std::map<std::string, std::string> n = {
      {"pelvis", "DEF-spine"}, {"spine", "DEF-spine.001"}, {"chest", "DEF-spine.003"}, {"neck", "DEF-spine.006"}};
  for (const std::string sd : {"_l", "_r"}) {
    const std::string side = sd == "_l" ? ".L" : ".R";
    n["shoulder" + sd] = "DEF-upper_arm" + side;
    n["elbow" + sd] = "DEF-forearm" + side;
    n["wrist" + sd] = "DEF-hand" + side;
    n["hip" + sd] = "DEF-thigh" + side;
    n["knee" + sd] = "DEF-shin" + side;
    n["ankle" + sd] = "DEF-foot" + side;
  }
  return n;
}

/// VRoid-like node names; the VRM humanoid bones go into the file's VRMC_vrm extension.
std::map<std::string, std::string> vroid() {
  std::map<std::string, std::string> n = {{"pelvis", "J_Bip_C_Hips"},
                                          {"spine", "J_Bip_C_Spine"},
                                          {"chest", "J_Bip_C_UpperChest"},
                                          {"neck", "J_Bip_C_Head"}};
  for (const std::string sd : {"_l", "_r"}) {
    const std::string side = sd == "_l" ? "J_Bip_L_" : "J_Bip_R_";
    n["shoulder" + sd] = side + "UpperArm";
    n["elbow" + sd] = side + "LowerArm";
    n["wrist" + sd] = side + "Hand";
    n["hip" + sd] = side + "UpperLeg";
    n["knee" + sd] = side + "LowerLeg";
    n["ankle" + sd] = side + "Foot";
  }
  return n;
}

const std::map<std::string, std::string> kVrmBone = {{"pelvis", "hips"},
                                                     {"spine", "spine"},
                                                     {"chest", "upperChest"},
                                                     {"neck", "head"},
                                                     {"shoulder_l", "leftUpperArm"},
                                                     {"elbow_l", "leftLowerArm"},
                                                     {"wrist_l", "leftHand"},
                                                     {"hip_l", "leftUpperLeg"},
                                                     {"knee_l", "leftLowerLeg"},
                                                     {"ankle_l", "leftFoot"},
                                                     {"shoulder_r", "rightUpperArm"},
                                                     {"elbow_r", "rightLowerArm"},
                                                     {"wrist_r", "rightHand"},
                                                     {"hip_r", "rightUpperLeg"},
                                                     {"knee_r", "rightLowerLeg"},
                                                     {"ankle_r", "rightFoot"}};

}  // namespace

TEST_CASE("glTF rig: Mixamo, rigify and VRM skins map onto the human template; extras follow their bone") {
  const auto s = chibi::samples::human<double>();
  struct Case {
    const char* convention;
    std::map<std::string, std::string> names;
    const char *clavicle, *mid_neck, *finger1, *finger2;
    bool head_top, vrm;
  };
  const Case cases[] = {
      {"mixamo", mixamo(), "mixamorig:LeftShoulder", "mixamorig:Neck", "mixamorig:LeftHandIndex1",
       "mixamorig:LeftHandIndex2", true, false},
      {"rigify", rigify(), "DEF-shoulder.L", "DEF-spine.004", "DEF-f_index.01.L", "DEF-f_index.02.L", false, false},
      {"vrm", vroid(), "J_Bip_L_Shoulder", "J_Bip_C_Neck", "J_Bip_L_Index1", "J_Bip_L_Index2", false, true},
  };
  for (const Case& c : cases) {
    CAPTURE(std::string(c.convention));
    const InputRig in = make_rig(s, c.names, c.clavicle, c.mid_neck, c.finger1, c.finger2, c.head_top);
    chibi::io::GltfOptions go;
    go.weights_per_joint = true;
    std::string file =
        chibi::io::write_gltf_string(chibi::io::GltfContainer::gltf, s.mesh.V, s.mesh.F, in.skeleton, in.W, {}, go);
    if (c.vrm) {  // the humanoid bones by node (node 0 is the mesh, node 1 + j joint j)
      std::string bones;
      for (const auto& [t, bone] : kVrmBone)
        bones += (bones.empty() ? "" : ",") + std::string("\"") + bone +
                 "\":{\"node\":" + std::to_string(1 + in.skeleton.find(in.renamed.at(t))) + "}";
      file.insert(1, "\"extensionsUsed\":[\"VRMC_vrm\"],\"extensions\":{\"VRMC_vrm\":{\"humanoid\":{\"humanBones\":{" +
                         bones + "}}}},");
    }
    const auto m = chibi::io::read_gltf_string(file, "rig.gltf");
    REQUIRE(m.skin);
    const auto rig = chibi::io::map_gltf_rig(*m.skin, m.V);
    CHECK(rig.convention == c.convention);
    // which joint became which template joint
    for (std::size_t t = 0; t < rig.skeleton.joints.size(); ++t) {
      const std::string& tname = rig.skeleton.joints[t].name;
      CAPTURE(tname);
      if (tname == "head" && !c.head_top) {
        CHECK(rig.rig_joint[t] == -1);
        continue;
      }
      REQUIRE(rig.rig_joint[t] >= 0);
      CHECK(m.skin->names[static_cast<std::size_t>(rig.rig_joint[t])] == in.renamed.at(tname));
    }
    // a head top placed by chibi: above the neck, near the sample's head top (its highest head vertex)
    const auto& sk = rig.skeleton;
    const Eigen::Vector3d head = sk.joints[static_cast<std::size_t>(sk.at("head"))].position;
    const Eigen::Vector3d true_head = s.skeleton.joints[static_cast<std::size_t>(s.skeleton.at("head"))].position;
    CHECK((head - true_head).norm() < 0.1 * (true_head.y() - s.mesh.V.col(1).minCoeff()));
    // the extras: what they follow (bones are stored on their child joint)
    const auto bones = sk.bones();
    auto bone_to = [&](const char* child) {
      for (std::size_t b = 0; b < bones.size(); ++b)
        if (sk.joints[static_cast<std::size_t>(bones[b].child)].name == child) return static_cast<int>(b);
      return -1;
    };
    auto rig_index = [&](const std::string& name) {
      for (std::size_t j = 0; j < m.skin->names.size(); ++j)
        if (m.skin->names[j] == name) return j;
      FAIL("no rig joint " << name);
      return std::size_t{0};
    };
    CHECK(rig.follows[rig_index(c.finger1)] == bone_to("wrist_l"));
    CHECK(rig.follows[rig_index(c.finger2)] == bone_to("wrist_l"));
    CHECK(rig.follows[rig_index(c.clavicle)] == bone_to("shoulder_l"));
    CHECK(rig.follows[rig_index(c.mid_neck)] == bone_to("neck"));
    // weights: rows sum to 1; the finger's vertices on the forearm, a clavicle-free torso on the body
    for (Eigen::Index v = 0; v < rig.W.rows(); ++v) REQUIRE(std::abs(rig.W.row(v).sum() - 1) < 1e-9);
    int finger_vertices = 0;
    for (Eigen::Index v = 0; v < m.V.rows(); ++v)
      if (m.skin->W(v, static_cast<Eigen::Index>(rig_index(c.finger1))) > 0) {
        ++finger_vertices;
        CHECK(rig.W(v, bone_to("wrist_l")) == doctest::Approx(1));
      }
    CHECK(finger_vertices > 0);
    // carried: the forearm turned 90 degrees at the elbow and halved; the finger turns and
    // scales with it, a leg joint stays
    chibi::Skeleton<double> d = sk;
    const Eigen::Vector3d elbow = sk.joints[static_cast<std::size_t>(sk.at("elbow_l"))].position;
    auto& w = d.joints[static_cast<std::size_t>(d.at("wrist_l"))].position;
    // about an axis across the forearm (a segment does not tell a twist about itself)
    const Eigen::Vector3d axis = (w - elbow).cross(Eigen::Vector3d::UnitY()).normalized();
    const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, axis).toRotationMatrix();
    w = elbow + 0.5 * R * (w - elbow);
    const auto P = chibi::io::carry_gltf_rig(rig, *m.skin, d);
    const std::size_t f2 = rig_index(c.finger2), wr = rig_index(in.renamed.at("wrist_l"));
    const Eigen::Vector3d x = m.skin->positions.row(static_cast<Eigen::Index>(f2)).transpose();
    const Eigen::Vector3d expected = elbow + 0.5 * R * (x - elbow);
    CHECK((P.row(static_cast<Eigen::Index>(f2)).transpose() - expected).norm() < 1e-6);
    CHECK((P.row(static_cast<Eigen::Index>(wr)).transpose() - w).norm() < 1e-12);
    const std::size_t kn = rig_index(in.renamed.at("knee_l"));
    CHECK((P.row(static_cast<Eigen::Index>(kn)) - m.skin->positions.row(static_cast<Eigen::Index>(kn))).norm() < 1e-12);
  }
}

TEST_CASE("glTF rig: a skin that is no human by names or topology is refused by name") {
  chibi::io::GltfSkin skin;
  skin.names = {"a", "b", "c"};
  skin.parent = {-1, 0, 1};
  skin.positions = chibi::Positions<double>::Zero(3, 3);
  skin.positions(1, 1) = 1;
  skin.positions(2, 1) = 2;
  skin.W = Eigen::MatrixXd::Constant(4, 3, 1.0 / 3);
  const chibi::Positions<double> V = chibi::Positions<double>::Zero(4, 3);
  CHECK_THROWS_WITH_AS(chibi::io::map_gltf_rig(skin, V), doctest::Contains("could not be mapped onto the human"),
                       chibi::InvalidInput);
  skin.parent = {-1, -1, 1};
  CHECK_THROWS_WITH_AS(chibi::io::map_gltf_rig(skin, V), doctest::Contains("2 root joints"), chibi::InvalidInput);
  skin.parent = {-1, 2, 1};
  CHECK_THROWS_WITH_AS(chibi::io::map_gltf_rig(skin, V), doctest::Contains("joint 1 'b' is on a cycle"),
                       chibi::InvalidInput);
  skin.parent = {-1, 0, 7};
  CHECK_THROWS_WITH_AS(chibi::io::map_gltf_rig(skin, V), doctest::Contains("has parent 7"), chibi::InvalidInput);
}
