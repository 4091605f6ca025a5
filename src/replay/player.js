// quad flight replay player: canvas 2D with its own 3D projection (mirrors src/replay/scene.rs).
// Frames: earth z up; attitude ZYX Euler [roll, pitch, yaw]; R = Rz(yaw) Ry(pitch) Rx(roll).
(function () {
  'use strict';
  const D = JSON.parse(document.getElementById('flight-data').textContent);
  const canvas = document.getElementById('view');
  const ctx = canvas.getContext('2d');
  const stateEl = document.getElementById('state');
  const playBtn = document.getElementById('play');
  const slider = document.getElementById('slider');
  const timeEl = document.getElementById('time');
  const speedSel = document.getElementById('speed');
  const loopBox = document.getElementById('loop');
  const legendEl = document.getElementById('legend');
  const NEAR = 0.05;
  const DEG = Math.PI / 180;

  // ---- data -------------------------------------------------------------------------------
  const flights = D.flights.map(function (f, i) {
    const n = f.t.length;
    const fixes = [];
    for (let k = 0; k + 3 < f.cam.length; k += 4) {
      fixes.push({ t: f.cam[k], p: [f.cam[k + 1], f.cam[k + 2], f.cam[k + 3]] });
    }
    return { name: f.name, color: D.colors[i], n: n, t: f.t, p: f.p, a: f.a, ref: f.ref, m: f.m, fixes: fixes };
  });
  let t0 = Infinity, t1 = -Infinity;
  flights.forEach(function (f) { t0 = Math.min(t0, f.t[0]); t1 = Math.max(t1, f.t[f.n - 1]); });

  function rgba(c, a) { return 'rgba(' + c[0] + ',' + c[1] + ',' + c[2] + ',' + a + ')'; }
  function mix(c, d, w) { return [0, 1, 2].map(function (i) { return Math.round(c[i] + (d[i] - c[i]) * w); }); }
  function rotorColor(c) {
    if (!(c >= 0)) c = 0;
    if (c > 1) c = 1;
    const s = [[70, 130, 180], [255, 190, 0], [215, 30, 30]];
    const a = c <= 0.5 ? s[0] : s[1], b = c <= 0.5 ? s[1] : s[2];
    const w = c <= 0.5 ? c / 0.5 : (c - 0.5) / 0.5;
    return [0, 1, 2].map(function (i) { return Math.round(a[i] + (b[i] - a[i]) * w); });
  }

  // Index of the last sample with time <= t (or -1).
  function lastAtOrBefore(f, t) {
    let lo = 0, hi = f.n; // first index with time > t
    while (lo < hi) { const mid = (lo + hi) >> 1; if (f.t[mid] <= t) lo = mid + 1; else hi = mid; }
    return lo - 1;
  }
  function wrapDiff(x, y) {
    const tau = 2 * Math.PI;
    let d = (y - x) % tau; if (d < 0) d += tau;
    if (d > Math.PI) d -= tau;
    return d;
  }
  function vec(arr, k, dim) {
    const out = [];
    for (let i = 0; i < dim; i++) { const v = arr[k * dim + i]; if (v === null || v === undefined) return null; out.push(v); }
    return out;
  }
  // Interpolated state at time t (held at the ends), as in FlightLog::state_at.
  function stateAt(f, t) {
    let i = lastAtOrBefore(f, t);
    if (i < 0 || f.n === 1) i = 0;
    let j = i, w = 0;
    if (i >= f.n - 1) { i = j = f.n - 1; }
    else if (t > f.t[i]) { j = i + 1; const span = f.t[j] - f.t[i]; w = span > 0 ? (t - f.t[i]) / span : 0; }
    const lerp = function (x, y) { return x + (y - x) * w; };
    const pa = vec(f.p, i, 3), pb = vec(f.p, j, 3);
    const aa = vec(f.a, i, 3), ab = vec(f.a, j, 3);
    const s = {
      p: [0, 1, 2].map(function (k) { return lerp(pa[k], pb[k]); }),
      a: [0, 1, 2].map(function (k) { return aa[k] + wrapDiff(aa[k], ab[k]) * w; }),
      ref: null, m: null,
    };
    if (f.ref) {
      const ra = vec(f.ref, i, 3), rb = vec(f.ref, j, 3);
      if (ra && rb) s.ref = [0, 1, 2].map(function (k) { return lerp(ra[k], rb[k]); });
      else s.ref = ra;
    }
    if (f.m) {
      const ma = vec(f.m, i, 4), mb = vec(f.m, j, 4);
      if (ma && mb) s.m = [0, 1, 2, 3].map(function (k) { return lerp(ma[k], mb[k]); });
      else s.m = ma;
    }
    return s;
  }
  function bodyToEarth(a, v) {
    const sf = Math.sin(a[0]), cf = Math.cos(a[0]);
    const st = Math.sin(a[1]), ct = Math.cos(a[1]);
    const sp = Math.sin(a[2]), cp = Math.cos(a[2]);
    return [
      cp * ct * v[0] + (cp * st * sf - sp * cf) * v[1] + (cp * st * cf + sp * sf) * v[2],
      sp * ct * v[0] + (sp * st * sf + cp * cf) * v[1] + (sp * st * cf - cp * sf) * v[2],
      -st * v[0] + ct * sf * v[1] + ct * cf * v[2],
    ];
  }

  // ---- camera -----------------------------------------------------------------------------
  const cam0 = { target: D.camera.target.slice(), az: D.camera.az, el: D.camera.el, dist: D.camera.dist, fov: D.camera.fov };
  let cam = Object.assign({}, cam0, { target: cam0.target.slice() });
  let W = 800, H = 600, view = null;
  function setupView() {
    const ce = Math.cos(cam.el), se = Math.sin(cam.el), ca = Math.cos(cam.az), sa = Math.sin(cam.az);
    const eye = [cam.target[0] + cam.dist * ce * ca, cam.target[1] + cam.dist * ce * sa, cam.target[2] + cam.dist * se];
    let f = [cam.target[0] - eye[0], cam.target[1] - eye[1], cam.target[2] - eye[2]];
    const fl = Math.hypot(f[0], f[1], f[2]); f = [f[0] / fl, f[1] / fl, f[2] / fl];
    let r = [f[1], -f[0], 0]; // f x z
    const rl = Math.hypot(r[0], r[1], r[2]); r = [r[0] / rl, r[1] / rl, r[2] / rl];
    const u = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
    view = { eye: eye, f: f, r: r, u: u, focal: 0.5 * H / Math.tan(0.5 * cam.fov) };
  }
  // Earth point -> [x px, y px, depth m] or null when nearer than NEAR.
  function project(p) {
    const v = [p[0] - view.eye[0], p[1] - view.eye[1], p[2] - view.eye[2]];
    const depth = v[0] * view.f[0] + v[1] * view.f[1] + v[2] * view.f[2];
    if (!(depth >= NEAR)) return null;
    const x = v[0] * view.r[0] + v[1] * view.r[1] + v[2] * view.r[2];
    const y = v[0] * view.u[0] + v[1] * view.u[1] + v[2] * view.u[2];
    return [0.5 * W + view.focal * x / depth, 0.5 * H - view.focal * y / depth, depth];
  }

  // ---- playback state and URL hash ---------------------------------------------------------
  let t = t0, playing = true, speed = 1, lastTs = null, dirty = true;
  function readHash() {
    const h = {};
    location.hash.replace(/^#/, '').split('&').forEach(function (kv) {
      if (!kv) return;
      const i = kv.indexOf('=');
      h[decodeURIComponent(i < 0 ? kv : kv.slice(0, i))] = decodeURIComponent(i < 0 ? '1' : kv.slice(i + 1));
    });
    const num = function (k) { const v = parseFloat(h[k]); return isFinite(v) ? v : null; };
    if (num('t') !== null) t = Math.min(t1, Math.max(t0, num('t')));
    if (h.paused !== undefined) playing = !(h.paused === '1' || h.paused === 'true');
    if (num('speed') !== null && num('speed') > 0) speed = num('speed');
    if (num('az') !== null) cam.az = num('az') * DEG;
    if (num('el') !== null) cam.el = Math.max(-89, Math.min(89, num('el'))) * DEG;
    if (num('dist') !== null && num('dist') > 0) cam.dist = num('dist');
    if (num('fov') !== null && num('fov') > 0 && num('fov') < 180) cam.fov = num('fov') * DEG;
    if (h.target) {
      const v = h.target.split(',').map(parseFloat);
      if (v.length === 3 && v.every(isFinite)) cam.target = v;
    }
    dirty = true;
  }

  // ---- drawing ----------------------------------------------------------------------------
  function path(pts, stroke, width, dash) {
    ctx.strokeStyle = stroke; ctx.lineWidth = width; ctx.setLineDash(dash || []);
    ctx.beginPath();
    let pen = false;
    for (let k = 0; k < pts.length; k++) {
      const q = pts[k] ? project(pts[k]) : null;
      if (!q) { pen = false; continue; }
      if (pen) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]);
      pen = true;
    }
    ctx.stroke(); ctx.setLineDash([]);
  }
  function polygon(pts, fill, stroke, width) {
    const q = pts.map(project);
    if (q.some(function (x) { return !x; })) return;
    ctx.beginPath();
    ctx.moveTo(q[0][0], q[0][1]);
    for (let k = 1; k < q.length; k++) ctx.lineTo(q[k][0], q[k][1]);
    ctx.closePath();
    if (fill) { ctx.fillStyle = fill; ctx.fill(); }
    if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = width || 1; ctx.stroke(); }
  }
  function label(p, text, color) {
    const q = project(p);
    if (!q) return;
    ctx.fillStyle = color; ctx.fillText(text, q[0], q[1]);
  }
  function circlePts(c, radius, att, n) {
    const out = [];
    for (let k = 0; k < n; k++) {
      const ang = 2 * Math.PI * k / n;
      const b = [radius * Math.cos(ang), radius * Math.sin(ang), 0];
      const e = att ? bodyToEarth(att, b) : b;
      out.push([c[0] + e[0], c[1] + e[1], c[2] + e[2]]);
    }
    return out;
  }
  function samplePoints(f, upTo, field) {
    const pts = [];
    const arr = f[field];
    for (let k = 0; k < f.n && (upTo === null || f.t[k] <= upTo); k++) pts.push(vec(arr, k, 3));
    return pts;
  }
  const ROTOR_DIRS = [[1, 1], [1, -1], [-1, -1], [-1, 1]].map(function (d) { return [d[0] * Math.SQRT1_2, d[1] * Math.SQRT1_2, 0]; });
  const FRONT = '#d62728', REAR = '#404040';
  const BODY_HALF = 0.06; // m, half the side of the square body

  function drawDrone(f, s) {
    const c = s.p;
    const toEarth = function (b) { const e = bodyToEarth(s.a, b); return [c[0] + e[0], c[1] + e[1], c[2] + e[2]]; };
    const centre = project(c);
    if (!centre) return null;
    const parts = [];
    for (let i = 0; i < 4; i++) {
      const d = ROTOR_DIRS[i];
      const hub = toEarth([D.arm * d[0], D.arm * d[1], 0]);
      const q = project(hub);
      // Arms start at the body's corner, so that the body (the flight colour) stays whole.
      const a0 = BODY_HALF * Math.SQRT2;
      parts.push({ i: i, hub: toEarth([D.arm * d[0], D.arm * d[1], 0.015]), armStart: toEarth([a0 * d[0], a0 * d[1], 0]), armEnd: hub, depth: q ? q[2] : centre[2] });
    }
    const drawRotor = function (part) {
      path([part.armStart, part.armEnd], part.i < 2 ? FRONT : REAR, 3);
      const cmd = s.m ? s.m[part.i] : null;
      const fill = cmd === null ? 'rgba(200,200,200,0.85)' : rgba(rotorColor(cmd), 0.85);
      polygon(circlePts(part.hub, D.rotor, s.a, 20), fill, part.i < 2 ? FRONT : REAR, 1.5);
    };
    const far = parts.filter(function (p) { return p.depth > centre[2]; }).sort(function (a, b) { return b.depth - a.depth; });
    const near = parts.filter(function (p) { return p.depth <= centre[2]; }).sort(function (a, b) { return b.depth - a.depth; });
    far.forEach(drawRotor);
    const h = BODY_HALF;
    polygon([[h, h, 0], [h, -h, 0], [-h, -h, 0], [-h, h, 0]].map(toEarth), rgba(f.color, 1), null);
    const noseTip = toEarth([h + 0.12, 0, 0]);
    path([toEarth([h, 0, 0]), noseTip], FRONT, 3);
    near.forEach(drawRotor);
    return { centre: centre, nose: project(noseTip) };
  }

  function draw() {
    setupView();
    ctx.fillStyle = '#f7f7f4';
    ctx.fillRect(0, 0, W, H);
    ctx.font = '11px sans-serif';
    ctx.textAlign = 'center'; ctx.textBaseline = 'middle';
    // Floor grid, 1 m spacing, with metre labels along two edges.
    const g = D.grid;
    for (let x = g[0]; x <= g[1]; x++) path([[x, g[2], 0], [x, g[3], 0]], x === 0 ? '#a0a0a0' : '#d8d8d8', 1);
    for (let y = g[2]; y <= g[3]; y++) path([[g[0], y, 0], [g[1], y, 0]], y === 0 ? '#a0a0a0' : '#d8d8d8', 1);
    // Metre marks along the two zero lines (the origin is usually the take-off point).
    for (let x = g[0]; x <= g[1]; x++) if (x !== 0) label([x, -0.2, 0], x + ' m', '#707070');
    for (let y = g[2]; y <= g[3]; y++) if (y !== 0) label([-0.2, y, 0], y + ' m', '#707070');
    label([-0.2, -0.2, 0], '0', '#707070');
    // Earth axes at the origin.
    [[[0.6, 0, 0], '#c03030', 'x'], [[0, 0.6, 0], '#30a030', 'y'], [[0, 0, 0.6], '#3050c0', 'z']].forEach(function (a) {
      path([[0, 0, 0], a[0]], a[1], 2);
      label([a[0][0] * 1.2, a[0][1] * 1.2, a[0][2] * 1.2], a[2], a[1]);
    });
    const states = flights.map(function (f) { return stateAt(f, t); });
    flights.forEach(function (f, i) {
      const s = states[i];
      // Shadow and drop line.
      polygon(circlePts([s.p[0], s.p[1], 0], D.arm + D.rotor, null, 24), 'rgba(0,0,0,0.10)', null);
      path([s.p, [s.p[0], s.p[1], 0]], 'rgba(80,80,80,0.5)', 1, [3, 3]);
      // Whole path, faint; reference, dashed; trail up to now.
      path(samplePoints(f, null, 'p'), rgba(f.color, 0.15), 1);
      if (f.ref) {
        path(samplePoints(f, null, 'ref'), rgba(mix(f.color, [90, 90, 90], 0.6), 0.9), 1.5, [6, 4]);
        if (s.ref) {
          const q = project(s.ref);
          if (q) { ctx.strokeStyle = rgba(mix(f.color, [90, 90, 90], 0.6), 1); ctx.lineWidth = 1.5; ctx.beginPath(); ctx.arc(q[0], q[1], 5, 0, 2 * Math.PI); ctx.stroke(); }
        }
      }
      const trail = samplePoints(f, t, 'p'); trail.push(s.p);
      path(trail, rgba(f.color, 0.6), 2);
      ctx.fillStyle = rgba(mix(f.color, [255, 255, 255], 0.35), 0.85);
      f.fixes.forEach(function (x) {
        if (x.t > t) return;
        const q = project(x.p);
        if (q) { ctx.beginPath(); ctx.arc(q[0], q[1], 2.5, 0, 2 * Math.PI); ctx.fill(); }
      });
    });
    // Drones, far to near.
    const order = flights.map(function (f, i) { const q = project(states[i].p); return { i: i, d: q ? q[2] : -1 }; })
      .sort(function (a, b) { return b.d - a.d; });
    const screen = [];
    order.forEach(function (o) { screen[o.i] = drawDrone(flights[o.i], states[o.i]); });
    return { states: states, screen: screen };
  }

  function fmt(v, d) { return (Math.abs(v) < 0.5 * Math.pow(10, -d) ? 0 : v).toFixed(d); }
  function updateDom(r) {
    stateEl.setAttribute('data-t', String(t));
    stateEl.setAttribute('data-playing', playing ? '1' : '0');
    stateEl.setAttribute('data-width', String(W));
    stateEl.setAttribute('data-height', String(H));
    r.screen.forEach(function (q, i) {
      const key = i === 0 ? 'data-drone' : 'data-drone' + i;
      const c = q ? q.centre : null, n = q ? q.nose : null;
      stateEl.setAttribute(key + '-x', c ? c[0].toFixed(2) : '');
      stateEl.setAttribute(key + '-y', c ? c[1].toFixed(2) : '');
      stateEl.setAttribute(key + '-nose-x', n ? n[0].toFixed(2) : '');
      stateEl.setAttribute(key + '-nose-y', n ? n[1].toFixed(2) : '');
    });
    timeEl.textContent = 't = ' + t.toFixed(2) + ' s / ' + t1.toFixed(2) + ' s';
    slider.value = String(t);
    playBtn.textContent = playing ? 'Pause' : 'Play';
    legendEl.querySelectorAll('.readout').forEach(function (el, i) {
      const s = r.states[i];
      el.textContent = 'x ' + fmt(s.p[0], 2) + '  y ' + fmt(s.p[1], 2) + '  z ' + fmt(s.p[2], 2) + ' m   roll ' +
        fmt(s.a[0] / DEG, 1) + '  pitch ' + fmt(s.a[1] / DEG, 1) + '  yaw ' + fmt(s.a[2] / DEG, 1) + ' deg';
    });
  }

  function resize() {
    const dpr = window.devicePixelRatio || 1;
    W = Math.max(1, window.innerWidth); H = Math.max(1, window.innerHeight);
    canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
    canvas.style.width = W + 'px'; canvas.style.height = H + 'px';
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    dirty = true;
  }
  function render() {
    if (!dirty) return;
    dirty = false;
    updateDom(draw());
  }
  function frame(ts) {
    if (playing && lastTs !== null) {
      t += Math.min(0.25, (ts - lastTs) / 1000) * speed;
      if (t >= t1) {
        if (loopBox.checked) t = t0 + (t - t1) % Math.max(1e-9, t1 - t0);
        else { t = t1; playing = false; }
      }
      dirty = true;
    }
    lastTs = ts;
    render();
    requestAnimationFrame(frame);
  }

  // ---- controls ---------------------------------------------------------------------------
  flights.forEach(function (f) {
    const row = document.createElement('div');
    const sw = document.createElement('span'); sw.className = 'swatch'; sw.style.background = rgba(f.color, 0.6);
    const nm = document.createElement('span'); nm.className = 'name'; nm.textContent = f.name;
    const ro = document.createElement('span'); ro.className = 'readout';
    row.appendChild(sw); row.appendChild(nm); row.appendChild(ro);
    legendEl.appendChild(row);
  });
  slider.min = String(t0); slider.max = String(t1);
  slider.step = String(Math.max(1e-4, (t1 - t0) / 10000));
  playBtn.addEventListener('click', function () { playing = !playing; dirty = true; });
  // Drawn at once (not on the next animation frame), so scrubbing feels immediate.
  slider.addEventListener('input', function () { t = parseFloat(slider.value); dirty = true; render(); });
  speedSel.addEventListener('change', function () { speed = parseFloat(speedSel.value); });
  document.getElementById('reset').addEventListener('click', function () { cam = Object.assign({}, cam0, { target: cam0.target.slice() }); dirty = true; });
  let drag = null;
  canvas.addEventListener('pointerdown', function (e) { drag = { x: e.clientX, y: e.clientY }; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener('pointerup', function () { drag = null; });
  canvas.addEventListener('pointermove', function (e) {
    if (!drag) return;
    cam.az -= (e.clientX - drag.x) * 0.008;
    cam.el = Math.max(-89 * DEG, Math.min(89 * DEG, cam.el + (e.clientY - drag.y) * 0.008));
    drag = { x: e.clientX, y: e.clientY }; dirty = true;
  });
  canvas.addEventListener('wheel', function (e) { e.preventDefault(); cam.dist = Math.max(0.2, cam.dist * Math.exp(e.deltaY * 0.001)); dirty = true; }, { passive: false });
  canvas.addEventListener('dblclick', function () { cam = Object.assign({}, cam0, { target: cam0.target.slice() }); dirty = true; });
  window.addEventListener('keydown', function (e) {
    if (e.target && e.target.tagName === 'SELECT') return;
    const step = e.shiftKey ? 1 : 0.1;
    if (e.key === ' ') { playing = !playing; e.preventDefault(); }
    else if (e.key === 'ArrowRight') t = Math.min(t1, t + step);
    else if (e.key === 'ArrowLeft') t = Math.max(t0, t - step);
    else if (e.key === 'Home') t = t0;
    else if (e.key === 'End') t = t1;
    else return;
    dirty = true;
  });
  window.addEventListener('resize', resize);
  window.addEventListener('hashchange', readHash);
  speedSel.value = '1';

  readHash();
  if (speed !== 1) {
    const o = document.createElement('option'); o.value = String(speed); o.textContent = speed + 'x';
    if (!Array.from(speedSel.options).some(function (x) { return parseFloat(x.value) === speed; })) speedSel.appendChild(o);
    speedSel.value = Array.from(speedSel.options).find(function (x) { return parseFloat(x.value) === speed; }).value;
  }
  resize();
  render();
  stateEl.setAttribute('data-ready', '1');
  window.replay = {
    setTime: function (x) { t = Math.min(t1, Math.max(t0, x)); dirty = true; render(); },
    play: function () { playing = true; dirty = true; },
    pause: function () { playing = false; dirty = true; },
    state: function () { return { t: t, playing: playing, camera: cam }; },
  };
  requestAnimationFrame(frame);
})();
