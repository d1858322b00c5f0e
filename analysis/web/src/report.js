// The interactive report's page code: learning curves drawn with plotly.js (the global Plotly,
// inlined beside this bundle) and a three.js view of the stored grasp postures. The data come
// from the page's <script type="application/json" id="ilgm-data"> block, written by
// ilgm_analysis/interactive.py; its layout is described there.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

// A categorical palette (configurations are unordered levels, not a scale).
const PALETTE = ['#1b9e77', '#d95f02', '#7570b3', '#e7298a', '#66a61e', '#e6ab02', '#a6761d',
  '#666666', '#1f78b4', '#b2df8a', '#fb9a99', '#cab2d6'];
const colour = (i) => PALETTE[i % PALETTE.length];

function rgba(hex, alpha) {
  const v = parseInt(hex.slice(1), 16);
  return `rgba(${(v >> 16) & 255},${(v >> 8) & 255},${v & 255},${alpha})`;
}

// ---- learning curves ------------------------------------------------------------------------

// One figure: per configuration a band (range over seeds, no legend entry of its own) and a mean
// line; both share a legend group, so clicking the legend hides or shows the configuration.
function drawCurves(div, plot, configs) {
  const traces = [];
  plot.series.forEach((s, i) => {
    const c = colour(i);
    const label = configs[s.config].label;
    traces.push({
      x: s.x.concat(s.x.slice().reverse()), y: s.max.concat(s.min.slice().reverse()),
      type: 'scatter', mode: 'lines', fill: 'toself', fillcolor: rgba(c, 0.15),
      line: { width: 0 }, hoverinfo: 'skip', showlegend: false, legendgroup: s.config,
      meta: { kind: 'band', config: s.config },
    });
    traces.push({
      x: s.x, y: s.mean, type: 'scatter', mode: 'lines+markers', name: label,
      legendgroup: s.config, line: { color: c, width: 2 }, marker: { size: 4 },
      customdata: s.x.map((_, k) => [s.n[k], s.min[k], s.max[k]]),
      hovertemplate: `<b>${label.replace(/</g, '&lt;')}</b><br>${plot.x_label}: %{x}<br>` +
        `mean: %{y:.3f} (n = %{customdata[0]})<br>range over seeds: ` +
        `[%{customdata[1]:.3f}, %{customdata[2]:.3f}]<extra></extra>`,
      meta: { kind: 'mean', config: s.config },
    });
  });
  const layout = {
    title: { text: plot.title, font: { size: 15 } },
    xaxis: { title: { text: plot.x_label } },
    yaxis: { title: { text: plot.y_label }, range: plot.y_range || undefined },
    hovermode: 'closest', margin: { l: 60, r: 20, t: 40, b: 50 },
    legend: { orientation: 'h', y: -0.2 }, height: 420,
  };
  return Plotly.newPlot(div, traces, layout, { responsive: true, displaylogo: false });
}

// ---- grasp viewer ---------------------------------------------------------------------------

const Y_AXIS = new THREE.Vector3(0, 1, 0);

function capsule(a, b, radius, material) {
  const pa = new THREE.Vector3(...a);
  const pb = new THREE.Vector3(...b);
  const dir = pb.clone().sub(pa);
  const length = dir.length();
  const mesh = new THREE.Mesh(new THREE.CapsuleGeometry(radius, Math.max(length, 1e-6), 6, 12),
    material);
  mesh.position.copy(pa).add(pb).multiplyScalar(0.5);
  if (length > 0) mesh.quaternion.setFromUnitVectors(Y_AXIS, dir.normalize());
  return mesh;
}

// The object as its primitive. The stored rotation R_WO maps the object frame (cylinder axis
// along local z) to the world; three's cylinder has its axis along local y, hence the extra turn.
function objectMesh(o, material) {
  let geometry;
  let local = new THREE.Matrix4();
  if (o.shape === 'sphere') {
    geometry = new THREE.SphereGeometry(o.radius, 48, 24);
  } else if (o.shape === 'cylinder') {
    geometry = new THREE.CylinderGeometry(o.radius, o.radius, 2 * o.half_length, 48);
    local = new THREE.Matrix4().makeRotationX(Math.PI / 2);
  } else {
    const h = o.half_extents;
    geometry = new THREE.BoxGeometry(2 * h[0], 2 * h[1], 2 * h[2]);
  }
  const R = o.R_WO;
  const world = new THREE.Matrix4().set(
    R[0][0], R[0][1], R[0][2], o.centre[0],
    R[1][0], R[1][1], R[1][2], o.centre[1],
    R[2][0], R[2][1], R[2][2], o.centre[2],
    0, 0, 0, 1);
  const mesh = new THREE.Mesh(geometry, material);
  mesh.matrixAutoUpdate = false;
  mesh.matrix.copy(world.multiply(local));
  return mesh;
}

// The palm as a flat fan over its outline (wrist, thumb base, the four knuckles), both faces lit.
function palmMesh(outline, material) {
  const n = outline.length;
  const c = [0, 0, 0];
  outline.forEach((p) => { for (let k = 0; k < 3; k++) c[k] += p[k] / n; });
  const pos = [];
  for (let i = 0; i < n; i++) {
    pos.push(...c, ...outline[i], ...outline[(i + 1) % n]);
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  g.computeVertexNormals();
  return new THREE.Mesh(g, material);
}

class GraspViewer {
  constructor(container, info) {
    this.container = container;
    this.info = info;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setClearColor(0xffffff, 1);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(35, 1, 1, 100000);
    this.camera.up.set(0, 0, 1);  // the model's world frame has z up
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.55));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(1500, -1200, 2500);
    this.scene.add(sun);
    const fill = new THREE.DirectionalLight(0xffffff, 0.6);
    fill.position.set(-1500, 1500, -500);
    this.scene.add(fill);
    this.scene.add(new THREE.AxesHelper(200));  // at the shoulder: x forward, y left, z up
    this.group = new THREE.Group();
    this.scene.add(this.group);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    // Render on demand: an idle report costs no CPU.
    this.controls.addEventListener('change', () => this.render());
    this.materials = {
      arm: new THREE.MeshStandardMaterial({ color: 0xd9a57a, roughness: 0.7 }),
      thumb: new THREE.MeshStandardMaterial({ color: 0xc0504d, roughness: 0.6 }),
      finger: new THREE.MeshStandardMaterial({ color: 0xe0b08a, roughness: 0.6 }),
      palm: new THREE.MeshStandardMaterial({ color: 0xd09570, roughness: 0.7,
        side: THREE.DoubleSide }),
      object: new THREE.MeshStandardMaterial({ color: 0x4f81bd, roughness: 0.4,
        transparent: true, opacity: 0.55, depthWrite: false }),
    };
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  resize() {
    const w = this.container.clientWidth || 800;
    const h = this.container.clientHeight || 500;
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() { this.renderer.render(this.scene, this.camera); }

  show(grasp) {
    for (const child of this.group.children.slice()) {
      this.group.remove(child);
      child.geometry.dispose();
    }
    const names = this.info.segment_names;
    const seg = (name) => grasp.segments[names.indexOf(name)];
    const m = this.materials;
    names.forEach((name, i) => {
      const [a, b] = grasp.segments[i];
      const arm = name === 'upper_arm' || name === 'forearm';
      const r = arm ? grasp.arm_radius : grasp.phalanx_radius;
      const mat = arm ? m.arm : (name.startsWith('thumb') ? m.thumb : m.finger);
      this.group.add(capsule(a, b, r, mat));
    });
    const outline = [seg('forearm')[1], seg('thumb_metacarpal')[0], seg('index_proximal')[0],
      seg('middle_proximal')[0], seg('ring_proximal')[0], seg('little_proximal')[0]];
    this.group.add(palmMesh(outline, m.palm));
    this.group.add(objectMesh(grasp.object, m.object));
    this.grasp = grasp;
    this.frame('arm');
  }

  // Points the camera at the whole arm (shoulder to object) or at the hand and object alone.
  frame(what) {
    const g = this.grasp;
    const names = this.info.segment_names;
    const pts = [];
    g.segments.forEach((s, i) => {
      if (what === 'arm' || (names[i] !== 'upper_arm' && names[i] !== 'forearm')) pts.push(...s);
    });
    const box = new THREE.Box3().setFromPoints(pts.map((p) => new THREE.Vector3(...p)));
    box.expandByPoint(new THREE.Vector3(...g.object.centre));
    const centre = box.getCenter(new THREE.Vector3());
    const radius = box.getSize(new THREE.Vector3()).length() / 2 + 60;
    const dist = 0.85 * radius / Math.tan((this.camera.fov * Math.PI / 180) / 2);
    // From the front right and above, as the static grasp picture looks at it.
    const view = new THREE.Vector3(0.55, -0.75, 0.38).normalize();
    this.camera.position.copy(centre).addScaledVector(view, dist);
    this.camera.near = dist / 100;
    this.camera.far = dist * 100;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(centre);
    this.controls.update();
    this.render();
  }

  // Pixels of the canvas that differ from the white background (for the browser test).
  drawnPixels() {
    this.render();
    const src = this.renderer.domElement;
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(src, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i] < 250 || d[i + 1] < 250 || d[i + 2] < 250) n++;
    }
    return { drawn: n, total: c.width * c.height };
  }
}

function webglAvailable() {
  try {
    const c = document.createElement('canvas');
    return !!(c.getContext('webgl2') || c.getContext('webgl'));
  } catch (e) {
    return false;
  }
}

function graspLabel(g, configs) {
  const E = g.E === null ? 'E not computed' : `E = ${g.E.toFixed(3)}`;
  return `${configs[g.config].label} · run ${g.key} · sample ${g.sample} · ${g.grasp_type} · ${E}`;
}

function setupViewer(data) {
  const box = document.getElementById('grasp-view');
  const select = document.getElementById('grasp-select');
  const caption = document.getElementById('grasp-caption');
  if (!data.grasps.length) {
    box.textContent = 'No run holds a stored posture (no successful grasp was recorded).';
    box.className = 'message';
    return null;
  }
  if (!webglAvailable()) {
    box.textContent = 'This browser offers no WebGL, so the 3D view cannot be drawn; the ' +
      'static grasp picture is in report.html.';
    box.className = 'message';
    return null;
  }
  let viewer;
  try {
    viewer = new GraspViewer(box, data.viewer);
  } catch (e) {  // e.g. a WebGL context that cannot be made on this machine
    box.textContent = `The 3D view cannot be drawn here (${e.message}); the static grasp ` +
      'picture is in report.html.';
    box.className = 'message';
    return null;
  }
  data.grasps.forEach((g, i) => {
    const o = document.createElement('option');
    o.value = String(i);
    o.textContent = graspLabel(g, data.configs);
    select.appendChild(o);
  });
  const show = () => {
    const g = data.grasps[Number(select.value)];
    viewer.show(g);
    caption.textContent = `${g.object.describe}; object at (${g.object.centre.map(
      (v) => v.toFixed(0)).join(', ')}) mu from the shoulder.`;
  };
  select.addEventListener('change', show);
  document.getElementById('view-arm').addEventListener('click', () => viewer.frame('arm'));
  document.getElementById('view-hand').addEventListener('click', () => viewer.frame('hand'));
  show();
  return viewer;
}

async function main() {
  const state = { ready: false, plots: [], viewer: null };
  window.ilgmReport = state;
  const data = JSON.parse(document.getElementById('ilgm-data').textContent);
  state.configs = Object.keys(data.configs).length;
  const holder = document.getElementById('curves');
  for (const plot of data.curves) {
    const div = document.createElement('div');
    div.className = 'plot';
    div.id = `curve-${plot.id}`;
    holder.appendChild(div);
    if (!plot.series.length) {
      div.textContent = `${plot.title}: no data in these results.`;
      div.className = 'message';
      continue;
    }
    await drawCurves(div, plot, data.configs);
    state.plots.push(div.id);
  }
  state.viewer = setupViewer(data);
  state.ready = true;
}

main();
