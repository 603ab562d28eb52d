// rollgen 3-D viewer: draws every <div class="rollgen-scene" data-scene="ID"> from the data
// script that set window.ROLLGEN_SCENES[ID] (written by rollgen::scene), with three.js (the
// bundled IIFE build, global THREE). A classic script: the pages open from file://.
//
// The data is in the spec's frame O (z up, the ground z = 0); the world is turned so that
// `up` (minus gravity) is the screen's up, which shows an incline at its angle. Poses are
// [x, y, z, qw, qx, qy, qz] per frame per sample, interpolated between samples.
//
// For tests: window.rollgenScenes[ID] = {setTime(t), time(), playing(), play(), pause(),
// frames}; the div gets data-drawn="1" after its first render.
(function () {
  'use strict';

  var BACKGROUND = 0xf3f5f7;
  var SPEEDS = [0.25, 0.5, 1, 2, 4];
  window.rollgenScenes = window.rollgenScenes || {};

  function addStyle() {
    if (document.getElementById('rollgen-scene-style')) return;
    var s = document.createElement('style');
    s.id = 'rollgen-scene-style';
    s.textContent =
      '.rollgen-scene .rs-view{position:absolute;left:0;right:0;top:0;bottom:38px;cursor:grab;touch-action:none}' +
      '.rollgen-scene .rs-bar{position:absolute;left:0;right:0;bottom:0;height:38px;display:flex;align-items:center;gap:0.5rem;padding:0 0.5rem;background:#e6e9ed;font-size:0.85rem}' +
      '.rollgen-scene .rs-bar input[type=range]{flex:1;min-width:4rem}' +
      '.rollgen-scene .rs-time{font-family:"DejaVu Sans Mono",Menlo,monospace;white-space:nowrap}' +
      '.rollgen-scene .rs-label{position:absolute;left:0.5rem;top:0.4rem;font-size:0.8rem;color:#333;pointer-events:none}' +
      '.rollgen-scene details.rs-notes{position:absolute;right:0.5rem;top:0.4rem;max-width:45%;font-size:0.78rem;background:rgba(255,255,255,0.85);padding:0.2rem 0.4rem}' +
      '.rollgen-scene .rs-failed{padding:1rem;color:#8a1c1c}' +
      '.rollgen-scene .rs-start{position:absolute;left:50%;top:50%;transform:translate(-50%,-50%);font-size:1rem;padding:0.6rem 1.2rem;cursor:pointer}';
    document.head.appendChild(s);
  }

  function el(tag, cls, text) {
    var e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text !== undefined) e.textContent = text;
    return e;
  }

  function fail(div, msg) {
    div.textContent = '';
    div.appendChild(el('p', 'rs-failed', msg));
    div.setAttribute('data-drawn', 'failed');
  }

  function webgl() {
    try {
      var c = document.createElement('canvas');
      return !!(window.WebGLRenderingContext && (c.getContext('webgl2') || c.getContext('webgl')));
    } catch (e) {
      return false;
    }
  }

  // ----- geometry of the bodies (in their frames' coordinates) -----------------------------

  function material(color, opacity) {
    return new THREE.MeshPhongMaterial({
      color: color, shininess: 30, transparent: opacity < 1, opacity: opacity, side: THREE.DoubleSide
    });
  }

  function diskMesh(b) {
    var g = new THREE.Group();
    var r = b.radius, h = Math.max(b.thickness, 1e-4);
    g.add(new THREE.Mesh(new THREE.CylinderGeometry(r, r, h, 64), material(b.color, 1)));
    // Two spokes and a rim mark, so that the spin shows.
    var dark = material(0x333333, 1);
    for (var k = 0; k < 2; k++) {
      var s = new THREE.Mesh(new THREE.BoxGeometry(2 * r * 0.96, h * 1.15, r * 0.07), dark);
      s.rotation.y = k * Math.PI / 2;
      g.add(s);
    }
    var mark = new THREE.Mesh(new THREE.BoxGeometry(r * 0.18, h * 1.2, r * 0.18), material(0xd62728, 1));
    mark.position.x = r * 0.85;
    g.add(mark);
    var a = new THREE.Vector3(b.axis[0], b.axis[1], b.axis[2]).normalize();
    g.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), a);
    return g;
  }

  function sphereMesh(b) {
    var g = new THREE.Group();
    g.add(new THREE.Mesh(new THREE.SphereGeometry(b.radius, 48, 24), material(b.color, 0.85)));
    var ring = material(0x333333, 1);
    for (var k = 0; k < 3; k++) {
      var t = new THREE.Mesh(new THREE.TorusGeometry(b.radius * 1.002, b.radius * 0.02, 8, 96), ring);
      if (k === 1) t.rotation.x = Math.PI / 2;
      if (k === 2) t.rotation.y = Math.PI / 2;
      g.add(t);
    }
    return g;
  }

  function ellipsoidMesh(b) {
    var m = new THREE.Mesh(new THREE.SphereGeometry(1, 40, 20), material(b.color, 0.75));
    var a = b.axes; // row-major, columns are the principal directions
    var basis = new THREE.Matrix4().set(
      a[0], a[1], a[2], 0, a[3], a[4], a[5], 0, a[6], a[7], a[8], 0, 0, 0, 0, 1);
    m.quaternion.setFromRotationMatrix(basis);
    m.scale.set(b.semi[0], b.semi[1], b.semi[2]);
    m.position.set(b.center[0], b.center[1], b.center[2]);
    return m;
  }

  function bodyObject(b) {
    var shape;
    if (b.shape === 'disk') shape = diskMesh(b);
    else if (b.shape === 'sphere') shape = sphereMesh(b);
    else if (b.shape === 'ellipsoid') shape = ellipsoidMesh(b);
    else {
      shape = new THREE.Mesh(new THREE.SphereGeometry(b.radius, 20, 10), material(b.color, 1));
      shape.position.set(b.center[0], b.center[1], b.center[2]);
    }
    var g = new THREE.Group();
    g.add(shape);
    return g;
  }

  // ----- frames' axes with their names ---------------------------------------------------

  function label(text, height) {
    var c = document.createElement('canvas');
    var ctx = c.getContext('2d');
    ctx.font = 'bold 40px sans-serif';
    var w = Math.ceil(ctx.measureText(text).width) + 16;
    c.width = w;
    c.height = 56;
    ctx.font = 'bold 40px sans-serif';
    ctx.fillStyle = 'rgba(255,255,255,0.75)';
    ctx.fillRect(0, 0, w, 56);
    ctx.fillStyle = '#111';
    ctx.textBaseline = 'middle';
    ctx.fillText(text, 8, 29);
    var tex = new THREE.CanvasTexture(c);
    var s = new THREE.Sprite(new THREE.SpriteMaterial({ map: tex, depthTest: false }));
    s.scale.set(height * w / 56, height, 1);
    s.renderOrder = 10;
    return s;
  }

  // Frames whose origins coincide at the first sample share one label, on the first of them
  // ("B, W, P"); the others get none ('').
  function sharedLabels(d) {
    var p = d.poses[0], eps = 1e-6 * Math.max(d.size, 1e-3), names = [];
    var owner = d.frames.map(function (f, i) {
      for (var j = 0; j < i; j++) {
        if (Math.abs(p[7 * i] - p[7 * j]) + Math.abs(p[7 * i + 1] - p[7 * j + 1]) + Math.abs(p[7 * i + 2] - p[7 * j + 2]) < eps) return j;
      }
      return i;
    });
    d.frames.forEach(function (f, i) {
      var first = owner[i];
      names[i] = first === i ? f.name : '';
      if (first !== i) names[first] += ', ' + f.name;
    });
    return names;
  }

  function axesObject(name, len) {
    var g = new THREE.Group();
    var colors = [0xd62728, 0x2ca02c, 0x1f5fd6];
    for (var k = 0; k < 3; k++) {
      var d = new THREE.Vector3(k === 0 ? 1 : 0, k === 1 ? 1 : 0, k === 2 ? 1 : 0);
      g.add(new THREE.ArrowHelper(d, new THREE.Vector3(), len, colors[k], len * 0.18, len * 0.08));
    }
    if (name) {
      var l = label(name, len * 0.2);
      l.position.set(len * 0.15, len * 0.15, len * 0.15);
      g.add(l);
    }
    return g;
  }

  // ----- the ground, the traces ----------------------------------------------------------

  function nice(x) {
    var p = Math.pow(10, Math.floor(Math.log10(x)));
    var m = x / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  // The extent of everything drawn over the whole run: [min, max] per axis of O.
  function bounds(data) {
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    function take(x, y, z) {
      if (x === null || y === null || z === null) return;
      var v = [x, y, z];
      for (var k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], v[k]); hi[k] = Math.max(hi[k], v[k]); }
    }
    data.poses.forEach(function (p) {
      data.bodies.forEach(function (b) { var o = 7 * b.frame; take(p[o], p[o + 1], p[o + 2]); });
    });
    data.points.forEach(function (pts) {
      for (var i = 0; i + 2 < pts.length; i += 3) take(pts[i], pts[i + 1], pts[i + 2]);
    });
    if (!isFinite(lo[0])) { lo = [0, 0, 0]; hi = [0, 0, 0]; }
    return { lo: lo, hi: hi };
  }

  // The ground z = 0 of O: a plane under the whole run, and a grid of GRID_CELLS cells that
  // moves with the vehicle in whole cells (so it stays fixed to the ground; long lines across
  // the whole run do not draw reliably on every WebGL implementation).
  var GRID_CELLS = 40;

  // A grid in z = 0 as one segment per cell edge (lines through the camera's plane are lost
  // whole by some WebGL implementations; short ones lose only themselves). Every fifth line
  // darker.
  function gridLines(cells, cell) {
    var pos = [], col = [], h = cells / 2, light = [0.64, 0.69, 0.6], dark = [0.54, 0.6, 0.5];
    for (var i = -h; i <= h; i++) {
      var c = i % 5 === 0 ? dark : light;
      for (var j = -h; j < h; j++) {
        pos.push(i * cell, j * cell, 0, i * cell, (j + 1) * cell, 0);
        pos.push(j * cell, i * cell, 0, (j + 1) * cell, i * cell, 0);
        for (var k = 0; k < 4; k++) col.push(c[0], c[1], c[2]);
      }
    }
    var geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
    geo.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
    return new THREE.LineSegments(geo, new THREE.LineBasicMaterial({ vertexColors: true }));
  }
  function groundObject(data, bb) {
    var s = data.size;
    var cell = nice(Math.max(s, 1e-3) * 1.5);
    var half = Math.max(hi0(bb, 0), hi0(bb, 1)) / 2 + (GRID_CELLS / 2 + 5) * cell;
    var n = Math.ceil(2 * half / cell);
    var size = n * cell;
    var cx = Math.round((bb.lo[0] + bb.hi[0]) / 2 / cell) * cell;
    var cy = Math.round((bb.lo[1] + bb.hi[1]) / 2 / cell) * cell;
    var g = new THREE.Group();
    var plane = new THREE.Mesh(new THREE.PlaneGeometry(size, size, 8, 8),
      new THREE.MeshPhongMaterial({ color: 0xdfe6d8, side: THREE.DoubleSide, depthWrite: false }));
    // Drawn first and without depth: the grid, the traces and whatever is below the ground
    // (a wheel sunk into it) show on it.
    plane.renderOrder = -1;
    plane.position.set(cx, cy, 0);
    g.add(plane);
    var grid = gridLines(GRID_CELLS, cell);
    g.add(grid);
    return { group: g, grid: grid, cell: cell };
  }

  function hi0(bb, k) { return bb.hi[k] - bb.lo[k]; }

  // A trace's points with the undefined ones (null) replaced by the last defined one.
  function tracePositions(pts) {
    var out = new Float32Array(pts.length);
    var last = null;
    for (var i = 0; i + 2 < pts.length; i += 3) {
      if (pts[i] !== null && pts[i + 1] !== null && pts[i + 2] !== null) last = [pts[i], pts[i + 1], pts[i + 2]];
      var v = last || [0, 0, 0];
      out[i] = v[0]; out[i + 1] = v[1]; out[i + 2] = v[2];
    }
    return out;
  }

  // ----- one scene ---------------------------------------------------------------------

  function Viewer(div, id, data) {
    this.div = div;
    this.id = id;
    this.data = data;
    this.n = data.t.length;
    this.t0 = data.t[0];
    this.t1 = data.t[this.n - 1];
    this.tc = this.t0;
    this.speed = 1;
    this.running = false;
    this.dirty = true;
    this.orbit = { az: -0.9, el: 0.45, dist: 1 };
    this.follow = true;
  }

  Viewer.prototype.build = function () {
    var d = this.data, s = d.size;
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(BACKGROUND);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x667766, 1.6));
    var sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(3, 8, 5);
    this.scene.add(sun);
    // O's coordinates inside `world`, turned so that up (−g) is three.js's +y.
    this.world = new THREE.Group();
    var up = new THREE.Vector3(d.up[0], d.up[1], d.up[2]).normalize();
    this.world.quaternion.setFromUnitVectors(up, new THREE.Vector3(0, 1, 0));
    this.scene.add(this.world);
    this.world.updateMatrixWorld(true);
    this.bb = bounds(d);
    this.ground = groundObject(d, this.bb);
    this.world.add(this.ground.group);
    var self = this;
    this.bodies = d.bodies.map(function (b) { var o = bodyObject(b); self.world.add(o); return o; });
    this.axes = new THREE.Group();
    var names = sharedLabels(d);
    this.frameAxes = d.frames.map(function (f, i) {
      var a = axesObject(names[i], s * (i === 0 ? 1.2 : 0.9));
      self.axes.add(a);
      return a;
    });
    this.axes.visible = !!d.axes;
    this.world.add(this.axes);
    this.buildTraces();
    this.camera = new THREE.PerspectiveCamera(40, 1, s * 0.05, s * 4000);
    var ext = Math.max(hi0(this.extent0(), 0), hi0(this.extent0(), 1), hi0(this.extent0(), 2), 2 * s);
    this.orbit.dist = 1.9 * ext;
  };

  // The extent of the bodies at the first sample: each frame origin with the body's reach
  // around it (its radius, or its centre's offset plus its longest semi-axis).
  Viewer.prototype.extent0 = function () {
    var p = this.data.poses[0], s = this.data.size;
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    function take(f, reach) {
      for (var k = 0; k < 3; k++) {
        lo[k] = Math.min(lo[k], p[7 * f + k] - reach);
        hi[k] = Math.max(hi[k], p[7 * f + k] + reach);
      }
    }
    take(this.data.bodies.length ? this.data.bodies[0].frame : 0, s);
    this.data.bodies.forEach(function (b) {
      var c = Math.hypot(b.center[0], b.center[1], b.center[2]);
      take(b.frame, c + (b.shape === 'ellipsoid' ? Math.max.apply(null, b.semi) : b.radius));
    });
    return { lo: lo, hi: hi };
  };

  Viewer.prototype.buildTraces = function () {
    var self = this, s = this.data.size;
    this.traces = this.data.points.map(function (pts, k) {
      var geo = new THREE.BufferGeometry();
      geo.setAttribute('position', new THREE.BufferAttribute(tracePositions(pts), 3));
      var contact = self.data.traces[k] && self.data.traces[k].contact;
      var line = new THREE.Line(geo, new THREE.LineBasicMaterial({ color: contact ? 0xc03020 : 0x555555 }));
      line.position.z = 1e-3 * s;
      self.world.add(line);
      var dot = new THREE.Mesh(new THREE.SphereGeometry(0.06 * s, 16, 8), new THREE.MeshBasicMaterial({ color: 0xe02010 }));
      dot.visible = contact;
      self.world.add(dot);
      return { line: line, dot: dot, pts: pts, contact: contact };
    });
  };

  // Sample index and fraction of time t.
  Viewer.prototype.locate = function (t) {
    var ts = this.data.t, lo = 0, hi = this.n - 1;
    if (this.n === 1 || t <= ts[0]) return [0, 0];
    if (t >= ts[hi]) return [hi, 0];
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid; else hi = mid;
    }
    var span = ts[lo + 1] - ts[lo];
    return [lo, span > 0 ? (t - ts[lo]) / span : 0];
  };

  var qa = null, qb = null;
  Viewer.prototype.pose = function (obj, i, f, frac) {
    var p = this.data.poses[i], o = 7 * f;
    var j = Math.min(i + 1, this.n - 1), q = this.data.poses[j];
    qa = qa || new THREE.Quaternion();
    qb = qb || new THREE.Quaternion();
    obj.position.set(p[o] + frac * (q[o] - p[o]), p[o + 1] + frac * (q[o + 1] - p[o + 1]), p[o + 2] + frac * (q[o + 2] - p[o + 2]));
    qa.set(p[o + 4], p[o + 5], p[o + 6], p[o + 3]);
    qb.set(q[o + 4], q[o + 5], q[o + 6], q[o + 3]);
    obj.quaternion.slerpQuaternions(qa, qb, frac);
  };

  Viewer.prototype.update = function () {
    var d = this.data, self = this;
    var at = this.locate(this.tc), i = at[0], frac = at[1];
    d.bodies.forEach(function (b, k) { self.pose(self.bodies[k], i, b.frame, frac); });
    this.frameAxes.forEach(function (a, f) { self.pose(a, i, f, frac); });
    var last = this.n - 1;
    this.traces.forEach(function (tr) {
      tr.line.geometry.setDrawRange(0, i + 1);
      var o = 3 * i, q = 3 * Math.min(i + 1, last), p = tr.pts;
      tr.dot.visible = tr.contact && p[o] !== null;
      if (!tr.dot.visible) return;
      var f = p[q] === null ? 0 : frac;
      tr.dot.position.set(p[o] + f * (p[q] - p[o]), p[o + 1] + f * (p[q + 1] - p[o + 1]), p[o + 2] + f * (p[q + 2] - p[o + 2]));
    });
    this.moveGrid();
    this.placeCamera();
    this.slider.value = String(this.t1 > this.t0 ? Math.round(1000 * (this.tc - this.t0) / (this.t1 - this.t0)) : 0);
    this.readout.textContent = this.n > 1
      ? 't = ' + this.tc.toFixed(3) + ' s / ' + this.t1.toFixed(3) + ' s'
      : 'operating point';
  };

  // The grid under the bodies' centroid, in whole cells.
  Viewer.prototype.moveGrid = function () {
    var c = new THREE.Vector3(), n = 0, cell = this.ground.cell;
    this.bodies.forEach(function (b) { c.add(b.position); n++; });
    if (n) c.multiplyScalar(1 / n);
    // Whole multiples of five cells, so that the darker lines stay where they are on the ground.
    var step = 5 * cell;
    this.ground.grid.position.set(Math.round(c.x / step) * step, Math.round(c.y / step) * step, 0);
  };

  // The camera on its orbit about the target: the bodies' centroid (following), or the start's.
  Viewer.prototype.placeCamera = function () {
    var c = new THREE.Vector3();
    if (this.follow || !this.fixedTarget) {
      var n = 0;
      this.bodies.forEach(function (b) { c.add(b.position); n++; });
      if (n) c.multiplyScalar(1 / n);
      this.world.localToWorld(c);
      if (!this.fixedTarget) this.fixedTarget = c.clone();
    }
    var target = this.follow ? c : this.fixedTarget;
    var o = this.orbit;
    this.camera.position.set(
      target.x + o.dist * Math.cos(o.el) * Math.sin(o.az),
      target.y + o.dist * Math.sin(o.el),
      target.z + o.dist * Math.cos(o.el) * Math.cos(o.az));
    this.camera.lookAt(target);
  };

  Viewer.prototype.controls = function () {
    var self = this, bar = el('div', 'rs-bar');
    this.button = el('button', 'rs-play', '\u25B6 play');
    this.button.type = 'button';
    this.button.addEventListener('click', function () { if (self.running) self.pause(); else self.play(); });
    this.slider = el('input', 'rs-slider');
    this.slider.type = 'range';
    this.slider.min = '0';
    this.slider.max = '1000';
    this.slider.step = '1';
    this.slider.setAttribute('aria-label', 'time');
    this.slider.addEventListener('input', function () {
      self.setTime(self.t0 + (self.t1 - self.t0) * Number(self.slider.value) / 1000);
    });
    this.readout = el('span', 'rs-time');
    var speed = el('select', 'rs-speed');
    speed.setAttribute('aria-label', 'speed');
    SPEEDS.forEach(function (v) {
      var o = el('option', null, v + '\u00D7');
      o.value = String(v);
      if (v === 1) o.selected = true;
      speed.appendChild(o);
    });
    speed.addEventListener('change', function () { self.speed = Number(speed.value); });
    if (this.n < 2) { this.button.disabled = true; this.slider.disabled = true; speed.disabled = true; }
    bar.appendChild(this.button);
    bar.appendChild(this.slider);
    bar.appendChild(this.readout);
    bar.appendChild(speed);
    bar.appendChild(this.checkbox('axes', this.axes.visible, function (on) { self.axes.visible = on; }));
    bar.appendChild(this.checkbox('follow', this.follow, function (on) { self.follow = on; self.fixedTarget = null; }));
    return bar;
  };

  Viewer.prototype.checkbox = function (text, on, change) {
    var self = this, l = el('label', 'rs-' + text);
    var c = el('input');
    c.type = 'checkbox';
    c.checked = on;
    c.addEventListener('change', function () { change(c.checked); self.dirty = true; });
    l.appendChild(c);
    l.appendChild(document.createTextNode(' ' + text));
    return l;
  };

  Viewer.prototype.overlay = function () {
    var d = this.data;
    var text = d.model + (d.incline > 1e-6 ? ' \u2014 ground inclined ' + (d.incline * 180 / Math.PI).toFixed(1) + '\u00B0' : '');
    this.view.appendChild(el('div', 'rs-label', text + ' \u2014 drag to turn, wheel to zoom'));
    if (d.notes.length) {
      var det = el('details', 'rs-notes');
      det.appendChild(el('summary', null, 'notes (' + d.notes.length + ')'));
      var ul = el('ul');
      d.notes.forEach(function (n) { ul.appendChild(el('li', null, n)); });
      det.appendChild(ul);
      this.view.appendChild(det);
    }
  };

  Viewer.prototype.mouse = function () {
    var self = this, c = this.renderer.domElement, drag = null;
    c.addEventListener('pointerdown', function (e) { drag = [e.clientX, e.clientY]; c.setPointerCapture(e.pointerId); });
    c.addEventListener('pointerup', function () { drag = null; });
    c.addEventListener('pointermove', function (e) {
      if (!drag) return;
      self.orbit.az -= 0.008 * (e.clientX - drag[0]);
      self.orbit.el = Math.max(-1.45, Math.min(1.45, self.orbit.el + 0.008 * (e.clientY - drag[1])));
      drag = [e.clientX, e.clientY];
      self.dirty = true;
    });
    c.addEventListener('wheel', function (e) {
      e.preventDefault();
      self.orbit.dist *= Math.exp(0.001 * Math.max(-300, Math.min(300, e.deltaY)));
      self.dirty = true;
    }, { passive: false });
  };

  Viewer.prototype.resize = function () {
    var w = Math.max(1, this.view.clientWidth), h = Math.max(1, this.view.clientHeight);
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = w + 'px';
    this.renderer.domElement.style.height = h + 'px';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  };

  Viewer.prototype.setTime = function (t) {
    var v = Number(t);
    if (!isFinite(v)) return;
    this.tc = Math.max(this.t0, Math.min(this.t1, v));
    this.dirty = true;
    this.frame(performance.now(), true);
  };

  Viewer.prototype.play = function () {
    if (this.n < 2) return;
    if (this.tc >= this.t1) this.tc = this.t0;
    this.running = true;
    this.last = null;
    this.button.textContent = '\u275A\u275A pause';
  };

  Viewer.prototype.pause = function () {
    this.running = false;
    this.button.textContent = '\u25B6 play';
  };

  // One animation frame: advance the time when playing, and draw when anything changed.
  Viewer.prototype.frame = function (now, force) {
    if (this.running && !force) {
      if (this.last !== null) {
        this.tc += this.speed * (now - this.last) / 1000;
        if (this.tc >= this.t1) { this.tc = this.t1; this.pause(); }
      }
      this.last = now;
      this.dirty = true;
    }
    if (!this.dirty) return;
    this.dirty = false;
    this.update();
    this.renderer.render(this.scene, this.camera);
    this.div.setAttribute('data-drawn', '1');
  };

  Viewer.prototype.start = function () {
    var self = this;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.build();
    this.div.textContent = '';
    this.view = el('div', 'rs-view');
    this.view.appendChild(this.renderer.domElement);
    this.div.appendChild(this.view);
    this.div.appendChild(this.controls());
    this.overlay();
    this.mouse();
    this.resize();
    this.dist0 = this.orbit.dist;
    if (window.ResizeObserver) {
      this.ro = new ResizeObserver(function () { self.resize(); });
      this.ro.observe(this.view);
    }
    function loop(now) { if (self.stopped) return; self.frame(now, false); requestAnimationFrame(loop); }
    this.frame(performance.now(), true);
    requestAnimationFrame(loop);
    window.rollgenScenes[this.id] = {
      setTime: function (t) { self.setTime(t); },
      time: function () { return self.tc; },
      playing: function () { return self.running; },
      play: function () { self.play(); },
      pause: function () { self.pause(); },
      // The camera's orbit: azimuth and elevation (radians), distance as a multiple of the
      // opening one.
      orbit: function (az, el, scale) {
        self.orbit.az = az; self.orbit.el = el; self.orbit.dist = self.dist0 * (scale || 1);
        self.dirty = true; self.frame(performance.now(), true);
      },
      frames: this.n
    };
  };

  // Release the WebGL context of a scene scrolled far out of view (a browser keeps at most
  // 16 alive; a report has a scene per simulation).
  Viewer.prototype.stop = function () {
    this.stopped = true;
    this.running = false;
    if (this.scene) {
      this.scene.traverse(function (o) {
        if (o.geometry) o.geometry.dispose();
        if (o.material) [].concat(o.material).forEach(function (m) { m.dispose(); });
      });
    }
    if (this.renderer) { this.renderer.dispose(); this.renderer.forceContextLoss(); }
    if (this.ro) this.ro.disconnect();
    this.scene = this.renderer = this.ro = null;
    viewers.delete(this.div);
    while (this.div.firstChild) this.div.removeChild(this.div.firstChild);
    this.div.removeAttribute('data-drawn');
  };

  var viewers = new Map();

  function setup(div) {
    var id = div.getAttribute('data-scene');
    var data = (window.ROLLGEN_SCENES || {})[id];
    if (!data || !data.t || !data.t.length) {
      return fail(div, 'The 3-D scene "' + id + '" did not load: its data script (.scene.js) is missing or empty.');
    }
    if (typeof THREE === 'undefined') return fail(div, 'three.js did not load: the 3-D scene cannot be drawn.');
    if (!webgl()) {
      return fail(div, 'This browser has no WebGL, so the 3-D scene of ' + data.model +
        ' cannot be drawn. The time histories are in the figures and the CSV.');
    }
    try {
      var v = new Viewer(div, id, data);
      viewers.set(div, v);
      v.start();
    } catch (e) {
      fail(div, 'The 3-D scene could not be drawn: ' + (e && e.message ? e.message : e));
    }
  }

  // A page with many scenes (a report has one per simulation) starts each when asked, with
  // a button in its place, and keeps at most ALIVE drawing: a browser keeps only so many
  // WebGL contexts, and each costs memory. A page with few starts them all at once.
  var EAGER = 4, ALIVE = 3, alive = [];

  function start(div) {
    var v = viewers.get(div);
    if (v && !v.stopped) return;
    while (alive.length >= ALIVE) {
      var old = alive.shift();
      old.stop();
      poster(old.div);
    }
    while (div.firstChild) div.removeChild(div.firstChild);
    setup(div);
    v = viewers.get(div);
    if (v && !v.stopped) alive.push(v);
  }

  function poster(div) {
    var b = el('button', 'rs-start', '\u25B6 show the 3-D view');
    b.type = 'button';
    b.addEventListener('click', function () { start(div); });
    div.appendChild(b);
    div.setAttribute('data-drawn', 'waiting');
  }

  function all() {
    addStyle();
    var divs = document.querySelectorAll('div.rollgen-scene[data-scene]');
    for (var i = 0; i < divs.length; i++) {
      if (divs.length <= EAGER) setup(divs[i]);
      else poster(divs[i]);
    }
  }

  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', all);
  else all();
})();
