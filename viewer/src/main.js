// The browser replay of an itasc run (itasc view): the robot from the logged q (urdf-loader), the
// object and feature frames, the laser beams and spot paths, the true and estimated surfaces with
// their 2-sigma uncertainty, the features' health, a timeline and a plot of the estimates.
//
// World frame w = the robot's base link, z up. The page computes no kinematics but the robot's:
// every other pose comes from itasc (view_frames.csv, through the inlined data).
// window.itascView is the interface of the tests (test/browser.mjs).
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import URDFLoader from 'urdf-loader';
import { decodeViewData, frameAt, HEALTH, HEALTH_COLOURS, symmetric6, quad6, ellipse2 } from './data.js';
import { buildUi } from './ui.js';

const LINK_COLOUR = 0x8a9bb0, JOINT_COLOUR = 0x4a5a70;
const TRUE_COLOUR = 0x6a8f6a, EST_COLOUR = 0xe08a1e, GHOST_COLOUR = 0xe08a1e;
const BEAM_COLOUR = 0xff2020;

function poseMatrix(p, out = new THREE.Matrix4()) {
  // 12 numbers: R row by row, then p.
  return out.set(p[0], p[1], p[2], p[9], p[3], p[4], p[5], p[10], p[6], p[7], p[8], p[11], 0, 0, 0, 1);
}
const finite12 = (p) => p && Number.isFinite(p[0]) && Number.isFinite(p[9]);

function axes(size, opacity = 1) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute([0, 0, 0, size, 0, 0, 0, 0, 0, 0, size, 0, 0, 0, 0, 0, 0, size], 3));
  g.setAttribute('color', new THREE.Float32BufferAttribute([1, 0, 0, 1, 0, 0, 0, 0.7, 0, 0, 0.7, 0, 0, 0, 1, 0, 0, 1], 3));
  const m = new THREE.LineBasicMaterial({ vertexColors: true, transparent: opacity < 1, opacity, depthTest: false });
  const l = new THREE.LineSegments(g, m);
  l.renderOrder = 10;
  l.matrixAutoUpdate = false;
  return l;
}

// A capsule from a to b (link frame), for a link without a visual.
function capsule(a, b, radius, material) {
  const d = new THREE.Vector3().subVectors(b, a);
  const len = d.length();
  const geo = new THREE.CapsuleGeometry(radius, Math.max(len, 1e-6), 4, 12);
  const mesh = new THREE.Mesh(geo, material);
  mesh.position.copy(a).addScaledVector(d, 0.5);
  if (len > 1e-9) mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), d.clone().normalize());
  return mesh;
}

const timings = {};
const mark = (name) => { timings[name] = Math.round(performance.now()); };

function start() {
  mark('script');
  const el = document.getElementById('itasc-data');
  if (!el) throw new Error('view.html: no data element');
  const data = decodeViewData(el.textContent);
  const { scene: meta, frames, times } = data;
  const hasTruth = data.has('obj_true');
  mark('decoded');

  // --- renderer, camera, lights ---
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.setClearColor(0xf4f5f7);
  document.body.appendChild(renderer.domElement);
  // A lost WebGL context (a GPU process that restarts, a driver reset) is restored by the browser;
  // three.js re-creates its GPU state on restore, and the scene is drawn again at once.
  let contextLosses = 0;
  renderer.domElement.addEventListener('webglcontextlost', () => { ++contextLosses; });
  renderer.domElement.addEventListener('webglcontextrestored', () => render());
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(40, window.innerWidth / window.innerHeight, 0.01, 100);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(2, -3, 5);
  scene.add(sun);
  const grid = new THREE.GridHelper(4, 20, 0xb0b4ba, 0xd4d7db);
  grid.rotation.x = Math.PI / 2;  // the floor: the xy plane of w
  scene.add(grid);
  const worldAxes = axes(0.25);
  scene.add(worldAxes);

  const layers = {};
  const layer = (name) => { const g = new THREE.Group(); g.name = name; scene.add(g); layers[name] = g; return g; };

  // --- the robot (urdf-loader), base link = w ---
  const loader = new URDFLoader();
  loader.loadMeshCb = (path, manager, done) => done(null, new Error(`no meshes offline (${path})`));
  loader.fetchOptions = {};
  const robot = loader.parse(meta.robot.urdf);
  const robotLayer = layer('robot');
  const mount = new THREE.Group();
  mount.matrixAutoUpdate = false;
  mount.add(robot);
  robotLayer.add(mount);
  const linkMat = new THREE.MeshLambertMaterial({ color: LINK_COLOUR });
  const jointMat = new THREE.MeshLambertMaterial({ color: JOINT_COLOUR });
  // The URDF's colours (urdf-loader's Phong materials) as Lambert ones: one cheap shader for all.
  const mats = new Map();
  const lambert = (c) => {
    const hex = c ? c.getHex() : LINK_COLOUR;
    if (!mats.has(hex)) mats.set(hex, new THREE.MeshLambertMaterial({ color: hex }));
    return mats.get(hex);
  };
  for (const link of Object.values(robot.links)) {
    const visuals = link.children.filter((c) => c.isURDFVisual);
    let drawn = false;
    for (const v of visuals)
      v.traverse((o) => {
        if (o.isMesh) { o.material = lambert(o.material && o.material.color); drawn = true; }
      });
    if (drawn) continue;
    // No visual: a capsule from the link's origin to each child joint, a ball at the origin.
    const kids = link.children.filter((c) => c.isURDFJoint);
    for (const j of kids)
      if (j.position.length() > 1e-4) link.add(capsule(new THREE.Vector3(), j.position.clone(), 0.03, linkMat));
    link.add(new THREE.Mesh(new THREE.SphereGeometry(0.04, 16, 12), jointMat));
  }
  mark('robot');
  const baseLink = robot.links[meta.robot.base];
  if (!baseLink) throw new Error(`the URDF has no link '${meta.robot.base}'`);
  const jointNames = meta.robot.joints;
  for (const j of jointNames) if (!robot.joints[j]) throw new Error(`the URDF has no joint '${j}'`);

  function setRobot(i) {
    const q = data.at('q', i);
    for (let k = 0; k < jointNames.length; ++k) robot.joints[jointNames[k]].setJointValue(q[k]);
    mount.matrix.identity();
    mount.updateMatrixWorld(true);
    // Place the chain's base link at w (the URDF's root may lie below it).
    mount.matrix.copy(new THREE.Matrix4().copy(baseLink.matrixWorld).invert());
    mount.updateMatrixWorld(true);
  }

  // --- frames ---
  const objectLayer = layer('object frames');
  const featureLayer = layer('feature frames');
  const objAxes = meta.objects.map(() => { const a = axes(0.12); objectLayer.add(a); return a; });
  const featAxes = meta.features.map(() => { const a = [axes(0.07, 0.9), axes(0.07, 0.9)]; featureLayer.add(a[0], a[1]); return a; });
  const objIndex = Object.fromEntries(meta.objects.map((o, k) => [o.name, k]));

  // --- surfaces: one per laser feature's o1 ---
  const trueLayer = layer('true surfaces');
  const estLayer = layer('estimated surfaces');
  const ghostLayer = layer('2-sigma');
  const lasers = meta.features.map((f, k) => ({ f, k })).filter((x) => x.f.laser);
  const surfaces = [];
  const covObjects = meta.objects.filter((o) => o.covariance).map((o) => o.name);
  for (const { f, k } of lasers) {
    if (surfaces.some((s) => s.object === f.o1)) continue;
    const kind = f.type === 'laser_on_cylinder' ? 'cylinder' : f.type === 'laser_on_plane' ? 'plane' : null;
    if (!kind) continue;
    surfaces.push({ object: f.o1, o: objIndex[f.o1], kind, radius: f.radius, features: [k], cov: covObjects.indexOf(f.o1) });
  }
  // The patch: the spots' extent in the surface's frame (true if known, else estimated), with a margin.
  const tmpM = new THREE.Matrix4(), tmpV = new THREE.Vector3();
  for (const s of surfaces) {
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    for (let i = 0; i < frames; ++i) {
      const X = (hasTruth ? data.at('obj_true', i) : null) || data.at('obj', i);
      const p = X.subarray(12 * s.o, 12 * s.o + 12);
      if (!finite12(p)) continue;
      const inv = poseMatrix(p, tmpM).invert();
      for (const name of ['spot', 'dspot', 'f1']) {
        const v = data.at(name, i);
        if (!v) continue;
        for (let l = 0; l < lasers.length; ++l) {
          if (lasers[l].f.o1 !== s.object) continue;
          if (name === 'f1') { const o = 12 * lasers[l].k + 9; tmpV.set(v[o], v[o + 1], v[o + 2]); }  // the model's spot
          else tmpV.set(v[3 * l], v[3 * l + 1], v[3 * l + 2]);
          if (!Number.isFinite(tmpV.x)) continue;
          tmpV.applyMatrix4(inv);
          const u = s.kind === 'plane' ? [tmpV.x, tmpV.y] : [tmpV.x, Math.atan2(-tmpV.y, tmpV.z)];
          for (let c = 0; c < 2; ++c) { lo[c] = Math.min(lo[c], u[c]); hi[c] = Math.max(hi[c], u[c]); }
        }
      }
    }
    if (!Number.isFinite(lo[0])) { lo = [-0.2, -0.2]; hi = [0.2, 0.2]; }
    const m = 0.12;
    if (s.kind === 'plane') {
      s.x0 = lo[0] - m; s.x1 = hi[0] + m; s.y0 = lo[1] - m; s.y1 = hi[1] + m;
    } else {
      s.x0 = lo[0] - m; s.x1 = hi[0] + m;
    }
    const geo = s.kind === 'plane'
      ? new THREE.PlaneGeometry(s.x1 - s.x0, s.y1 - s.y0).translate((s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2, 0)
      : new THREE.CylinderGeometry(s.radius, s.radius, s.x1 - s.x0, 48, 1, true)
          .rotateZ(-Math.PI / 2).translate((s.x0 + s.x1) / 2, 0, 0);  // axis along x of o1
    const mk = (colour, opacity, wire) => {
      const mesh = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({
        color: colour, transparent: true, opacity, side: THREE.DoubleSide, depthWrite: false, wireframe: wire,
        forceSinglePass: true }));  // one pass, one shader program (fewer to compile for the first frame)
      mesh.matrixAutoUpdate = false;
      return mesh;
    };
    if (hasTruth) { s.trueMesh = mk(TRUE_COLOUR, 0.45, false); trueLayer.add(s.trueMesh); }
    s.estMesh = mk(EST_COLOUR, 0.28, false);
    s.estEdges = new THREE.LineSegments(new THREE.EdgesGeometry(geo, 30), new THREE.LineBasicMaterial({ color: EST_COLOUR }));
    s.estEdges.matrixAutoUpdate = false;
    estLayer.add(s.estMesh, s.estEdges);
    if (s.cov >= 0) {
      if (s.kind === 'plane') {
        // Two ghost patches at +-2 sigma of the normal offset, point by point.
        const N = 10;
        s.ghosts = [1, -1].map(() => {
          const g = new THREE.PlaneGeometry(1, 1, N, N);
          const mesh = new THREE.Mesh(g, new THREE.MeshBasicMaterial({ color: GHOST_COLOUR, transparent: true, opacity: 0.5, wireframe: true, depthWrite: false }));
          mesh.matrixAutoUpdate = false;
          ghostLayer.add(mesh);
          return mesh;
        });
        s.N = N;
      } else {
        // The 2-sigma ellipse of the axis' position, at three heights.
        s.rings = [s.x0, (s.x0 + s.x1) / 2, s.x1].map((x) => {
          const g = new THREE.BufferGeometry();
          g.setAttribute('position', new THREE.Float32BufferAttribute(new Float32Array(65 * 3), 3));
          const l = new THREE.Line(g, new THREE.LineBasicMaterial({ color: GHOST_COLOUR }));
          l.matrixAutoUpdate = false;
          l.userData.x = x;
          ghostLayer.add(l);
          return l;
        });
        const ag = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(s.x0, 0, 0), new THREE.Vector3(s.x1, 0, 0)]);
        s.axis = new THREE.Line(ag, new THREE.LineDashedMaterial({ color: EST_COLOUR, dashSize: 0.03, gapSize: 0.02 }));
        s.axis.computeLineDistances();
        s.axis.matrixAutoUpdate = false;
        estLayer.add(s.axis);
      }
    }
  }

  mark('surfaces');
  // --- beams, spots and their paths ---
  const beamLayer = layer('beams');
  const pathLayer = layer('paths');
  // A beam: a thin red cylinder from the laser to the spot (a 1-pixel line is lost under the axes).
  const unitCyl = new THREE.CylinderGeometry(1, 1, 1, 10, 1).translate(0, 0.5, 0);
  const laserBody = new THREE.CylinderGeometry(0.018, 0.018, 0.07, 20).rotateX(Math.PI / 2).translate(0, 0, -0.035);
  const bodyMat = new THREE.MeshLambertMaterial({ color: 0x7a1f1f });
  const beams = lasers.map(({ f }, l) => {
    const beam = new THREE.Mesh(unitCyl, new THREE.MeshBasicMaterial({ color: BEAM_COLOUR }));
    const body = new THREE.Mesh(laserBody, bodyMat);  // the laser: behind o2, along its beam (z)
    body.matrixAutoUpdate = false;
    const dot = new THREE.Mesh(new THREE.SphereGeometry(0.016, 16, 12), new THREE.MeshBasicMaterial({ color: HEALTH_COLOURS[0] }));
    beamLayer.add(body);
    beamLayer.add(beam, dot);
    const k = lasers[l].k;
    const path = (name, dashed) => {
      const pts = new Float32Array(frames * 3);
      const v = data.ch[name].values, w = data.ch[name].width;
      const off = name === 'f1' ? 12 * k + 9 : 3 * l;  // f1: the model's spot (a log without truth)
      for (let i = 0; i < frames; ++i) for (let c = 0; c < 3; ++c) pts[3 * i + c] = v[i * w + off + c];
      // A miss (NaN) would break the line: repeat the previous point there.
      for (let i = 0; i < frames; ++i)
        if (!Number.isFinite(pts[3 * i])) for (let c = 0; c < 3; ++c) pts[3 * i + c] = i > 0 ? pts[3 * i - 3 + c] : 0;
      const pg = new THREE.BufferGeometry();
      pg.setAttribute('position', new THREE.BufferAttribute(pts, 3));
      const mat = dashed ? new THREE.LineDashedMaterial({ color: 0x303030, dashSize: 0.01, gapSize: 0.008 })
                         : new THREE.LineBasicMaterial({ color: 0x1f5fbf });
      const line = new THREE.Line(pg, mat);
      if (dashed) line.computeLineDistances();
      line.frustumCulled = false;
      pathLayer.add(line);
      return line;
    };
    return { f, beam, body, dot, desired: data.has('dspot') ? path('dspot', true) : null,
             actual: path(data.has('spot') ? 'spot' : 'f1', false) };
  });

  // --- one frame ---
  let current = -1;
  const m4 = new THREE.Matrix4();
  const S = new Float64Array(36);
  function setFrame(i) {
    i = Math.max(0, Math.min(frames - 1, i | 0));
    current = i;
    setRobot(i);
    const obj = data.at('obj', i), objT = hasTruth ? data.at('obj_true', i) : null;
    meta.objects.forEach((o, k) => {
      const p = obj.subarray(12 * k, 12 * k + 12);
      objAxes[k].visible = finite12(p);
      if (finite12(p)) poseMatrix(p, objAxes[k].matrix);
      objAxes[k].matrixWorldNeedsUpdate = true;
    });
    const f1 = data.at('f1', i), f2 = data.at('f2', i);
    meta.features.forEach((f, k) => {
      for (const [a, src] of [[featAxes[k][0], f1], [featAxes[k][1], f2]]) {
        const p = src.subarray(12 * k, 12 * k + 12);
        a.visible = finite12(p);
        if (a.visible) poseMatrix(p, a.matrix);
      }
    });
    const cov = data.at('cov', i);
    for (const s of surfaces) {
      const pe = obj.subarray(12 * s.o, 12 * s.o + 12);
      poseMatrix(pe, s.estMesh.matrix);
      s.estEdges.matrix.copy(s.estMesh.matrix);
      if (s.trueMesh) {
        const pt = objT.subarray(12 * s.o, 12 * s.o + 12);
        s.trueMesh.visible = finite12(pt);
        if (s.trueMesh.visible) poseMatrix(pt, s.trueMesh.matrix);
      }
      if (s.cov < 0 || !cov) continue;
      const Su = symmetric6(cov.subarray(21 * s.cov, 21 * s.cov + 21));
      S.set(Su);
      if (s.kind === 'plane') {
        s.ghosts.forEach((g, side) => {
          const pos = g.geometry.attributes.position;
          // PlaneGeometry(1, 1, N, N): vertices row by row from (-0.5, +0.5); map onto the patch.
          for (let v = 0; v < pos.count; ++v) {
            const gx = pos.getX(v), gy = pos.getY(v);
            const x = s.x0 + (gx + 0.5) * (s.x1 - s.x0), y = s.y0 + (gy + 0.5) * (s.y1 - s.y0);
            // Normal offset of the point (x, y, 0) for a twist [v; w] of o1 in o1: v_z + w_x y - w_y x.
            const sn = Math.sqrt(Math.max(0, quad6(S, [0, 0, 1, y, -x, 0])));
            pos.setXYZ(v, gx, gy, (side === 0 ? 2 : -2) * sn);  // the scale below is 1 in z: metres
          }
          pos.needsUpdate = true;
          g.matrix.copy(s.estMesh.matrix).multiply(m4.makeTranslation(s.x0 + (s.x1 - s.x0) / 2, s.y0 + (s.y1 - s.y0) / 2, 0))
            .multiply(new THREE.Matrix4().makeScale(s.x1 - s.x0, s.y1 - s.y0, 1));
        });
      } else {
        for (const r of s.rings) {
          const x = r.userData.x;
          // Displacement of the axis point (x, 0, 0) across the axis: [v_y + x w_z, v_z - x w_y].
          const by = [0, 1, 0, 0, 0, x], bz = [0, 0, 1, 0, -x, 0];
          const e = ellipse2(quad6(S, by), quad6(S, by, bz), quad6(S, bz));
          const pos = r.geometry.attributes.position;
          for (let v = 0; v <= 64; ++v) {
            const a = (2 * Math.PI * v) / 64;
            const u1 = e.r1 * Math.cos(a), u2 = e.r2 * Math.sin(a);
            pos.setXYZ(v, x, u1 * Math.cos(e.angle) - u2 * Math.sin(e.angle), u1 * Math.sin(e.angle) + u2 * Math.cos(e.angle));
          }
          pos.needsUpdate = true;
          r.geometry.computeBoundingSphere();
          r.matrix.copy(s.estMesh.matrix);
        }
        s.axis.matrix.copy(s.estMesh.matrix);
      }
    }
    const spot = data.at('spot', i), health = data.at('health', i);
    beams.forEach((b, l) => {
      const k = meta.features.indexOf(b.f);
      const o2 = objIndex[b.f.o2];
      const src = (objT && finite12(objT.subarray(12 * o2, 12 * o2 + 12))) ? objT : obj;
      const p = src.subarray(12 * o2, 12 * o2 + 12);
      const from = new THREE.Vector3(p[9], p[10], p[11]);
      let to;
      if (spot) to = new THREE.Vector3(spot[3 * l], spot[3 * l + 1], spot[3 * l + 2]);
      else { const q = f1.subarray(12 * k, 12 * k + 12); to = new THREE.Vector3(q[9], q[10], q[11]); }  // no truth: the model's spot
      const hit = Number.isFinite(to.x);
      if (!hit) to = from.clone().add(new THREE.Vector3(p[2], p[5], p[8]).multiplyScalar(0.5));  // a miss: 0.5 m of the beam
      poseMatrix(p, b.body.matrix);
      const d = new THREE.Vector3().subVectors(to, from);
      b.beam.position.copy(from);
      b.beam.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), d.clone().normalize());
      b.beam.scale.set(0.0025, Math.max(d.length(), 1e-6), 0.0025);
      b.beam.material.color.set(hit ? BEAM_COLOUR : 0xf0b0b0);  // a miss: pale (opaque: no extra shader)
      b.dot.visible = hit;
      b.dot.position.copy(to);
      const h = health ? health[k] : 0;
      b.dot.material.color.set(HEALTH_COLOURS[h] || '#000');
      for (const line of [b.desired, b.actual]) if (line) line.geometry.setDrawRange(0, i + 1);
    });
    ui.update(i);
  }

  // --- camera: the robot's base, the surfaces and the lasers in view ---
  function frameCamera() {
    const box = new THREE.Box3();
    setFrame(0);
    scene.updateMatrixWorld(true);
    box.expandByObject(robotLayer);
    for (const s of surfaces) box.expandByObject(s.estMesh);
    const c = box.getCenter(new THREE.Vector3());
    const r = Math.max(0.5, box.getSize(new THREE.Vector3()).length() / 2);
    controls.target.copy(c);
    camera.position.set(c.x - 1.3 * r, c.y - 2.0 * r, c.z + 1.0 * r);
    camera.lookAt(c);
    controls.update();
  }

  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  const ui = buildUi({ data, meta, layers, hasTruth, times, frames, onSeek: (i) => { setFrame(i); render(); } });
  frameCamera();
  mark('ui');

  function render() {
    renderer.render(scene, camera);
  }
  window.addEventListener('resize', () => {
    camera.aspect = window.innerWidth / window.innerHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(window.innerWidth, window.innerHeight);
    render();
  });
  controls.addEventListener('change', render);

  // --- playback ---
  let last = performance.now();
  function tick(now) {
    const dt = (now - last) / 1000;
    last = now;
    if (ui.playing()) {
      let t = times[current] + dt * ui.speed();
      if (t >= times[frames - 1]) { t = times[frames - 1]; ui.pause(); }
      const i = frameAt(times, t);
      if (i !== current) setFrame(i);
      ui.setClock(t);
      render();
    }
    requestAnimationFrame(tick);
  }

  setFrame(0);
  render();
  mark('rendered');
  // The first frame is painted in the frame of the next animation-frame callback; the callback
  // after that one runs once it was produced: its time since the navigation started.
  let firstFrameMs = null;
  requestAnimationFrame(() => requestAnimationFrame((now) => {
    firstFrameMs = performance.now();
    mark('painted');
    last = now;
    requestAnimationFrame(tick);
  }));

  // --- the tests' interface ---
  const readPixels = () => {
    const gl = renderer.getContext();
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return { w, h, px };
  };
  window.itascView = {
    ready: true,
    timings,
    programs: () => renderer.info.programs.map((p) => p.cacheKey),
    frames,
    times: Array.from(times),
    hasTruth,
    healthSource: data.healthSource,
    get firstFrameMs() { return firstFrameMs; },
    surfaces: surfaces.map((s) => ({ object: s.object, kind: s.kind, truth: !!s.trueMesh, ghosts: s.cov >= 0 })),
    setTime(t) { setFrame(frameAt(times, t)); render(); return current; },
    setFrame(i) { setFrame(i); render(); return times[current]; },
    frame: () => current,
    /** X_W_L (base link = w) of every link of the chain, column-major 4 x 4, from urdf-loader. */
    linkPoses() {
      mount.updateMatrixWorld(true);
      const inv = new THREE.Matrix4().copy(baseLink.matrixWorld).invert();
      const out = {};
      for (const name of meta.robot.links) {
        const l = robot.links[name];
        if (l) out[name] = Array.from(new THREE.Matrix4().multiplyMatrices(inv, l.matrixWorld).elements);
      }
      return out;
    },
    /** Variance of the canvas' grey levels. */
    pixelVariance() {
      render();
      const { px } = readPixels();
      let s = 0, s2 = 0, n = px.length / 4;
      for (let k = 0; k < px.length; k += 4) { const g = (px[k] + px[k + 1] + px[k + 2]) / 3; s += g; s2 += g * g; }
      return s2 / n - (s / n) * (s / n);
    },
    /** The robot's pixels: a mask (1 where the robot is drawn alone), as a string of 0/1 per 4 x 4 block. */
    robotMask() {
      const vis = Object.values(layers).map((g) => g.visible);
      const gv = [grid.visible, worldAxes.visible];
      Object.values(layers).forEach((g) => { g.visible = g === robotLayer; });
      grid.visible = worldAxes.visible = false;
      renderer.setClearColor(0x000000);
      render();
      const { w, h, px } = readPixels();
      renderer.setClearColor(0xf4f5f7);
      Object.values(layers).forEach((g, k) => { g.visible = vis[k]; });
      [grid.visible, worldAxes.visible] = gv;
      render();
      let count = 0;
      const bits = [];
      for (let y = 0; y < h; y += 4) for (let x = 0; x < w; x += 4) {
        const k = 4 * (y * w + x);
        const on = px[k] + px[k + 1] + px[k + 2] > 30 ? 1 : 0;
        count += on;
        bits.push(on);
      }
      return { count, bits: bits.join('') };
    },
    get contextLosses() { return contextLosses; },
    contextLost: () => renderer.getContext().isContextLost(),
    /** Loses the WebGL context and lets the browser restore it (WEBGL_lose_context): resolves once
     *  the scene was drawn again, with the grey-level variance of the restored canvas. */
    loseAndRestoreContext() {
      return new Promise((resolve) => {
        const canvas = renderer.domElement;
        canvas.addEventListener('webglcontextlost', () => setTimeout(() => renderer.forceContextRestore(), 0), { once: true });
        canvas.addEventListener('webglcontextrestored', () => setTimeout(() => resolve(window.itascView.pixelVariance()), 0), { once: true });
        renderer.forceContextLoss();
      });
    },
    layers: Object.keys(layers),
    setLayer(name, on) { layers[name].visible = on; ui.syncLayers(); render(); },
  };
}

document.addEventListener('DOMContentLoaded', () => mark('domcontentloaded'));
window.addEventListener('load', () => mark('load'));
try {
  start();
  mark('started');
} catch (e) {
  document.body.innerHTML = `<pre style="color:#b00;font:14px monospace;padding:1em">itasc view: ${String(e && e.stack || e)}</pre>`;
  console.error('itasc view:', e);
  window.itascView = { ready: false, error: String(e) };
}
void HEALTH;
