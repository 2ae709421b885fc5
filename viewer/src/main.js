// The page of `talus view`: replays a run from the data that the talus binary embeds in the page
// (<script id="talus-run" type="application/json">, format `talus-view` 1, written by
// crates/talus-view). Bricks are instanced meshes, one per shape; the frames are interpolated in
// time so that playback is smooth even when the run wrote one frame every 0.1 s.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { ConvexGeometry } from 'three/addons/geometries/ConvexGeometry.js';
import { buildUi } from './ui.js';
import { colormap } from './colour.js';

const run = JSON.parse(document.getElementById('talus-run').textContent);

// Typed arrays from base64 (the Rust side writes little-endian, as every browser's typed
// arrays are in practice).
function decode(b64, Type) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return new Type(bytes.buffer);
}

const N = run.ids.length;
const F = run.times.length;
const qpos = decode(run.position.data, Int16Array); // F x N x 3
const qquat = decode(run.orientation, Int16Array); // F x N x 4
const present = run.present ? decode(run.present, Uint8Array) : null; // F x N, 1 = in frame
const speed = decode(run.speed.data, Float32Array); // F x N, m/s
const dissipation = run.dissipation ? decode(run.dissipation.data, Float32Array) : null; // J

// Dequantised state of body b in frame f.
const { offset, step } = run.position;
function positionOf(f, b, out) {
  const k = 3 * (f * N + b);
  return out.set(
    offset[0] + (qpos[k] + 32767) * step[0],
    offset[1] + (qpos[k + 1] + 32767) * step[1],
    offset[2] + (qpos[k + 2] + 32767) * step[2],
  );
}
function quaternionOf(f, b, out) {
  const k = 4 * (f * N + b);
  // Stored as [w, i, j, k] scaled by 32767; three.js takes (x, y, z, w).
  return out.set(qquat[k + 1], qquat[k + 2], qquat[k + 3], qquat[k]).normalize();
}
const isPresent = (f, b) => !present || present[f * N + b] === 1;

// A sphero-polyhedron (core polyhedron swept by a sphere of radius r) drawn as the convex hull of
// its vertices moved by r along the face normals (faces at their true offset) and along the
// directions of a subdivided icosahedron (edges and corners rounded by facets).
const SPHERE = (() => {
  const g = new THREE.IcosahedronGeometry(1, 1).getAttribute('position');
  const seen = new Map();
  for (let i = 0; i < g.count; i++) {
    const v = new THREE.Vector3().fromBufferAttribute(g, i);
    seen.set(v.toArray().map((x) => x.toFixed(5)).join(','), v);
  }
  return [...seen.values()];
})();
function shapeGeometry(shape) {
  const verts = shape.vertices.map((v) => new THREE.Vector3(...v));
  const dirs = [...SPHERE];
  for (const face of shape.faces) {
    if (face.length < 3) continue;
    const [a, b, c] = face.slice(0, 3).map((i) => verts[i]);
    const n = new THREE.Vector3().subVectors(b, a).cross(new THREE.Vector3().subVectors(c, a));
    if (n.lengthSq() > 0) dirs.push(n.normalize(), n.clone().negate()); // a lone board face has two sides
  }
  // A shape without thickness (r = 0 board) would give a degenerate hull: draw it 0.1 mm thick.
  const r = Math.max(shape.radius, 1e-4);
  const pts = [];
  for (const v of verts) for (const d of dirs) pts.push(v.clone().addScaledVector(d, r));
  return new ConvexGeometry(pts);
}

// Scene, camera, lights.
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f4f2);
scene.add(new THREE.HemisphereLight(0xffffff, 0x5a5a55, 1.1));
const sun = new THREE.DirectionalLight(0xffffff, 1.4);
sun.position.set(0.4, 1, 0.7);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(40, 1, 1e-3, 100);
const controls = new OrbitControls(camera, renderer.domElement);

// Bricks: one instanced mesh per shape; slot[b] = [mesh, instance].
const brickMaterial = new THREE.MeshLambertMaterial({ color: 0xffffff, flatShading: true });
const counts = run.shapes.map(() => 0);
run.body_shape.forEach((s) => counts[s]++);
const meshes = run.shapes.map((shape, s) => {
  const m = new THREE.InstancedMesh(shapeGeometry(shape), brickMaterial, counts[s]);
  m.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
  m.frustumCulled = false; // the instances move; the base geometry's bounds say nothing
  scene.add(m);
  return m;
});
const used = run.shapes.map(() => 0);
const slot = run.body_shape.map((s) => [meshes[s], used[s]++]);

// Supports: translucent, with their edges, moved at their velocity and hidden once removed.
const supports = run.supports.map((sp) => {
  const geom = shapeGeometry(sp.shape);
  const mesh = new THREE.Mesh(
    geom,
    new THREE.MeshLambertMaterial({ color: 0x9aa3ad, transparent: true, opacity: 0.45, depthWrite: false }),
  );
  mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(geom, 30), new THREE.LineBasicMaterial({ color: 0x5d6670 })));
  scene.add(mesh);
  return { sp, mesh, q0: new THREE.Quaternion(sp.orientation[1], sp.orientation[2], sp.orientation[3], sp.orientation[0]) };
});

// Frame lookup: the frame before t and the fraction of the way to the next.
function frameAt(t) {
  let i = 0;
  while (i + 1 < F && run.times[i + 1] <= t) i++;
  if (i + 1 >= F) return [F - 1, F - 1, 0];
  const a = (t - run.times[i]) / (run.times[i + 1] - run.times[i]);
  return [i, i + 1, Math.min(Math.max(a, 0), 1)];
}

const ui = buildUi(run, { onTime: (t) => setTime(t), onColour: () => setTime(state.t) });
const state = { t: run.times[0], positions: new Float64Array(3 * N) };
const [pa, pb, qa, qb, one] = [new THREE.Vector3(), new THREE.Vector3(), new THREE.Quaternion(), new THREE.Quaternion(), new THREE.Vector3(1, 1, 1)];
const hidden = new THREE.Matrix4().makeScale(0, 0, 0);
const matrix = new THREE.Matrix4();
const colour = new THREE.Color();
let dirty = true;

// Puts every body and support where it is at time t (s), coloured by the chosen quantity.
function setTime(t) {
  state.t = t;
  const [i, j, a] = frameAt(t);
  const mode = ui.colourMode();
  for (let b = 0; b < N; b++) {
    const [mesh, k] = slot[b];
    const inI = isPresent(i, b), inJ = isPresent(j, b);
    if (!inI && !inJ) {
      mesh.setMatrixAt(k, hidden);
      state.positions.fill(NaN, 3 * b, 3 * b + 3);
      continue;
    }
    // A body in one of the two frames only is drawn where that frame has it.
    const [f0, f1, w] = inI && inJ ? [i, j, a] : inI ? [i, i, 0] : [j, j, 0];
    positionOf(f0, b, pa).lerp(positionOf(f1, b, pb), w);
    quaternionOf(f0, b, qa).slerp(quaternionOf(f1, b, qb), w);
    mesh.setMatrixAt(k, matrix.compose(pa, qa, one));
    state.positions[3 * b] = pa.x;
    state.positions[3 * b + 1] = pa.y;
    state.positions[3 * b + 2] = pa.z;
    const at = (arr) => arr[f0 * N + b] * (1 - w) + arr[f1 * N + b] * w;
    const x = mode === 'dissipation' ? ui.scale.dissipation(at(dissipation)) : ui.scale.speed(at(speed));
    mesh.setColorAt(k, colormap(x, colour));
  }
  for (const m of meshes) {
    m.instanceMatrix.needsUpdate = true;
    if (m.instanceColor) m.instanceColor.needsUpdate = true;
  }
  for (const { sp, mesh, q0 } of supports) {
    const dt = t - sp.time;
    mesh.visible = sp.removed_at === null || t < sp.removed_at;
    mesh.position.set(...sp.position).addScaledVector(new THREE.Vector3(...sp.velocity), dt);
    const w = new THREE.Vector3(...sp.angular_velocity);
    const angle = w.length() * dt;
    mesh.quaternion.copy(q0);
    if (angle !== 0) mesh.quaternion.premultiply(new THREE.Quaternion().setFromAxisAngle(w.normalize(), angle));
  }
  ui.showTime(t);
  dirty = true;
}

// The camera looks at the bricks' extent over the whole run, from the side and above.
function frameCamera() {
  const box = new THREE.Box3();
  const p = new THREE.Vector3();
  for (let f = 0; f < F; f++) for (let b = 0; b < N; b++) if (isPresent(f, b)) box.expandByPoint(positionOf(f, b, p));
  const centre = box.getCenter(new THREE.Vector3());
  const size = Math.max(box.getSize(new THREE.Vector3()).length(), 0.05);
  camera.position.copy(centre).addScaledVector(new THREE.Vector3(0.3, 0.45, 1).normalize(), 1.1 * size);
  camera.near = size / 1000;
  camera.far = size * 100;
  controls.target.copy(centre);
  controls.update();
}

function resize() {
  renderer.setSize(window.innerWidth, window.innerHeight);
  camera.aspect = window.innerWidth / Math.max(window.innerHeight, 1);
  camera.updateProjectionMatrix();
  dirty = true;
}
window.addEventListener('resize', resize);
controls.addEventListener('change', () => (dirty = true));

// Drawn on demand: a still page costs nothing.
let last = performance.now();
function loop(now) {
  const wall = (now - last) / 1000;
  last = now;
  if (ui.playing()) {
    const end = run.times[F - 1];
    const t = state.t >= end ? run.times[0] : Math.min(state.t + wall * ui.rate(), end);
    ui.setSlider(t);
    setTime(t);
  }
  if (dirty) {
    renderer.render(scene, camera);
    dirty = false;
  }
  requestAnimationFrame(loop);
}

resize();
frameCamera();
setTime(state.t);
renderer.render(scene, camera);
requestAnimationFrame(loop);

// For tests and the console: what the page shows, read back.
window.talusView = {
  bricks: N,
  frames: F,
  times: run.times,
  time: () => state.t,
  setTime: (t) => { ui.setSlider(t); setTime(t); renderer.render(scene, camera); },
  positions: () => Array.from(state.positions),
  drawn: () => meshes.reduce((s, m) => s + m.count, 0),
  dissipation: (f) => (dissipation ? Array.from(dissipation.subarray(f * N, (f + 1) * N)) : null),
  ready: true,
};
