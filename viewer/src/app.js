// The Inhabit viewer: the page's embedded .glb (scene + skinned body + animation) and overlay
// layers (navmeshes, path, waypoints, trajectory, goal bodies), an orbit camera and playback
// controls. Bundled with three.js at build time; the page fetches nothing.
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('inhabit-data').textContent);
// `clock()` is the animation time (it loops); `played` the animation seconds advanced in total.
const hook = { ready: false, error: null, clock: () => 0, played: 0, duration: 0, playing: false, frames: data.frames,
  live: data.live ? { received: 0, status: 'connecting', done: false } : null };
window.inhabitViewer = hook;

function fail(message) {
  hook.error = message;
  document.getElementById('status').textContent = message;
}

const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf2f1ee);
const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 200);
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = true;
scene.add(new THREE.HemisphereLight(0xffffff, 0x8d7c6a, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(4, 10, 6);
scene.add(sun);

// Our coordinates are z up; three.js is y up: the same turn as the .glb's root node.
const world = new THREE.Group();
world.rotation.x = -Math.PI / 2;
scene.add(world);

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);

const layers = {};
function layer(name, object) {
  layers[name] = object;
  world.add(object);
  const box = document.getElementById('layer-' + name);
  if (box) {
    object.visible = box.checked;
    box.addEventListener('change', () => { object.visible = box.checked; });
  }
}

function navmesh(mesh, colour, z) {
  if (!mesh || !mesh.t.length) return new THREE.Group();
  const g = new THREE.BufferGeometry();
  const pos = new Float32Array(mesh.v.length / 2 * 3);
  for (let i = 0; i < mesh.v.length / 2; ++i) {
    pos[3 * i] = mesh.v[2 * i]; pos[3 * i + 1] = mesh.v[2 * i + 1]; pos[3 * i + 2] = z;
  }
  g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  g.setIndex(mesh.t);
  const group = new THREE.Group();
  group.add(new THREE.Mesh(g, new THREE.MeshBasicMaterial({ color: colour, transparent: true, opacity: 0.28, side: THREE.DoubleSide, depthWrite: false })));
  group.add(new THREE.LineSegments(new THREE.WireframeGeometry(g), new THREE.LineBasicMaterial({ color: colour, transparent: true, opacity: 0.6 })));
  return group;
}

function polyline(points, colour, z) {
  const g = new THREE.BufferGeometry().setFromPoints(points.map(p => new THREE.Vector3(p[0], p[1], p.length > 2 && z === null ? p[2] : z)));
  return new THREE.Line(g, new THREE.LineBasicMaterial({ color: colour }));
}

const L = data.layers || {};
layer('loose', navmesh(L.loose, 0x2f7d4a, 0.004));
layer('tight', navmesh(L.tight, 0x6fb3d2, 0.002));
const pathGroup = new THREE.Group();
if (L.path && L.path.length > 1) pathGroup.add(polyline(L.path, 0xd9480f, 0.03));
for (const w of L.waypoints || []) {
  const s = new THREE.Mesh(new THREE.SphereGeometry(0.05, 12, 8), new THREE.MeshBasicMaterial({ color: 0xd9480f }));
  s.position.set(w[0], w[1], 0.05);
  pathGroup.add(s);
}
layer('path', pathGroup);
// The pelvis trajectory on the floor, where it reads against the navmesh and the path.
layer('trajectory', L.trajectory && L.trajectory.length > 1 ? polyline(L.trajectory, 0x7048e8, 0.035) : new THREE.Group());
const goals = new THREE.Group();
for (const g of L.goals || []) { // goal bodies: markers of where a body ends a task
  const m = new THREE.Mesh(new THREE.SphereGeometry(0.06, 12, 8), new THREE.MeshBasicMaterial({ color: 0x0b7285 }));
  m.position.set(g[0], g[1], g[2]);
  goals.add(m);
}
layer('goals', goals);

// The .glb: base64 in the page, parsed in memory.
let mixer = null, action = null;
const bytes = Uint8Array.from(atob(data.glb), c => c.charCodeAt(0));
new GLTFLoader().parse(bytes.buffer, '', gltf => {
  scene.add(gltf.scene);
  gltf.scene.traverse(o => {
    if (o.isMesh) o.frustumCulled = false; // skinned bounds do not follow the animation
  });
  const sceneBox = document.getElementById('layer-scene');
  if (sceneBox) {
    sceneBox.addEventListener('change', () => gltf.scene.traverse(o => {
      if (o.isMesh && !o.isSkinnedMesh) o.visible = sceneBox.checked;
    }));
  }
  // Frame the room: the camera looks at the centre of everything from above and behind.
  const box = new THREE.Box3().setFromObject(gltf.scene);
  const centre = box.getCenter(new THREE.Vector3()), size = box.getSize(new THREE.Vector3());
  const r = Math.max(size.x, size.z, 2);
  camera.position.set(centre.x + 0.2 * r, centre.y + 1.1 * r, centre.z + 0.9 * r);
  controls.target.copy(centre);
  controls.update();
  if (data.live) {
    startLive(gltf.scene);
  } else if (gltf.animations.length) {
    mixer = new THREE.AnimationMixer(gltf.scene);
    action = mixer.clipAction(gltf.animations[0]);
    action.play();
    hook.duration = gltf.animations[0].duration;
    hook.playing = true;
    scrub.max = String(hook.duration);
  }
  if (!data.live) hook.clock = () => (action ? action.time : 0);
  hook.ready = true;
  document.getElementById('status').textContent = data.title;
}, err => fail('could not read the motion: ' + (err && err.message ? err.message : err)));

// Live: frames come from the bridge (inhabit-view --live) while the server synthesizes them; the
// body plays them at their frame rate, never ahead of what has arrived.
const live = { frames: [], head: 0, joints: null, trail: null };
function startLive(root) {
  live.joints = data.joints.map(name => root.getObjectByName(name));
  const trailGeometry = new THREE.BufferGeometry();
  trailGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * 200000), 3));
  trailGeometry.setDrawRange(0, 0);
  live.trail = new THREE.Line(trailGeometry, new THREE.LineBasicMaterial({ color: 0x7048e8 }));
  world.add(live.trail);
  hook.playing = true;
  hook.clock = () => live.head / data.fps;
  const poll = async () => {
    try {
      const r = await fetch(`${data.live}?from=${live.frames.length}`);
      const j = await r.json();
      if (j.reset) live.frames.length = 0; // the bridge started over (a replay)
      const pos = live.trail.geometry.attributes.position;
      for (const f of j.frames) {
        if (live.frames.length < 200000) pos.setXYZ(live.frames.length, f.r[0], f.r[1], 0.035);
        live.frames.push(f);
      }
      pos.needsUpdate = true;
      live.trail.geometry.setDrawRange(0, live.frames.length);
      hook.live.received = live.frames.length;
      hook.live.status = j.status;
      hook.live.done = j.done;
      hook.duration = Math.max(0, live.frames.length - 1) / data.fps;
      scrub.max = String(hook.duration);
      document.getElementById('status').textContent = `${data.title} — live: ${j.status}`;
    } catch (e) {
      hook.live.status = 'bridge unreachable: ' + e.message;
    }
    setTimeout(poll, hook.live.done ? 1000 : 100);
  };
  poll();
}
function showLive(i) {
  const f = live.frames[i];
  if (!f) return;
  live.joints.forEach((node, j) => { if (node) node.quaternion.set(f.q[4 * j + 1], f.q[4 * j + 2], f.q[4 * j + 3], f.q[4 * j]); });
  if (live.joints[0]) live.joints[0].position.set(f.r[0], f.r[1], f.r[2]);
}

// Controls: play/pause, scrub, speed.
const play = document.getElementById('play');
const scrub = document.getElementById('scrub');
const speed = document.getElementById('speed');
const time = document.getElementById('time');
play.addEventListener('click', () => {
  hook.playing = !hook.playing;
  play.textContent = hook.playing ? 'Pause' : 'Play';
});
scrub.addEventListener('input', () => {
  if (action) { action.time = parseFloat(scrub.value); mixer.update(0); }
  if (data.live) live.head = Math.min(parseFloat(scrub.value) * data.fps, Math.max(0, live.frames.length - 1));
});
window.addEventListener('keydown', e => { if (e.code === 'Space') { play.click(); e.preventDefault(); } });

const clock = new THREE.Clock();
function frame() {
  requestAnimationFrame(frame);
  const dt = clock.getDelta();
  if (mixer && hook.playing) {
    mixer.update(dt * parseFloat(speed.value));
    hook.played += dt * parseFloat(speed.value);
    scrub.value = String(action.time);
  }
  if (action) time.textContent = `${action.time.toFixed(2)} / ${hook.duration.toFixed(2)} s  (frame ${Math.round(action.time * data.fps)} of ${data.frames})`;
  if (data.live && live.frames.length) {
    if (hook.playing) {
      const before = live.head;
      live.head = Math.min(live.head + dt * data.fps * parseFloat(speed.value), live.frames.length - 1);
      hook.played += (live.head - before) / data.fps;
      scrub.value = String(live.head / data.fps);
    }
    showLive(Math.floor(live.head));
    time.textContent = `${(live.head / data.fps).toFixed(2)} / ${hook.duration.toFixed(2)} s  (frame ${Math.floor(live.head)} of ${live.frames.length} received)`;
  }
  controls.update();
  renderer.render(scene, camera);
}
resize();
frame();
