// Plays the clip of an animated rig and of its SD output with three.js's own GLTFLoader and
// AnimationMixer (npm three, run with node; independent of chibi) and compares them at several
// times: the SD limbs (bone to child bone, world positions as three.js poses them) point where the
// input's do, and the hips' move from the rest is the input's times the leg scale (the SD thighs and
// shins over the input's, measured here on the rest bones).
//
// usage: node play_three.mjs THREE_MODULE_DIR IN.glb SD.glb
// Exit code: 0 when it holds, 1 otherwise.
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const [threeDir, inFile, sdFile] = process.argv.slice(2);
const THREE = await import(pathToFileURL(path.join(threeDir, 'build/three.module.js')).href);
const { GLTFLoader } = await import(pathToFileURL(path.join(threeDir, 'examples/jsm/loaders/GLTFLoader.js')).href);
globalThis.self ??= globalThis;

function parse(file) {
  const b = fs.readFileSync(file);
  const data = b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
  return new Promise((resolve, reject) => new GLTFLoader().parse(data, '', resolve, reject));
}

const M = 'mixamorig';  // three.js drops the ':' of node names
function bones(gltf) {
  const out = {};
  gltf.scene.traverse((o) => {
    if (o.isBone) out[o.name] = o;
  });
  return out;
}
const pos = (b, name) => {
  const bone = b[M + name];
  if (!bone) throw new Error('no bone ' + M + name + ' (bones: ' + Object.keys(b).join(' ') + ')');
  return new THREE.Vector3().setFromMatrixPosition(bone.matrixWorld);
};
const dir = (b, from, to) => pos(b, to).sub(pos(b, from));
const deg = (a, b) => THREE.MathUtils.radToDeg(a.angleTo(b));

try {
  const [a, s] = [await parse(inFile), await parse(sdFile)];
  if (a.animations.length !== 1 || s.animations.length !== 1) throw new Error('expected one clip in each file');
  const ba = bones(a), bs = bones(s);
  a.scene.updateMatrixWorld(true);
  s.scene.updateMatrixWorld(true);
  const leg = (b) => ['Left', 'Right'].reduce((l, side) =>
    l + dir(b, side + 'UpLeg', side + 'Leg').length() + dir(b, side + 'Leg', side + 'Foot').length(), 0);
  const k = leg(bs) / leg(ba);
  const hips0 = [pos(ba, 'Hips'), pos(bs, 'Hips')];
  const mixers = [new THREE.AnimationMixer(a.scene), new THREE.AnimationMixer(s.scene)];
  mixers[0].clipAction(a.animations[0]).play();
  mixers[1].clipAction(s.animations[0]).play();
  const report = [`leg scale ${k.toFixed(4)}`];
  let worst = 0;
  for (const t of [0.5, 1.0, 1.5, 1.9]) {
    for (const [m, g] of [[mixers[0], a], [mixers[1], s]]) {
      m.setTime(t);
      g.scene.updateMatrixWorld(true);
    }
    for (const [p, c] of [['LeftArm', 'LeftForeArm'], ['LeftForeArm', 'LeftHand'], ['RightForeArm', 'RightHand'],
                          ['LeftLeg', 'LeftFoot'], ['Spine', 'Spine2']]) {
      const e = deg(dir(ba, p, c), dir(bs, p, c));
      worst = Math.max(worst, e);
      if (!(e < 2)) throw new Error(`t=${t}: ${p} -> ${c} is ${e.toFixed(2)} degrees off the input's`);
    }
    const ma = pos(ba, 'Hips').sub(hips0[0]), ms = pos(bs, 'Hips').sub(hips0[1]);
    if (!(ma.length() > 0.01)) throw new Error(`t=${t}: the input's hips do not move`);
    const err = ms.clone().sub(ma.clone().multiplyScalar(k)).length();
    if (!(err < 1e-4)) throw new Error(`t=${t}: the SD hips moved ${ms.toArray()} for ${ma.toArray()} x ${k}`);
  }
  report.push(`limbs within ${worst.toFixed(3)} degrees at t = 0.5, 1, 1.5, 1.9 s`);
  console.log('ok: ' + report.join(', '));
} catch (e) {
  console.log('FAILED: ' + e.message);
  process.exit(1);
}
