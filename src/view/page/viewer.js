// The roctomap map page: panels of semantic maps drawn with three.js from the
// binary cell arrays embedded in this file (layout in src/view/cell_encoding.hpp).
// One renderer, one camera shared by every panel (linked views), each panel
// drawn into its own viewport.
const t0 = performance.now();
const text = (id) => document.getElementById(id).textContent;
const blobUrl = (src) => URL.createObjectURL(new Blob([src], { type: 'text/javascript' }));
// three.js is inlined as text and imported from a blob URL: an ES module file
// next to the page would be blocked by the browser on file:// URLs.
const threeUrl = blobUrl(text('three-src'));
const THREE = await import(threeUrl);
const { OrbitControls } = await import(blobUrl(text('orbit-src').replace("from 'three'", `from '${threeUrl}'`)));

const meta = JSON.parse(text('roctomap-meta'));
const res = meta.resolution;
const classes = meta.classes;  // [{name, colour: [r, g, b]}], the last is "do not care"
const kKeyOffset = 32768;      // OctoMap's tree_max_val: centre = (key - 32768 + 0.5) * resolution

function bytesOf(id) {
  const s = text(id);
  if (Uint8Array.fromBase64) return Uint8Array.fromBase64(s);
  const bin = atob(s);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) out[i] = bin.charCodeAt(i);
  return out;
}

// The cells of one day of one panel: struct-of-arrays views into the blob.
function decodeCells(day) {
  const n = day.cells;
  const bytes = n > 0 ? bytesOf(day.blob) : new Uint8Array(0);
  if (bytes.length !== 24 * n) throw new Error(`day ${day.name}: ${bytes.length} bytes for ${n} cells`);
  const b = bytes.buffer;
  return {
    n,
    observations: new Uint32Array(b, 0, n),
    lastFrame: new Uint32Array(b, 4 * n, n),
    lastTime: new Float32Array(b, 8 * n, n),
    keys: new Uint16Array(b, 12 * n, 3 * n),
    probs: new Uint8Array(b, 18 * n, 4 * n),
    label: new Uint8Array(b, 22 * n, n),
    occupancy: new Uint8Array(b, 23 * n, n),
  };
}

// Colour ramp for one class's probability (viridis, five stops).
const ramp = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
function rampColour(p, out, o) {
  const x = Math.min(Math.max(p, 0), 1) * (ramp.length - 1);
  const i = Math.min(Math.floor(x), ramp.length - 2), f = x - i;
  for (let k = 0; k < 3; ++k) out[o + k] = (ramp[i][k] + f * (ramp[i + 1][k] - ramp[i][k])) / 255;
}

const canvas = document.getElementById('canvas');
const views = document.getElementById('views');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setClearColor(0xffffff, 1);
renderer.setScissorTest(true);
const camera = new THREE.PerspectiveCamera(45, 1, 0.1, 5000);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, canvas);

const state = { day: 0, mode: 'class', hidden: new Set(), showPath: true };
const panels = meta.panels.map((p) => ({ meta: p, scene: new THREE.Scene(), days: [], rect: null }));
const pointSize = { base: 1 };

// Per class one THREE.Points of its cells, so that a class is hidden by
// switching its object off; `index` maps a point back to its cell.
function buildDay(panel, d) {
  if (panel.days[d]) return panel.days[d];
  const day = panel.meta.days[d];
  const cells = decodeCells(day);
  const counts = new Array(classes.length).fill(0);
  for (let i = 0; i < cells.n; ++i) counts[cells.label[i]]++;
  const group = new THREE.Group();
  const perClass = counts.map((count, k) => {
    const pos = new Float32Array(3 * count), index = new Uint32Array(count);
    return { k, count, pos, index, fill: 0 };
  });
  // Each class's cells in a shuffled order, so that the first k points are an
  // even sample of the class: while the camera moves a large map is drawn
  // from such a sample (see render).
  for (let i = 0; i < cells.n; ++i) {
    const c = perClass[cells.label[i]];
    c.index[c.fill++] = i;
  }
  let seed = 12345;
  const random = () => ((seed = (Math.imul(seed, 1103515245) + 12345) >>> 0) / 4294967296);
  for (const c of perClass) {
    for (let j = c.count - 1; j > 0; --j) {
      const r = Math.floor(random() * (j + 1)), t = c.index[j];
      c.index[j] = c.index[r];
      c.index[r] = t;
    }
    for (let j = 0; j < c.count; ++j)
      for (let a = 0; a < 3; ++a) c.pos[3 * j + a] = (cells.keys[3 * c.index[j] + a] - kKeyOffset + 0.5) * res;
  }
  const objects = perClass.map((c) => {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(c.pos, 3));
    geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(3 * c.count), 3));
    const material = new THREE.PointsMaterial({ size: pointSize.base, sizeAttenuation: true, vertexColors: true });
    const points = new THREE.Points(geometry, material);
    points.userData = { k: c.k, index: c.index };
    group.add(points);
    return points;
  });
  let path = null;
  if (day.path_points > 1) {
    const p = bytesOf(day.path_blob);
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(p.buffer, 0, 3 * day.path_points), 3));
    path = new THREE.Line(geometry, new THREE.LineBasicMaterial({ color: 0xff8c00 }));
    group.add(path);
  }
  // The camera frames the cells (the path may run far beyond the map).
  const box = new THREE.Box3();
  for (const o of objects) if (o.geometry.getAttribute('position').count) box.expandByObject(o);
  if (box.isEmpty() && path) box.setFromObject(path);
  const built = { cells, objects, path, group, box };
  panel.days[d] = built;
  colourDay(built);
  return built;
}

function colourDay(built) {
  const { cells } = built;
  const k = state.mode === 'class' ? -1 : Number(state.mode);
  for (const points of built.objects) {
    const colours = points.geometry.getAttribute('color');
    const col = colours.array, idx = points.userData.index;
    const base = classes[points.userData.k].colour.map((v) => v / 255);
    const linear = new THREE.Color();
    for (let j = 0; j < idx.length; ++j) {
      if (k < 0) { col[3 * j] = base[0]; col[3 * j + 1] = base[1]; col[3 * j + 2] = base[2]; }
      else rampColour(cells.probs[4 * idx[j] + k] / 255, col, 3 * j);
      linear.setRGB(col[3 * j], col[3 * j + 1], col[3 * j + 2], THREE.SRGBColorSpace);
      col[3 * j] = linear.r; col[3 * j + 1] = linear.g; col[3 * j + 2] = linear.b;
    }
    colours.needsUpdate = true;
  }
}

function applyVisibility(built) {
  for (const points of built.objects) points.visible = !state.hidden.has(points.userData.k);
  if (built.path) built.path.visible = state.showPath;
}

function currentDay(panel) {
  return buildDay(panel, Math.min(state.day, panel.meta.days.length - 1));
}

function showDay() {
  for (const panel of panels) {
    panel.scene.clear();
    const built = currentDay(panel);
    applyVisibility(built);
    panel.scene.add(built.group);
  }
  const names = [...new Set(panels.map((p) => p.meta.days[Math.min(state.day, p.meta.days.length - 1)].name))];
  document.getElementById('day-name').textContent = names.join(', ');
  render();
}

// Panels in a grid: up to three in a row, four as two by two.
function layout(draw = true) {
  if (document.body.classList.contains('viewer')) {
    views.style.top = `${document.getElementById('top').getBoundingClientRect().height}px`;
  }
  const w = views.clientWidth, h = views.clientHeight, n = panels.length;
  const cols = n <= 3 ? n : Math.ceil(n / 2), rows = Math.ceil(n / cols);
  renderer.setSize(w, h, false);
  const pw = w / cols, ph = h / rows;
  camera.aspect = pw / ph;
  camera.updateProjectionMatrix();
  // PointsMaterial scales by half the canvas height, not the viewport's:
  // a point is one cell wide (more: a cube seen aslant is up to sqrt(3) cells across).
  pointSize.base = (1.5 * res * (ph / h)) / Math.tan(THREE.MathUtils.degToRad(camera.fov / 2));
  document.querySelectorAll('.panel-title, .panel-frame').forEach((e) => e.remove());
  panels.forEach((panel, i) => {
    const x = (i % cols) * pw, y = Math.floor(i / cols) * ph;
    panel.rect = { x, y, w: pw, h: ph };
    for (const built of panel.days) if (built) for (const o of built.objects) o.material.size = pointSize.base;
    const frame = document.createElement('div');
    frame.className = 'panel-frame';
    Object.assign(frame.style, { left: `${x}px`, top: `${y}px`, width: `${pw}px`, height: `${ph}px` });
    const title = document.createElement('div');
    title.className = 'panel-title';
    title.textContent = panel.meta.title;
    Object.assign(title.style, { left: `${x + 4}px`, top: `${y + 4}px` });
    views.append(frame, title);
  });
  if (draw) render();
}

let frames = 0;
// Level of detail: a frame while the camera moves draws at most
// `movingPoints` points (an even sample of every class, by the shuffled
// order), sized from the time of a full frame so that moving stays near
// 30 ms a frame; when the camera stops the full map is drawn.
const lod = { moving: false, movingPoints: Infinity, fullMs: 0 };
function drawn(built, fraction) {
  for (const o of built.objects) {
    const n = o.geometry.getAttribute('position').count;
    o.geometry.setDrawRange(0, fraction >= 1 ? n : Math.ceil(n * fraction));
  }
}
function render() {
  const h = views.clientHeight;
  const total = panels.reduce((s, p) => s + currentDay(p).cells.n, 0);
  const fraction = lod.moving ? Math.min(1, lod.movingPoints / Math.max(total, 1)) : 1;
  for (const panel of panels) {
    const r = panel.rect;
    if (!r) continue;
    drawn(currentDay(panel), fraction);
    renderer.setViewport(r.x, h - r.y - r.h, r.w, r.h);
    renderer.setScissor(r.x, h - r.y - r.h, r.w, r.h);
    renderer.render(panel.scene, camera);
  }
  ++frames;
}
// The time of one full frame, waiting for the GPU (one read of a pixel).
function timeFullFrame() {
  const gl = renderer.getContext(), px = new Uint8Array(4);
  const t = performance.now();
  render();
  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
  lod.fullMs = performance.now() - t;
  const total = panels.reduce((s, p) => s + currentDay(p).cells.n, 0);
  lod.movingPoints = lod.fullMs > 30 ? Math.max(20000, Math.floor((total * 30) / lod.fullMs)) : Infinity;
}

function fitCamera() {
  const box = new THREE.Box3();
  for (const panel of panels) box.union(currentDay(panel).box);
  if (box.isEmpty()) box.set(new THREE.Vector3(-10, -10, 0), new THREE.Vector3(10, 10, 2));
  const centre = box.getCenter(new THREE.Vector3());
  const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 2 * res);
  const dist = radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2));
  controls.target.copy(centre);
  camera.position.set(centre.x + 0.45 * dist, centre.y - 0.6 * dist, centre.z + 0.65 * dist);
  camera.near = dist / 1000;
  camera.far = dist * 10;
  camera.updateProjectionMatrix();
  controls.update();
}

// Controls: colour mode, one toggle per class, day slider, path.
function buildControls() {
  document.getElementById('title').textContent = meta.title;
  const mode = document.getElementById('colour-mode');
  mode.add(new Option('by class', 'class'));
  classes.slice(0, 4).forEach((c, k) => mode.add(new Option(`P(${c.name})`, String(k))));
  mode.addEventListener('change', () => {
    state.mode = mode.value;
    for (const panel of panels) for (const built of panel.days) if (built) colourDay(built);
    document.getElementById('legend').innerHTML = state.mode === 'class' ? ''
      : '0 <span class="ramp" style="background: linear-gradient(to right, ' +
        ramp.map((c) => `rgb(${c.join(',')})`).join(', ') + ')"></span> 1';
    render();
  });
  const toggles = document.getElementById('class-toggles');
  classes.forEach((c, k) => {
    const label = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = true;
    box.id = `class-${k}`;
    box.dataset.className = c.name;
    box.addEventListener('change', () => {
      if (box.checked) state.hidden.delete(k); else state.hidden.add(k);
      for (const panel of panels) applyVisibility(currentDay(panel));
      render();
    });
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = `rgb(${c.colour.join(',')})`;
    label.append(box, swatch, c.name);
    toggles.append(label, ' ');
  });
  const days = Math.max(...panels.map((p) => p.meta.days.length));
  const slider = document.getElementById('day');
  if (days > 1) {
    document.getElementById('day-control').hidden = false;
    slider.max = String(days - 1);
    slider.addEventListener('input', () => { state.day = Number(slider.value); showDay(); });
  }
  const path = document.getElementById('show-path');
  if (!panels.some((p) => p.meta.days.some((d) => d.path_points > 1))) path.parentElement.hidden = true;
  path.addEventListener('change', () => {
    state.showPath = path.checked;
    for (const panel of panels) applyVisibility(currentDay(panel));
    render();
  });
}

// A click (not a drag) on a cell shows what the map holds for it.
const raycaster = new THREE.Raycaster();
const marker = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(res, res, res)),
                                      new THREE.LineBasicMaterial({ color: 0x000000 }));
function panelAt(x, y) {
  return panels.find((p) => p.rect && x >= p.rect.x && x < p.rect.x + p.rect.w && y >= p.rect.y && y < p.rect.y + p.rect.h);
}
function pick(clientX, clientY) {
  const bounds = canvas.getBoundingClientRect();
  const x = clientX - bounds.left, y = clientY - bounds.top;
  const panel = panelAt(x, y);
  if (!panel) return null;
  const r = panel.rect;
  raycaster.setFromCamera(new THREE.Vector2(((x - r.x) / r.w) * 2 - 1, -((y - r.y) / r.h) * 2 + 1), camera);
  raycaster.params.Points.threshold = 0.5 * res;
  const built = currentDay(panel);
  const hits = raycaster.intersectObjects(built.objects.filter((o) => o.visible), false);
  if (!hits.length) return null;
  const hit = hits[0];
  return { panel, built, cell: hit.object.userData.index[hit.index] };
}
function describe(p) {
  const { cells } = p.built;
  const i = p.cell, day = p.panel.meta.days[Math.min(state.day, p.panel.meta.days.length - 1)];
  const centre = [0, 1, 2].map((a) => (cells.keys[3 * i + a] - kKeyOffset + 0.5) * res);
  const lines = [`${p.panel.meta.title}, day ${day.name}`,
                 `cell     (${centre.map((v) => v.toFixed(2)).join(', ')}) m`,
                 `label    ${classes[cells.label[i]].name}`];
  if (p.panel.meta.kind === 'ground_truth') {
    lines.push(`points   ${cells.observations[i]}`);
  } else {
    classes.slice(0, 4).forEach((c, k) => lines.push(`P(${c.name})`.padEnd(16) + `${(100 * cells.probs[4 * i + k] / 255).toFixed(1)} %`));
    lines.push(`occupancy      ${(cells.occupancy[i] / 255).toFixed(2)}`);
    lines.push(`observations   ${cells.observations[i]}`);
    const t = cells.lastTime[i];
    lines.push(`last seen      ${Number.isNaN(t) ? '-' : (day.time_base + t).toFixed(1) + ' s'}` +
               (cells.lastFrame[i] === 0xffffffff ? '' : `, frame ${cells.lastFrame[i]}`));
  }
  return lines.join('\n');
}
let down = null;
canvas.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
canvas.addEventListener('pointerup', (e) => {
  if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return;
  const p = pick(e.clientX, e.clientY);
  const info = document.getElementById('info');
  marker.removeFromParent();
  if (!p) { info.hidden = true; render(); return; }
  info.textContent = describe(p);
  info.hidden = false;
  const { cells } = p.built;
  marker.position.set(...[0, 1, 2].map((a) => (cells.keys[3 * p.cell + a] - kKeyOffset + 0.5) * res));
  p.panel.scene.add(marker);
  render();
});

buildControls();
showDay();
fitCamera();
layout(false);
controls.addEventListener('start', () => { lod.moving = true; });
controls.addEventListener('change', render);
controls.addEventListener('end', () => { lod.moving = false; render(); });
timeFullFrame();
window.addEventListener('resize', layout);
const status = document.getElementById('status');
const cellCount = panels.reduce((s, p) => s + currentDay(p).cells.n, 0);
status.textContent = `${cellCount.toLocaleString('en')} cells shown, ${res} m`;

// For tests and benchmarks: where a world point lands on the page (CSS
// pixels), and the time of a frame.
window.roctomapView = {
  loadMs: performance.now(),
  scriptMs: performance.now() - t0,
  cells: cellCount,
  project(panelIndex, x, y, z) {
    const r = panels[panelIndex].rect, v = new THREE.Vector3(x, y, z).project(camera);
    const bounds = canvas.getBoundingClientRect();
    return [bounds.left + r.x + ((v.x + 1) / 2) * r.w, bounds.top + r.y + ((1 - v.y) / 2) * r.h, v.z];
  },
  // Mean time of n frames while the camera turns; moving: as while dragging
  // (level of detail), else full frames.
  frameMs(n, moving = false) {
    const gl = renderer.getContext(), px = new Uint8Array(4);
    lod.moving = moving;
    const start = performance.now();
    for (let i = 0; i < n; ++i) {
      camera.position.sub(controls.target).applyAxisAngle(new THREE.Vector3(0, 0, 1), 0.01).add(controls.target);
      camera.lookAt(controls.target);
      render();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);  // waits for the frame
    }
    const ms = (performance.now() - start) / n;
    lod.moving = false;
    render();
    return ms;
  },
  lod,
  frames: () => frames,
  ready: true,
};
