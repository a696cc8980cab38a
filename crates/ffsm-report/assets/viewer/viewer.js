// The viewer module of animation.html: builds the three.js scene from the embedded data, plays the run back, draws the time-series panels with a cursor, and fills the window.ffsmViewer test hook (docs/conventions.md).
//
// No kinematics here: every body pose and end-effector position comes from the embedded frames
// (forward kinematics done in Rust). Between frames k and k+1 at time t, with
// a = (t - t_k) / (t_{k+1} - t_k): positions p_k + a (p_{k+1} - p_k), orientations slerp; at a
// frame's time exactly that frame. The end-effector marker and eePosition() use the same rule.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const start = window.__ffsmViewerStart;
delete window.__ffsmViewerStart;

const D = JSON.parse(document.getElementById('ffsm-data').textContent);
const T = D.t;
const NF = T.length;
const NB = D.bodies.length;
const T0 = T[0];
const T1 = T[NF - 1];

// ---------------------------------------------------------------- interpolation

/** The frame k with T[k] <= t < T[k+1] (clamped) and the fraction a in [0, 1]. */
function locate(t) {
  if (!(t > T0)) return [0, 0];
  if (t >= T1) return [NF - 1, 0];
  let lo = 0;
  let hi = NF - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (T[mid] <= t) lo = mid; else hi = mid;
  }
  return [lo, (t - T[lo]) / (T[lo + 1] - T[lo])];
}

/** Linear interpolation of a 3-vector stored at `stride` numbers per frame from `offset`. */
function lerp3(arr, stride, offset, k, a) {
  const i = k * stride + offset;
  if (a === 0) return [arr[i], arr[i + 1], arr[i + 2]];
  const j = i + stride;
  return [
    arr[i] + a * (arr[j] - arr[i]),
    arr[i + 1] + a * (arr[j + 1] - arr[i + 1]),
    arr[i + 2] + a * (arr[j + 2] - arr[i + 2]),
  ];
}

const qa = new THREE.Quaternion();
const qb = new THREE.Quaternion();

/** Pose of body b at (k, a): sets obj.position and obj.quaternion. */
function setBodyPose(obj, b, k, a) {
  const stride = NB * 7;
  const p = lerp3(D.body_poses, stride, b * 7, k, a);
  obj.position.set(p[0], p[1], p[2]);
  const i = k * stride + b * 7 + 3;
  // Stored [w, x, y, z]; three.js takes (x, y, z, w).
  qa.set(D.body_poses[i + 1], D.body_poses[i + 2], D.body_poses[i + 3], D.body_poses[i]);
  if (a === 0) {
    obj.quaternion.copy(qa);
  } else {
    const j = i + stride;
    qb.set(D.body_poses[j + 1], D.body_poses[j + 2], D.body_poses[j + 3], D.body_poses[j]);
    obj.quaternion.slerpQuaternions(qa, qb, a);
  }
}

// ---------------------------------------------------------------- scene

const canvas = document.getElementById('scene');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
renderer.setClearColor(0x1b1e23);
const scene = new THREE.Scene();
THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1e5);
camera.up.set(0, 0, 1);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.position.set(3, -5, 8);
scene.add(sun);

// The extent of everything that moves, for sizes and the camera.
const box = new THREE.Box3();
for (let k = 0; k < NF; k++) {
  for (let b = 0; b < NB; b++) {
    const i = (k * NB + b) * 7;
    box.expandByPoint(new THREE.Vector3(D.body_poses[i], D.body_poses[i + 1], D.body_poses[i + 2]));
  }
  box.expandByPoint(new THREE.Vector3(D.ee[3 * k], D.ee[3 * k + 1], D.ee[3 * k + 2]));
}
const extent = Math.max(box.getSize(new THREE.Vector3()).length(), 1e-3);

const PALETTE = [0x8d99ae, 0x5c7cfa, 0x4dabf7, 0x38d9a9, 0x94d82d, 0xfcc419, 0xff922b, 0xf06595];
function material(color, index) {
  if (color) {
    return new THREE.MeshStandardMaterial({
      color: new THREE.Color(color[0], color[1], color[2]),
      transparent: color[3] < 1,
      opacity: color[3],
      metalness: 0.1,
      roughness: 0.6,
    });
  }
  return new THREE.MeshStandardMaterial({ color: PALETTE[index % PALETTE.length], metalness: 0.15, roughness: 0.55 });
}

function setPose(obj, pose) {
  obj.position.set(pose[0], pose[1], pose[2]);
  obj.quaternion.set(pose[4], pose[5], pose[6], pose[3]);
}

function decodeFloats(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}

/** A mesh for one embedded shape, in its body's frame. */
function shapeMesh(s, bodyIndex) {
  const mat = material(s.color, bodyIndex);
  let geom;
  let mesh;
  switch (s.type) {
    case 'box':
      geom = new THREE.BoxGeometry(s.size[0], s.size[1], s.size[2]);
      break;
    case 'sphere':
      geom = new THREE.SphereGeometry(s.radius, 24, 16);
      break;
    case 'cylinder':
      geom = new THREE.CylinderGeometry(s.radius, s.radius, s.length, 32);
      geom.rotateX(Math.PI / 2); // URDF cylinders lie along z, three.js's along y
      break;
    case 'capsule_z':
      geom = new THREE.CapsuleGeometry(s.radius, s.length, 8, 24);
      geom.rotateX(Math.PI / 2);
      break;
    case 'capsule': {
      // From `from` to `to` (body frame).
      const a = new THREE.Vector3(...s.from);
      const b = new THREE.Vector3(...s.to);
      const len = a.distanceTo(b);
      geom = new THREE.CapsuleGeometry(s.radius, len, 8, 24);
      mesh = new THREE.Mesh(geom, mat);
      mesh.position.copy(a).add(b).multiplyScalar(0.5);
      mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), b.clone().sub(a).normalize());
      return mesh;
    }
    case 'mesh': {
      geom = new THREE.BufferGeometry();
      geom.setAttribute('position', new THREE.BufferAttribute(decodeFloats(s.positions), 3));
      geom.computeVertexNormals();
      break;
    }
    default:
      throw new Error('unknown shape type ' + s.type);
  }
  mesh = new THREE.Mesh(geom, mat);
  if (s.pose) setPose(mesh, s.pose);
  return mesh;
}

/** A text label as a sprite. */
function label(text, color, size) {
  const c = document.createElement('canvas');
  c.width = 128;
  c.height = 64;
  const g = c.getContext('2d');
  g.font = 'bold 40px sans-serif';
  g.fillStyle = color;
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  g.fillText(text, 64, 32);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthTest: false }));
  sprite.scale.set(size, size / 2, 1);
  return sprite;
}

function frameAxes(size, name) {
  const g = new THREE.Group();
  const axes = new THREE.AxesHelper(size);
  // Drawn over the bodies, so a frame inside the base box stays visible.
  axes.material.depthTest = false;
  axes.material.transparent = true;
  axes.renderOrder = 10;
  g.add(axes);
  const l = label(name, '#dddddd', size * 0.45);
  l.position.set(size * 0.2, size * 0.2, size * 0.25);
  l.renderOrder = 11;
  g.add(l);
  return g;
}

const bodies = D.bodies.map((b, i) => {
  const g = new THREE.Group();
  g.name = b.name;
  for (const s of b.shapes) g.add(shapeMesh(s, i));
  scene.add(g);
  return g;
});
if (D.payload) {
  const p = D.payload;
  const m = new THREE.Mesh(
    new THREE.BoxGeometry(p.size[0], p.size[1], p.size[2]),
    new THREE.MeshStandardMaterial({ color: 0xb388ff, transparent: true, opacity: 0.45, depthWrite: false, roughness: 0.5 }),
  );
  setPose(m, p.pose);
  bodies[p.body].add(m);
}
const axesSize = extent * 0.3;
scene.add(frameAxes(axesSize, 'Σ_I'));
bodies[0].add(frameAxes(axesSize * 0.6, 'Σ_b'));

function polyline(flat, color, dashed) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(flat, 3));
  const mat = dashed
    ? new THREE.LineDashedMaterial({ color, dashSize: extent * 0.01, gapSize: extent * 0.008 })
    : new THREE.LineBasicMaterial({ color });
  const line = new THREE.Line(g, mat);
  if (dashed) line.computeLineDistances();
  scene.add(line);
  return line;
}
polyline(D.ee, 0xff9f1c, false);
if (D.desired_ee) polyline(D.desired_ee, 0x2ec4b6, true);
const eeMarker = new THREE.Mesh(
  new THREE.SphereGeometry(extent * 0.008, 16, 12),
  new THREE.MeshBasicMaterial({ color: 0xff9f1c }),
);
scene.add(eeMarker);

// The end effector where the applied torque peaks (the first panel, by convention the torques).
let peakFrame = -1;
if (D.panels.length > 0) {
  const p = D.panels[0];
  const w = p.labels.length;
  let best = -1;
  for (let k = 0; k < NF; k++) {
    for (let c = 0; c < w; c++) {
      const v = Math.abs(p.values[k * w + c]);
      if (v > best) { best = v; peakFrame = k; }
    }
  }
  const m = new THREE.Mesh(
    new THREE.SphereGeometry(extent * 0.011, 16, 12),
    new THREE.MeshBasicMaterial({ color: 0xe71d36 }),
  );
  m.position.set(...lerp3(D.ee, 3, 0, peakFrame, 0));
  scene.add(m);
}

// The legend lists only what is drawn.
document.getElementById('legend-desired').hidden = !D.desired_ee;
document.getElementById('legend-payload').hidden = !D.payload;
document.getElementById('legend-peak').hidden = peakFrame < 0;

const controls = new OrbitControls(camera, canvas);
const center = box.getCenter(new THREE.Vector3());
function resetView() {
  const d = extent * 1.6;
  camera.position.set(center.x + d * 0.8, center.y - d * 1.0, center.z + d * 0.6);
  camera.near = extent * 1e-3;
  camera.far = extent * 100;
  camera.updateProjectionMatrix();
  controls.target.copy(center);
  controls.update();
}
resetView();

// ---------------------------------------------------------------- panels

const COLORS = ['#4dabf7', '#ff922b', '#51cf66', '#f06595', '#fcc419', '#9775fa', '#20c997', '#ff6b6b', '#adb5bd'];
const panelsBox = document.getElementById('panels');
const panels = D.panels.map((p) => {
  const div = document.createElement('div');
  div.className = 'panel';
  const c = document.createElement('canvas');
  div.appendChild(c);
  panelsBox.appendChild(div);
  const w = p.labels.length;
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of p.values) { if (v < lo) lo = v; if (v > hi) hi = v; }
  if (!(hi > lo)) { lo -= 1; hi += 1; }
  const pad = 0.06 * (hi - lo);
  return { p, div, canvas: c, w, lo: lo - pad, hi: hi + pad, image: null };
});
const M = { l: 62, r: 12, t: 38, b: 22 };

/** Round tick values covering [lo, hi]: steps of 1, 2 or 5 times a power of ten. */
function ticks(lo, hi, count = 4) {
  const raw = (hi - lo) / count;
  const p = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw) || 10 * p;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
    out.push(Math.abs(v) < 1e-9 * step ? 0 : v);
  }
  return out;
}

function tToX(pn, t) {
  const W = pn.canvas.width / devicePixelRatio;
  return M.l + ((t - T0) / (T1 - T0 || 1)) * (W - M.l - M.r);
}
function xToT(pn, x) {
  const W = pn.canvas.width / devicePixelRatio;
  const f = (x - M.l) / (W - M.l - M.r);
  return T0 + Math.min(1, Math.max(0, f)) * (T1 - T0);
}

function fmt(v) {
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(2);
  return v.toPrecision(4).replace(/\.?0+$/, '');
}

/** Draws a panel's static part (axes, curves, title) into an offscreen image. */
function drawPanelImage(pn) {
  const dpr = devicePixelRatio || 1;
  const rect = pn.div.getBoundingClientRect();
  pn.canvas.width = Math.max(1, Math.round(rect.width * dpr));
  pn.canvas.height = Math.max(1, Math.round(rect.height * dpr));
  const off = document.createElement('canvas');
  off.width = pn.canvas.width;
  off.height = pn.canvas.height;
  const g = off.getContext('2d');
  g.scale(dpr, dpr);
  const W = rect.width;
  const H = rect.height;
  const y = (v) => M.t + (1 - (v - pn.lo) / (pn.hi - pn.lo)) * (H - M.t - M.b);
  g.fillStyle = '#181a1f';
  g.fillRect(0, 0, W, H);
  g.strokeStyle = '#33373e';
  g.fillStyle = '#9aa0a6';
  g.font = '11px sans-serif';
  g.lineWidth = 1;
  for (const v of ticks(pn.lo, pn.hi)) {
    const yy = Math.round(y(v)) + 0.5;
    g.beginPath(); g.moveTo(M.l, yy); g.lineTo(W - M.r, yy); g.stroke();
    g.textAlign = 'right'; g.textBaseline = 'middle';
    g.fillText(fmt(v), M.l - 4, yy);
  }
  const tt = ticks(T0, T1, 6);
  for (const [i, t] of tt.entries()) {
    const xx = Math.round(tToX(pn, t)) + 0.5;
    g.beginPath(); g.moveTo(xx, M.t); g.lineTo(xx, H - M.b); g.stroke();
    g.textAlign = 'center'; g.textBaseline = 'top';
    g.fillText(fmt(t) + (i === tt.length - 1 ? ' s' : ''), xx, H - M.b + 3);
  }
  if (pn.lo < 0 && pn.hi > 0) {
    g.strokeStyle = '#5a5f68';
    const yy = Math.round(y(0)) + 0.5;
    g.beginPath(); g.moveTo(M.l, yy); g.lineTo(W - M.r, yy); g.stroke();
  }
  for (let c = 0; c < pn.w; c++) {
    g.strokeStyle = COLORS[c % COLORS.length];
    g.lineWidth = 1.3;
    g.beginPath();
    for (let k = 0; k < NF; k++) {
      const xx = tToX(pn, T[k]);
      const yy = y(pn.p.values[k * pn.w + c]);
      if (k === 0) g.moveTo(xx, yy); else g.lineTo(xx, yy);
    }
    g.stroke();
  }
  g.fillStyle = '#e6e6e6';
  g.font = '12px sans-serif';
  g.textAlign = 'left';
  g.textBaseline = 'top';
  g.fillText(pn.p.title + ' (' + pn.p.unit + ')', M.l, 4);
  pn.image = off;
  pn.y = y;
}

function drawPanelCursor(pn, k, a) {
  const g = pn.canvas.getContext('2d');
  const dpr = devicePixelRatio || 1;
  g.setTransform(1, 0, 0, 1, 0, 0);
  g.drawImage(pn.image, 0, 0);
  g.scale(dpr, dpr);
  const W = pn.canvas.width / dpr;
  const H = pn.canvas.height / dpr;
  const x = Math.round(tToX(pn, time)) + 0.5;
  g.strokeStyle = '#ffffff';
  g.lineWidth = 1;
  g.beginPath(); g.moveTo(x, M.t); g.lineTo(x, H - M.b); g.stroke();
  // Current values, interpolated as the drawing is.
  g.font = '11px sans-serif';
  g.textBaseline = 'top';
  g.textAlign = 'left';
  let xl = M.l;
  for (let c = 0; c < pn.w; c++) {
    const i = k * pn.w + c;
    const v = a === 0 ? pn.p.values[i] : pn.p.values[i] + a * (pn.p.values[i + pn.w] - pn.p.values[i]);
    const s = pn.p.labels[c] + ' ' + fmt(v);
    const w = g.measureText(s).width;
    if (xl + w > W - M.r) break;
    g.fillStyle = COLORS[c % COLORS.length];
    g.fillText(s, xl, 20);
    xl += w + 10;
  }
}

for (const pn of panels) {
  pn.div.addEventListener('mousemove', (e) => {
    if (playing) return;
    const r = pn.div.getBoundingClientRect();
    setTime(xToT(pn, e.clientX - r.left));
  });
  pn.div.addEventListener('click', (e) => {
    pause();
    const r = pn.div.getBoundingClientRect();
    setTime(xToT(pn, e.clientX - r.left));
  });
}

// ---------------------------------------------------------------- playback

const slider = document.getElementById('slider');
const playBtn = document.getElementById('play');
const timeText = document.getElementById('time');
const speedSel = document.getElementById('speed');
slider.min = String(T0);
slider.max = String(T1);
const SPEEDS = [0.25, 0.5, 1, 2, 5, 10, 20, 50, 100];
let speed = SPEEDS.reduce((b, s) => (Math.abs(Math.log(s / ((T1 - T0) / 12))) < Math.abs(Math.log(b / ((T1 - T0) / 12))) ? s : b), 1);
for (const s of SPEEDS) {
  const o = document.createElement('option');
  o.value = String(s);
  o.textContent = s + '×';
  if (s === speed) o.selected = true;
  speedSel.appendChild(o);
}
speedSel.addEventListener('change', () => { speed = Number(speedSel.value); });
document.getElementById('reset-view').addEventListener('click', () => { resetView(); render(); });
document.getElementById('info').textContent =
  D.robot + ' · end effector `' + D.ee_frame + '` · ' + NF + ' frames of ' + D.source_samples + ' samples · '
  + (T1 - T0).toFixed(2) + ' s';

let time = T0;
let playing = false;
let last = null;
let current = [0, 0];

function apply() {
  current = locate(time);
  const [k, a] = current;
  for (let b = 0; b < NB; b++) setBodyPose(bodies[b], b, k, a);
  eeMarker.position.set(...lerp3(D.ee, 3, 0, k, a));
  slider.value = String(time);
  timeText.textContent = 't = ' + time.toFixed(2) + ' s / ' + (T1 - T0).toFixed(2) + ' s';
  for (const pn of panels) drawPanelCursor(pn, k, a);
}

function render() {
  renderer.render(scene, camera);
}

function setTime(t) {
  const v = Number(t);
  if (!Number.isFinite(v)) throw new TypeError('setTime: not a finite number: ' + t);
  time = Math.min(T1, Math.max(T0, v));
  apply();
  render();
}

function play() {
  if (time >= T1) time = T0;
  playing = true;
  last = null;
  playBtn.textContent = '❚❚ Pause';
}
function pause() {
  playing = false;
  playBtn.textContent = '▶ Play';
}
playBtn.addEventListener('click', () => (playing ? pause() : play()));
slider.addEventListener('input', () => { pause(); setTime(slider.value); });
controls.addEventListener('change', render);

function resize() {
  const r = canvas.parentElement.getBoundingClientRect();
  renderer.setSize(Math.max(1, r.width), Math.max(1, r.height), false);
  camera.aspect = r.width / Math.max(1, r.height);
  camera.updateProjectionMatrix();
  for (const pn of panels) drawPanelImage(pn);
  apply();
  render();
}
new ResizeObserver(resize).observe(canvas.parentElement);
new ResizeObserver(resize).observe(panelsBox);

function loop(now) {
  if (playing) {
    if (last !== null) {
      const t = time + ((now - last) / 1000) * speed;
      if (t >= T1) { time = T1; pause(); } else time = t;
      apply();
      render();
    }
    last = now;
  }
  requestAnimationFrame(loop);
}

// ---------------------------------------------------------------- the hook

const hook = window.ffsmViewer;
Object.assign(hook, {
  /** Length of the run (s), t_last - t_first. */
  duration: T1 - T0,
  /** Number of embedded frames. */
  frames: NF,
  /** Time of embedded frame i (s). */
  frameTime: (i) => T[i],
  /** Moves to time t (s, the run's time, clamped to its span) and redraws. */
  setTime,
  /** The current time (s). */
  time: () => time,
  /** The actual end-effector position [x, y, z] in Σ_I (m) at the current time. */
  eePosition: () => lerp3(D.ee, 3, 0, current[0], current[1]),
  /** The base origin [x, y, z] in Σ_I (m) at the current time. */
  basePosition: () => lerp3(D.body_poses, NB * 7, 0, current[0], current[1]),
  /** Starts and stops playback. */
  play,
  pause,
  /** Whether it is playing. */
  playing: () => playing,
});

resize();
requestAnimationFrame(loop);
requestAnimationFrame(() => start.resolve(hook));
