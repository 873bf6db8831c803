// Loads chibify's glTF output with three.js's own GLTFLoader (npm three, run with node) and checks
// what a game or web user gets: one THREE.SkinnedMesh per primitive, bound to a skeleton of one bone
// per joint, with skinIndex / skinWeight; the rest pose reproduces the positions; turning elbow_l by
// 90 degrees about its joint (three.js's SkinnedMesh.applyBoneTransform per vertex) moves the
// forearm (weighted >= 0.95 to the elbow's subtree) and leaves the vertices it does not weight (the
// torso, the other limbs) in place; every vertex lands on its blend w turn(p) + (1 - w) p, w its
// weight on the subtree; on the samples, the forearm and the torso found by place move and stay.
//
// usage: node load_three.mjs THREE_MODULE_DIR FILE[:SKELETON[:REPORT]]...
//   SKELETON: chibify --save-deformed-skeleton of the same run (its joint count is the bone count)
//   REPORT:   chibify --report of the same run (the vertex and triangle counts, files without UVs);
//             given for the built-in samples, whose arms stand clear of the body: there the forearm
//             and the torso are also found by place (the vertices nearest the distal half of the
//             elbow's bone, and nearest the pelvis and spine bones), without the weights
// Images: node has no DOM, so the texture loader is replaced by one that checks the embedded bytes
// are the PNG or JPEG the file declares (through the blob: URL GLTFLoader makes) and returns an
// empty THREE.Texture; the materials are then checked to have their map.
// Exit code: 0 when every file passes, 1 otherwise, 2 on a usage problem.
import fs from 'node:fs';
import path from 'node:path';
import { resolveObjectURL } from 'node:buffer';
import { pathToFileURL } from 'node:url';

const [threeDir, ...specs] = process.argv.slice(2);
if (!threeDir || specs.length === 0) {
  console.error('usage: node load_three.mjs THREE_MODULE_DIR FILE[:SKELETON[:REPORT]]...');
  process.exit(2);
}
const THREE = await import(pathToFileURL(path.join(threeDir, 'build/three.module.js')).href);
const { GLTFLoader } = await import(pathToFileURL(path.join(threeDir, 'examples/jsm/loaders/GLTFLoader.js')).href);
globalThis.self ??= globalThis;  // GLTFLoader reads self.URL for embedded images
// FileLoader (the data: URI buffer of a .gltf, through node's fetch) reports progress with the DOM's
// ProgressEvent, which node lacks
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) {
    super(type);
    Object.assign(this, init);
  }
};

const magic = { 'image/png': [0x89, 0x50, 0x4e, 0x47], 'image/jpeg': [0xff, 0xd8, 0xff] };
const imagesSeen = [];
class CheckingImageLoader {  // stands in for TextureLoader (which needs document.createElement)
  load(url, onLoad, onProgress, onError) {
    const blob = resolveObjectURL(url);
    if (!blob) return onError(new Error('not a blob: URL from a buffer view: ' + url.slice(0, 40)));
    blob.arrayBuffer().then((b) => {
      const bytes = new Uint8Array(b);
      const m = magic[blob.type];
      if (!m || !m.every((x, i) => bytes[i] === x)) return onError(new Error(`image is not ${blob.type}`));
      imagesSeen.push(blob.type);
      onLoad(new THREE.Texture({ width: 1, height: 1, data: bytes }));
    }, onError);
  }
  setCrossOrigin() { return this; }
  setWithCredentials() { return this; }
  setRequestHeader() { return this; }
}

function parse(file) {
  const bytes = fs.readFileSync(file);
  const data = file.endsWith('.gltf') ? bytes.toString('utf8')
                                      : bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const loader = new GLTFLoader();
  loader.register((parser) => {
    parser.textureLoader = new CheckingImageLoader();
    return { name: 'chibi_test_image_check' };
  });
  return new Promise((resolve, reject) => loader.parse(data, '', resolve, reject));
}

function check(cond, what) {
  if (!cond) throw new Error(what);
}

// The world position of vertex i of `mesh` as three.js skins it with the current bone matrices.
function skinned(mesh, i) {
  const v = new THREE.Vector3().fromBufferAttribute(mesh.geometry.attributes.position, i);
  return mesh.applyBoneTransform(i, v).applyMatrix4(mesh.matrixWorld);
}

// Each bone with a child bone as a segment [bone, start, end] between their rest world positions.
const torsoBones = ['pelvis', 'spine'];  // the segments pelvis -> spine and spine -> chest
function boneSegments(skeleton) {
  const out = [];
  for (const b of skeleton.bones)
    for (const c of b.children)
      if (c.isBone) out.push([b, b.getWorldPosition(new THREE.Vector3()), c.getWorldPosition(new THREE.Vector3())]);
  return out;
}
// The bone of the segment nearest p and where along it (0 at the bone's joint, 1 at its child's).
function nearestBone(segments, p) {
  let best = [null, 0], bestD = Infinity;
  const line = new THREE.Line3(), q = new THREE.Vector3();
  for (const [b, a, c] of segments) {
    line.set(a, c);
    const t = line.closestPointToPointParameter(p, true);
    const d = line.at(t, q).distanceTo(p);
    if (d < bestD) [bestD, best] = [d, [b, t]];
  }
  return best;
}

// Turns bone `name` by 90 degrees about its joint and checks the skin follows.
function pose(scene, meshes, name, height, byPlace) {
  const bone = meshes[0].skeleton.bones.find((b) => b.name === name);
  check(bone, `no bone named ${name}`);
  const subtree = new Set();
  bone.traverse((o) => subtree.add(o));
  const child = bone.children.find((c) => c.isBone);
  const e = bone.getWorldPosition(new THREE.Vector3());
  const dir = child.getWorldPosition(new THREE.Vector3()).sub(e);
  const len = dir.length();
  let axis = new THREE.Vector3().crossVectors(dir, new THREE.Vector3(0, 1, 0));
  if (axis.length() < 1e-6 * len) axis = new THREE.Vector3().crossVectors(dir, new THREE.Vector3(1, 0, 0));
  axis.normalize();
  const turn = new THREE.Quaternion().setFromAxisAngle(axis, Math.PI / 2);  // in the world
  const counts = { moved: 0, still: 0 };
  const segments = boneSegments(meshes[0].skeleton);
  const rest = meshes.map((m) => Array.from({ length: m.geometry.attributes.position.count }, (_, i) => skinned(m, i)));
  // the world turn about the joint, as a turn of the bone in its own frame: Q^-1 turn Q
  const q = bone.getWorldQuaternion(new THREE.Quaternion());
  bone.quaternion.multiply(q.clone().invert().multiply(turn).multiply(q));
  scene.updateMatrixWorld(true);
  let worstBlend = 0, worstStill = 0, travel = 0;
  meshes.forEach((m, k) => {
    const bones = m.skeleton.bones;
    const si = m.geometry.attributes.skinIndex, sw = m.geometry.attributes.skinWeight;
    for (let i = 0; i < si.count; ++i) {
      let w = 0;
      for (let c = 0; c < 4; ++c)
        if (subtree.has(bones[si.getComponent(i, c)])) w += sw.getComponent(i, c);
      // linear blend skinning with every other bone at rest: w of the rigid turn, 1 - w of the rest
      const p = skinned(m, i), p0 = rest[k][i];
      const turned = p0.clone().sub(e).applyQuaternion(turn).add(e);
      worstBlend = Math.max(worstBlend, p.distanceTo(turned.multiplyScalar(w).addScaledVector(p0, 1 - w)));
      if (w >= 0.95) {
        travel = Math.max(travel, p.distanceTo(p0));
        counts.moved += 1;
      } else if (w === 0) {
        worstStill = Math.max(worstStill, p.distanceTo(p0));
        counts.still += 1;
      }
    }
  });
  // by place alone, without the weights: the vertices nearest the distal half of this bone (the
  // forearm) must follow the turn, those nearest the spine's bones (the torso) must not move
  let forearm = 0, torso = 0, worstTorso = 0, laziest = Infinity;
  if (byPlace) meshes.forEach((m, k) => {
    for (let i = 0; i < rest[k].length; ++i) {
      const [b, t] = nearestBone(segments, rest[k][i]);
      const moved = skinned(m, i).distanceTo(rest[k][i]);
      if (b === bone && t > 0.5) {
        const full = rest[k][i].clone().sub(e).applyQuaternion(turn).add(e).distanceTo(rest[k][i]);
        laziest = Math.min(laziest, moved / full);
        forearm += 1;
      } else if (torsoBones.includes(b.name)) {
        worstTorso = Math.max(worstTorso, moved);
        torso += 1;
      }
    }
  });
  if (byPlace) {
    check(forearm >= 10 && torso >= 100, `too few forearm (${forearm}) or torso (${torso}) vertices`);
    check(laziest > 0.8, `a forearm vertex moved only ${laziest} of the turn`);
    check(worstTorso < 1e-6 * height, `a torso vertex moved by ${worstTorso}`);
  }
  check(counts.moved >= 5 && counts.still >= 100, `too few vertices to judge: ${JSON.stringify(counts)}`);
  check(worstBlend < 1e-5 * height, `a vertex is ${worstBlend} from its blend of the turn and the rest`);
  check(travel > 0.5 * len, `the ${name} subtree hardly moved (${travel}, bone length ${len})`);
  check(worstStill < 1e-6 * height, `a vertex ${name} does not weight moved by ${worstStill}`);
  bone.quaternion.multiply(q.clone().invert().multiply(turn).multiply(q).invert());  // back to the rest pose
  scene.updateMatrixWorld(true);
  const place = !byPlace ? '' : `its ${forearm} forearm vertices move by at least ${laziest.toFixed(3)} of a ` +
                                 `rigid turn, its ${torso} torso vertices stay (within ${worstTorso.toExponential(1)}); `;
  return `${name} turned 90 deg: ${place}${counts.moved} vertices weighted >= 0.95 to it travel up to ` +
         `${(travel / len).toFixed(2)} of its length, ${counts.still} unweighted stay (within ` +
         `${worstStill.toExponential(1)}), every vertex within ${worstBlend.toExponential(1)} of its blend`;
}

let bad = 0;
for (const spec of specs) {
  const [file, skeletonFile, reportFile] = spec.split(':');
  const name = path.basename(file);
  try {
    imagesSeen.length = 0;
    const gltf = await parse(file);
    const scene = gltf.scene;
    scene.updateMatrixWorld(true);
    const meshes = [];
    scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
    check(meshes.length >= 1 && meshes.every((m) => m.isSkinnedMesh), `meshes: ${meshes.map((m) => m.type)}`);
    const skeleton = meshes[0].skeleton;
    check(meshes.every((m) => m.skeleton === skeleton), 'one skeleton for every primitive');
    check(skeleton.bones.every((b) => b.isBone), 'every joint a THREE.Bone');
    for (const m of meshes) {
      const a = m.geometry.attributes;
      check(a.position && a.normal && a.skinIndex && a.skinWeight, `attributes: ${Object.keys(a)}`);
      check(a.skinIndex.itemSize === 4 && a.skinWeight.itemSize === 4, 'four influences a vertex');
    }
    let notes = [`${meshes.length} SkinnedMesh, ${skeleton.bones.length} bones`];
    if (skeletonFile) {
      const joints = fs.readFileSync(skeletonFile, 'utf8').split('\n').filter((l) => l.startsWith('joint ')).length;
      check(skeleton.bones.length === joints, `${skeleton.bones.length} bones, the skeleton has ${joints} joints`);
    }
    if (reportFile) {
      const r = JSON.parse(fs.readFileSync(reportFile, 'utf8'));
      const a = meshes[0].geometry.attributes;
      check(meshes.length === 1 && a.position.count === r.vertices, `${a.position.count} vertices, chibify ${r.vertices}`);
      check(meshes[0].geometry.index.count === 3 * r.faces, `${meshes[0].geometry.index.count / 3} triangles, chibify ${r.faces}`);
      notes.push(`${r.vertices} vertices and ${r.faces} triangles as chibify wrote`);
    }
    // the rest pose: three.js's skinning gives back the positions
    const box = new THREE.Box3();
    let rest = 0;
    for (const m of meshes)
      for (let i = 0; i < m.geometry.attributes.position.count; ++i) {
        const p = new THREE.Vector3().fromBufferAttribute(m.geometry.attributes.position, i).applyMatrix4(m.matrixWorld);
        box.expandByPoint(p);
        rest = Math.max(rest, skinned(m, i).distanceTo(p));
      }
    const height = box.max.y - box.min.y;
    check(rest < 1e-5 * height, `the rest pose moves a vertex by ${rest}`);
    const maps = meshes.filter((m) => m.material.map).length;
    if (imagesSeen.length) notes.push(`textures ${imagesSeen.join(', ')} on ${maps} of ${meshes.length} materials`);
    check(imagesSeen.length === 0 || maps === meshes.length, 'a loaded texture on every material');
    if (skeleton.bones.some((b) => b.name === 'elbow_l')) notes.push(pose(scene, meshes, 'elbow_l', height, !!reportFile));
    console.log(`${name}: ok: ${notes.join('; ')}`);
  } catch (e) {
    bad += 1;
    console.log(`${name}: FAILED: ${e && e.message ? e.message : e}`);
  }
}
process.exit(bad ? 1 : 0);
