// gpbrdf explorer: the WebGL2 viewport (docs/EXPLORER.md, "The viewport"). The current
// material's table from /api/table as a 3-D texture, looked up per pixel as gp-core does
// (shaders.js), on a shape (shapes.js) under directional lights and an environment, accumulated
// progressively in a float framebuffer. Reads the page's state from window.gpbrdf.app
// (explorer.js); exposes window.explorer.viewport (test hooks) and window.gpbrdf.viewport.
'use strict';
(() => {
  const G = window.gpbrdf, S = G.shaders;
  const $ = (id) => document.getElementById(id);
  const CACHE_BYTES = 32 << 20, REDUCED = '45x45x90', LIGHT_ONLY_FRAMES = 9;
  const unit = (v) => { const l = Math.hypot(...v) || 1; return v.map((c) => c / l); };
  const STUDIO = [{ direction: unit([-0.5, 0.6, 0.8]), irradiance: 3 }, { direction: unit([0.7, 0.2, 0.4]), irradiance: 1 }];
  const fmt = (x) => x.map(String).join(',');

  const vp = {
    view: 'orbit', shape: 'sphere', lights: STUDIO.map((l) => ({ ...l })), lightMode: 'studio',
    env: null, exposure: 1, full: false, trilinear: true, compare: false, compareLatent: null,
    az: 0, el: 0, dist: 3.4, frames: 0, maxFrames: 256, errors: [], latent: null, shapeA: null,
    compareShown: null, pending: false, timings: { fetchMs: null, uploadMs: null, frameMs: null, bytes: 0 },
  };
  let gl = null, progs = {}, quadVao = null, meshes = {}, fbo = {}, tex = {}, envInfo = null;
  let wanted = null, inflight = null, compareWanted = null, failed = null;

  // ---- tables: fetched (latest wins), cached (LRU bounded in bytes), uploaded ---------------
  const cache = new Map();
  let cacheBytes = 0;
  // 45 x 45 x 90, each axis at most the model's own.
  function reduced() {
    const t = (G.app && G.app.model && G.app.model.table_shape) || [90, 90, 180];
    return REDUCED.split('x').map((n, i) => Math.min(Number(n), t[i])).join('x');
  }
  const tableKey = (x, full) => `${full ? 'full' : reduced()}|${fmt(x)}`;
  async function fetchTable(x, full, signal) {
    const key = tableKey(x, full);
    if (cache.has(key)) { const e = cache.get(key); cache.delete(key); cache.set(key, e); return e; }
    const t0 = performance.now();
    let r;
    for (let attempt = 0; ; attempt++) {
      r = await fetch(`/api/table?latent=${fmt(x)}&resolution=${full ? 'full' : reduced()}&encoding=f16`, { signal });
      if (r.status !== 503 || attempt >= 10) break;
      await new Promise((ok) => setTimeout(ok, 1000 * (Number(r.headers.get('Retry-After')) || 1)));
    }
    if (!r.ok) {
      let msg = `${r.status} ${r.statusText}`;
      try { const j = await r.json(); if (j && j.error) msg = j.error; } catch (_) { /* not JSON */ }
      throw new Error(msg);
    }
    const shape = (r.headers.get('X-Table-Shape') || '').split(',').map(Number);
    const f32 = r.headers.get('X-Table-Encoding') === 'f32';
    const buf = await r.arrayBuffer();
    const data = f32 ? new Float32Array(buf) : new Uint16Array(buf);
    if (shape.length !== 3 || data.length !== 3 * shape[0] * shape[1] * shape[2]) {
      throw new Error(`/api/table: ${data.length} values for shape ${shape}`);
    }
    const e = { key, latent: x.slice(), shape, f32, data, bytes: buf.byteLength, fetchMs: performance.now() - t0 };
    cache.set(key, e);
    cacheBytes += e.bytes;
    for (const [k, old] of cache) {
      if (cacheBytes <= CACHE_BYTES || k === key) break;
      cache.delete(k);
      cacheBytes -= old.bytes;
    }
    return e;
  }
  function upload(t, e, half) {
    const [T, D, P] = e.shape;
    gl.bindTexture(gl.TEXTURE_3D, t);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    gl.texImage3D(gl.TEXTURE_3D, 0, e.f32 ? gl.RGB32F : gl.RGB16F, P, D, T, 0, gl.RGB, e.f32 ? gl.FLOAT : gl.HALF_FLOAT, e.data);
    for (const p of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_3D, p, gl.NEAREST);
    gl.bindTexture(gl.TEXTURE_2D, half);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.R32F, T, 2, 0, gl.RED, gl.FLOAT, halfSampler(e));
    for (const p of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_2D, p, gl.NEAREST);
  }
  const f16 = (h) => {
    const e = (h >> 10) & 31, m = h & 1023, v = e === 0 ? m * 2 ** -24 : e === 31 ? Infinity : (1 + m / 1024) * 2 ** (e - 15);
    return h & 0x8000 ? -v : v;
  };
  // The material's half-angle sampler (shaders.js sampleHalf): θh bin i drawn in proportion to
  // its mean luminance over the first eighth of θd (all φd, missing bins left out) × cos θh
  // sin θh Δθh, the shape of f cos θi near the mirror direction. Row 0 the inclusive CDF, row 1
  // the bin's probability / (Δθh 2π).
  function halfSampler(e) {
    const [T, D, P] = e.shape, d = Math.max(1, Math.round(D / 8)), out = new Float32Array(2 * T);
    const at = e.f32 ? (k) => e.data[k] : (k) => f16(e.data[k]);
    const edge = (i) => (i / T) ** 2 * Math.PI / 2;
    let total = 0;
    for (let i = 0; i < T; i++) {
      let sum = 0, n = 0;
      for (let j = 0; j < d; j++) for (let k = 0; k < P; k++) {
        const b = 3 * ((i * D + j) * P + k), r = at(b), g = at(b + 1), bl = at(b + 2);
        if (r >= 0 && g >= 0 && bl >= 0 && Number.isFinite(r + g + bl)) { sum += 0.2126 * r + 0.7152 * g + 0.0722 * bl; n++; }
      }
      const c = (edge(i) + edge(i + 1)) / 2, w = (n ? sum / n : 0) * Math.cos(c) * Math.sin(c) * (edge(i + 1) - edge(i));
      out[T + i] = w; total += w;
    }
    // Without any luminance, the shape of a diffuse material's half angles.
    const weight = (i) => (total > 0 ? out[T + i] : Math.cos((edge(i) + edge(i + 1)) / 2) * Math.sin((edge(i) + edge(i + 1)) / 2) * (edge(i + 1) - edge(i)));
    let sum = 0;
    for (let i = 0; i < T; i++) sum += weight(i);
    let run = 0;
    for (let i = 0; i < T; i++) {
      const p = weight(i) / sum;
      run += p; out[i] = run; out[T + i] = p / ((edge(i + 1) - edge(i)) * 2 * Math.PI);
    }
    out[T - 1] = 1;
    return out;
  }
  // The current point's table first, then (one at a time) its neighbours' and the compare one's.
  function pump() {
    if (inflight || !gl) return;
    const full = vp.full;
    if (wanted && (!vp.latent || tableKey(wanted, full) !== tableKey(vp.latent, vp.shownFull)) && tableKey(wanted, full) !== failed) {
      const x = wanted;
      vp.pending = true;
      inflight = fetchTable(x, full).then((e) => {
        const t0 = performance.now();
        upload(tex.a, e, tex.halfA);
        gl.getError(); // flushes the upload's errors into the count below
        vp.timings = { ...vp.timings, fetchMs: e.fetchMs, uploadMs: performance.now() - t0, bytes: e.bytes };
        vp.latent = e.latent; vp.shapeA = e.shape; vp.shownFull = full;
        restart();
      }).catch((err) => { failed = tableKey(x, full); note(`table: ${err.message}`); }).finally(() => { inflight = null; vp.pending = wanted !== null && tableKey(wanted, vp.full) !== tableKey(vp.latent || [], vp.shownFull); pump(); });
      return;
    }
    if (vp.compare && compareWanted && tableKey(compareWanted, full) !== vp.compareShown && tableKey(compareWanted, full) !== failed) {
      const x = compareWanted;
      inflight = fetchTable(x, full).then((e) => {
        upload(tex.b, e, tex.halfB);
        vp.shapeB = e.shape; vp.compareShown = e.key;
        restart();
      }).catch((err) => { failed = tableKey(x, full); note(`compare table: ${err.message}`); }).finally(() => { inflight = null; pump(); });
      return;
    }
    const next = ((G.app && G.app.neighbours) || []).find((y) => y && !cache.has(tableKey(y, full)));
    if (next && cacheBytes + (vp.timings.bytes || 0) <= CACHE_BYTES) {
      inflight = fetchTable(next, full).catch(() => { failed = tableKey(next, full); }).finally(() => { inflight = null; pump(); });
    }
  }

  // ---- the environment: radiance, and a CDF for importance sampling ----------------------
  async function loadEnvironment(name) {
    const r = await fetch(`/api/environment?name=${encodeURIComponent(name)}`);
    if (!r.ok) throw new Error(`environment ${name}: ${r.status}`);
    const [W, H] = (r.headers.get('X-Environment-Size') || '').split(',').map(Number);
    const rgb = new Float32Array(await r.arrayBuffer());
    if (rgb.length !== 3 * W * H) throw new Error(`environment ${name}: ${rgb.length} values for ${W}x${H}`);
    const pdf = new Float32Array(W * H), cond = new Float32Array(W * H), marg = new Float32Array(H);
    let total = 0;
    for (let j = 0; j < H; j++) {
      const s = Math.sin(((j + 0.5) / H) * Math.PI);
      let row = 0;
      for (let i = 0; i < W; i++) {
        const k = j * W + i, w = Math.max(0, 0.2126 * rgb[3 * k] + 0.7152 * rgb[3 * k + 1] + 0.0722 * rgb[3 * k + 2]) * s;
        pdf[k] = w; row += w; cond[k] = row;
      }
      for (let i = 0; i < W; i++) cond[j * W + i] = row > 0 ? cond[j * W + i] / row : (i + 1) / W;
      cond[j * W + W - 1] = 1;
      total += row;
      marg[j] = total;
    }
    for (let j = 0; j < H; j++) marg[j] = total > 0 ? marg[j] / total : (j + 1) / H;
    marg[H - 1] = 1;
    for (let k = 0; k < W * H; k++) pdf[k] = total > 0 ? (pdf[k] / total) * W * H / (2 * Math.PI * Math.PI) : 0;
    const put = (t, w, h, fmtIn, f, data) => {
      gl.bindTexture(gl.TEXTURE_2D, t);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
      gl.texImage2D(gl.TEXTURE_2D, 0, fmtIn, w, h, 0, f, gl.FLOAT, data);
      for (const p of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_2D, p, gl.NEAREST);
    };
    put(tex.envRad, W, H, gl.RGB32F, gl.RGB, rgb);
    put(tex.envPdf, W, H, gl.R32F, gl.RED, pdf);
    put(tex.envCond, W, H, gl.R32F, gl.RED, cond);
    put(tex.envMarg, H, 1, gl.R32F, gl.RED, marg);
    envInfo = { name, W, H, importance: total > 0 };
  }

  // ---- GL set-up --------------------------------------------------------------------------
  function program(vs, fs) {
    const p = gl.createProgram();
    for (const [type, src] of [[gl.VERTEX_SHADER, vs], [gl.FRAGMENT_SHADER, fs]]) {
      const s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(`shader: ${gl.getShaderInfoLog(s)}`);
      gl.attachShader(p, s);
    }
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`link: ${gl.getProgramInfoLog(p)}`);
    const u = {};
    for (let i = 0, n = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS); i < n; i++) {
      const name = gl.getActiveUniform(p, i).name;
      u[name.replace(/\[0\]$/, '')] = gl.getUniformLocation(p, name);
    }
    return { p, u };
  }
  function vao(arrays, indices) {
    const v = gl.createVertexArray();
    gl.bindVertexArray(v);
    arrays.forEach(([data, size], loc) => {
      gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, size, gl.FLOAT, false, 0, 0);
    });
    if (indices) { gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, gl.createBuffer()); gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, indices, gl.STATIC_DRAW); }
    gl.bindVertexArray(null);
    return v;
  }
  function mesh(name) {
    if (!meshes[name]) {
      const m = G.shapes.make(name);
      meshes[name] = { vao: vao([[m.positions, 3], [m.normals, 3]], m.indices), count: m.indices.length };
    }
    return meshes[name];
  }
  function target(w, h) {
    const t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, w, h, 0, gl.RGBA, gl.FLOAT, null);
    for (const p of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_2D, p, gl.NEAREST);
    const f = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, f);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, t, 0);
    return { t, f };
  }
  function targets() {
    const w = gl.canvas.width, h = gl.canvas.height;
    for (const k of ['sample', 'sumA', 'sumB']) if (fbo[k]) { gl.deleteTexture(fbo[k].t); gl.deleteFramebuffer(fbo[k].f); }
    fbo.sample = target(w, h);
    if (fbo.depth) gl.deleteRenderbuffer(fbo.depth);
    fbo.depth = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, fbo.depth);
    gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, w, h);
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, fbo.depth);
    if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) throw new Error('the float framebuffer is incomplete');
    fbo.sumA = target(w, h);
    fbo.sumB = target(w, h);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    restart();
  }
  function init(canvas) {
    gl = canvas.getContext('webgl2', { antialias: false, alpha: false, depth: false, preserveDrawingBuffer: true });
    if (!gl) return 'WebGL2 is not available in this browser';
    if (!gl.getExtension('EXT_color_buffer_float')) { gl = null; return 'WebGL2 here cannot render to float textures (EXT_color_buffer_float)'; }
    progs.sample = { mesh: program(S.mesh, S.sample), cli: program(S.quad, S.sample) };
    progs.add = program(S.quad, S.add);
    progs.display = program(S.quad, S.display);
    quadVao = vao([[new Float32Array([-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1]), 2]]);
    for (const k of ['a', 'b', 'halfA', 'halfB']) tex[k] = gl.createTexture();
    for (const k of ['envRad', 'envPdf', 'envCond', 'envMarg']) tex[k] = gl.createTexture();
    upload(tex.a, { shape: [1, 1, 1], f32: true, data: new Float32Array(3) }, tex.halfA);
    upload(tex.b, { shape: [1, 1, 1], f32: true, data: new Float32Array(3) }, tex.halfB);
    for (const k of ['envRad', 'envPdf', 'envCond', 'envMarg']) {
      gl.bindTexture(gl.TEXTURE_2D, tex[k]);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, 1, 1, 0, gl.RGBA, gl.FLOAT, new Float32Array(4));
    }
    canvas.addEventListener('webglcontextlost', (e) => { e.preventDefault(); vp.errors.push('context lost'); });
    targets();
    return null;
  }

  // ---- the camera -------------------------------------------------------------------------
  function cameraBasis() {
    if (vp.view === 'cli') return { eye: [0, 0, 1e6], right: [1, 0, 0], up: [0, 1, 0], back: [0, 0, 1] };
    const ce = Math.cos(vp.el), back = [ce * Math.sin(vp.az), Math.sin(vp.el), ce * Math.cos(vp.az)];
    const right = unit([back[2], 0, -back[0]]);
    const up = [back[1] * right[2] - back[2] * right[1], back[2] * right[0] - back[0] * right[2], back[0] * right[1] - back[1] * right[0]];
    return { eye: back.map((c) => c * vp.dist), right, up, back };
  }
  // Column-major projection × view, shifted by (jx, jy) pixels (anti-aliasing).
  function viewProj(jx, jy) {
    const { eye, right, up, back } = cameraBasis(), w = gl.canvas.width, h = gl.canvas.height;
    const f = 1 / Math.tan((30 * Math.PI) / 360), near = 0.1, far = 100, a = w / h;
    const d = (v) => -(v[0] * eye[0] + v[1] * eye[1] + v[2] * eye[2]);
    const V = [right[0], up[0], back[0], 0, right[1], up[1], back[1], 0, right[2], up[2], back[2], 0, d(right), d(up), d(back), 1];
    const P = [f / a, 0, 0, 0, 0, f, 0, 0, (2 * jx) / w, (2 * jy) / h, (far + near) / (near - far), -1, 0, 0, (2 * far * near) / (near - far), 0];
    const M = new Float32Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += P[k * 4 + r] * V[c * 4 + k];
      M[c * 4 + r] = s;
    }
    return { M, eye };
  }

  // ---- one frame: a sample, added to the sum; the display ----------------------------------
  function restart() { vp.frames = 0; schedule(); if (G.viewportUi) G.viewportUi.sync(); }
  const cap = () => (vp.env ? vp.maxFrames : LIGHT_ONLY_FRAMES);
  function renderFrame() {
    const w = gl.canvas.width, h = gl.canvas.height, k = vp.frames;
    const sub = k < 9 ? [k % 3, Math.floor(k / 3)] : [Math.floor(Math.random() * 3), Math.floor(Math.random() * 3)];
    const cli = vp.view === 'cli', pr = cli ? progs.sample.cli : progs.sample.mesh, u = pr.u;
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo.sample.f);
    gl.viewport(0, 0, w, h);
    gl.clearColor(0, 0, 0, 0);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.useProgram(pr.p);
    const unitOf = [['uTableA', gl.TEXTURE_3D, tex.a], ['uTableB', gl.TEXTURE_3D, tex.b], ['uHalfA', gl.TEXTURE_2D, tex.halfA], ['uHalfB', gl.TEXTURE_2D, tex.halfB], ['uEnvRad', gl.TEXTURE_2D, tex.envRad],
      ['uEnvPdf', gl.TEXTURE_2D, tex.envPdf], ['uEnvCond', gl.TEXTURE_2D, tex.envCond], ['uEnvMarg', gl.TEXTURE_2D, tex.envMarg]];
    unitOf.forEach(([name, kind, t], i) => { gl.activeTexture(gl.TEXTURE0 + i); gl.bindTexture(kind, t); gl.uniform1i(u[name], i); });
    const sa = vp.shapeA || [1, 1, 1], sb = vp.compare && vp.shapeB ? vp.shapeB : sa;
    gl.uniform3i(u.uShapeA, sa[0], sa[1], sa[2]);
    gl.uniform3i(u.uShapeB, sb[0], sb[1], sb[2]);
    gl.uniform1i(u.uTrilinear, vp.trilinear ? 1 : 0);
    gl.uniform1f(u.uSplit, vp.compare && vp.compareShown ? w / 2 : 1e9);
    gl.uniform1i(u.uCliView, cli ? 1 : 0);
    gl.uniform1f(u.uSize, w);
    gl.uniform2f(u.uSub, sub[0], sub[1]);
    gl.uniform1i(u.uLights, vp.lights.length);
    const dirs = new Float32Array(6), es = new Float32Array(2);
    vp.lights.slice(0, 2).forEach((l, i) => { dirs.set(unit(l.direction), 3 * i); es[i] = l.irradiance; });
    gl.uniform3fv(u.uLightDir, dirs);
    gl.uniform1fv(u.uLightE, es);
    const env = vp.env && envInfo && envInfo.name === vp.env;
    gl.uniform1i(u.uEnv, env ? 1 : 0);
    gl.uniform2i(u.uEnvSize, env ? envInfo.W : 1, env ? envInfo.H : 1);
    gl.uniform1i(u.uEnvImportance, env && envInfo.importance ? 1 : 0);
    gl.uniform1ui(u.uFrame, k);
    if (cli) {
      gl.bindVertexArray(quadVao);
      gl.drawArrays(gl.TRIANGLES, 0, 6);
    } else {
      const { M, eye } = viewProj((sub[0] + 0.5) / 3 - 0.5 + (k >= 9 ? Math.random() / 3 - 1 / 6 : 0), (sub[1] + 0.5) / 3 - 0.5 + (k >= 9 ? Math.random() / 3 - 1 / 6 : 0));
      gl.uniformMatrix4fv(u.uViewProj, false, M);
      gl.uniform3f(u.uEye, eye[0], eye[1], eye[2]);
      const m = mesh(vp.shape);
      gl.enable(gl.DEPTH_TEST);
      gl.bindVertexArray(m.vao);
      gl.drawElements(gl.TRIANGLES, m.count, gl.UNSIGNED_INT, 0);
      gl.disable(gl.DEPTH_TEST);
    }
    // sum' = sum + sample (the first frame starts from 0).
    const [from, to] = [fbo.sumA, fbo.sumB];
    if (k === 0) { gl.bindFramebuffer(gl.FRAMEBUFFER, from.f); gl.clearColor(0, 0, 0, 0); gl.clear(gl.COLOR_BUFFER_BIT); }
    gl.bindFramebuffer(gl.FRAMEBUFFER, to.f);
    gl.useProgram(progs.add.p);
    gl.activeTexture(gl.TEXTURE0); gl.bindTexture(gl.TEXTURE_2D, from.t);
    gl.uniform1i(progs.add.u.uSum, 0);
    gl.activeTexture(gl.TEXTURE1); gl.bindTexture(gl.TEXTURE_2D, fbo.sample.t);
    gl.uniform1i(progs.add.u.uSample, 1);
    gl.bindVertexArray(quadVao);
    gl.drawArrays(gl.TRIANGLES, 0, 6);
    [fbo.sumA, fbo.sumB] = [to, from];
    vp.frames = k + 1;
    display();
  }
  function display() {
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, gl.canvas.width, gl.canvas.height);
    gl.useProgram(progs.display.p);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, fbo.sumA.t);
    gl.uniform1i(progs.display.u.uSum, 0);
    gl.uniform1f(progs.display.u.uScale, vp.frames ? vp.exposure / vp.frames : 0);
    gl.uniform1f(progs.display.u.uSplit, vp.compare && vp.compareShown ? gl.canvas.width / 2 : -1);
    gl.bindVertexArray(quadVao);
    gl.drawArrays(gl.TRIANGLES, 0, 6);
    const e = gl.getError();
    if (e !== gl.NO_ERROR && vp.errors.length < 32) vp.errors.push(`GL error 0x${e.toString(16)}`);
  }

  // ---- the loop: follows the page's point, renders until converged -------------------------
  let raf = null;
  function schedule() { if (gl && raf === null) raf = requestAnimationFrame(tick); }
  function tick() {
    raf = null;
    follow();
    if (vp.latent && vp.frames < cap()) {
      const t0 = performance.now();
      renderFrame();
      vp.timings.frameMs = performance.now() - t0;
      G.viewportUi && G.viewportUi.update(vp);
      schedule();
    }
  }
  function follow() {
    const app = G.app;
    if (!app || !app.latent) return;
    if (!wanted || fmt(wanted) !== fmt(app.latent)) wanted = app.latent.slice();
    const m = app.material, n = m && m.nearest && m.nearest[0];
    const cmp = vp.compareLatent || (n && app.model ? app.model.latent[n.index] : null);
    if (cmp && (!compareWanted || fmt(cmp) !== fmt(compareWanted))) compareWanted = cmp.slice();
    pump();
  }
  setInterval(() => { if (gl) { follow(); schedule(); if (G.viewportUi) G.viewportUi.update(); } }, 100);
  function note(text) { const el = $('viewport-note'); if (el) el.textContent = text; }

  // ---- reading back ------------------------------------------------------------------------
  function readLinear() {
    const w = gl.canvas.width, h = gl.canvas.height, px = new Float32Array(4 * w * h), out = new Float32Array(3 * w * h);
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo.sumA.f);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.FLOAT, px);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    const k = vp.frames ? 1 / vp.frames : 0;
    for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) for (let c = 0; c < 3; c++) out[3 * (y * w + x) + c] = px[4 * ((h - 1 - y) * w + x) + c] * k;
    return out; // top row first, as gp-train render's .npy
  }
  function readPixels() {
    const w = gl.canvas.width, h = gl.canvas.height, px = new Uint8Array(4 * w * h), out = new Uint8Array(4 * w * h);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    for (let y = 0; y < h; y++) out.set(px.subarray(4 * (h - 1 - y) * w, 4 * (h - y) * w), 4 * y * w);
    return out;
  }

  // ---- the interface (viewport-ui.js wires the controls; these are also the test hooks) -----
  const api = {
    available: () => gl !== null,
    state: () => ({
      webgl2: gl !== null, view: vp.view, shape: vp.shape, lightMode: vp.lightMode,
      lights: vp.lights.map((l) => ({ direction: l.direction.slice(), irradiance: l.irradiance })),
      environment: vp.env, exposure: vp.exposure, full: vp.full, trilinear: vp.trilinear,
      compare: vp.compare, compareLatent: compareWanted ? compareWanted.slice() : null, compareShown: vp.compareShown !== null,
      az: vp.az, el: vp.el, dist: vp.dist, frames: vp.frames, maxFrames: cap(), converged: vp.frames >= cap(),
      latent: vp.latent ? vp.latent.slice() : null, tableShape: vp.shapeA ? vp.shapeA.slice() : null,
      pending: vp.pending || inflight !== null, size: gl ? gl.canvas.width : 0, environmentReady: !vp.env || (envInfo && envInfo.name === vp.env),
      timings: { ...vp.timings }, cacheBytes, cached: cache.size, errors: vp.errors.slice(),
    }),
    get frames() { return vp.frames; },
    get errors() { return vp.errors.slice(); },
    setShape(name) { G.shapes.make(name); vp.shape = name; restart(); },
    setView(v) { if (v !== 'cli' && v !== 'orbit') throw new Error(`setView: 'cli' or 'orbit', not ${v}`); vp.view = v; restart(); },
    setLights(list) { vp.lights = list.slice(0, 2).map((l) => ({ direction: unit(Array.from(l.direction, Number)), irradiance: Number(l.irradiance) })); vp.lightMode = 'custom'; restart(); },
    setLight(dir, irradiance = 3) { api.setLights([{ direction: dir, irradiance }]); vp.lightMode = 'single'; },
    setLightMode(mode) {
      if (mode === 'studio') vp.lights = STUDIO.map((l) => ({ ...l, direction: l.direction.slice() }));
      else if (mode === 'none') vp.lights = [];
      else if (mode === 'single') vp.lights = [vp.lights[0] || { direction: STUDIO[0].direction.slice(), irradiance: 3 }];
      vp.lightMode = mode; restart();
    },
    async setEnvironment(name) {
      vp.env = name || null;
      restart();
      if (vp.env && (!envInfo || envInfo.name !== vp.env)) { await loadEnvironment(vp.env); restart(); }
    },
    orbit(dAz, dEl) { vp.az += dAz; vp.el = Math.max(-1.5, Math.min(1.5, vp.el + dEl)); if (vp.view === 'cli') vp.view = 'orbit'; restart(); },
    zoom(factor) { vp.dist = Math.max(1.8, Math.min(12, vp.dist * factor)); restart(); },
    setExposure(x) { vp.exposure = Number(x); display(); },
    setFull(on) { vp.full = !!on; vp.compareShown = null; follow(); },
    setTrilinear(on) { vp.trilinear = !!on; restart(); },
    setCompare(on, latent) { vp.compare = !!on; vp.compareLatent = latent ? Array.from(latent, Number) : null; vp.compareShown = null; restart(); follow(); },
    setMaxFrames(n) { vp.maxFrames = Math.max(1, n | 0); schedule(); },
    setSize(n) { gl.canvas.width = gl.canvas.height = n; targets(); },
    camera: cameraBasis,
    readLinear, readPixels,
    // Renders n frames now (not waiting for animation frames), with a read-back to wait for the
    // GPU; returns ms per frame.
    benchmark(n) {
      const t0 = performance.now();
      for (let i = 0; i < n; i++) renderFrame();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
      return (performance.now() - t0) / n;
    },
  };
  G.viewport = api;

  function start() {
    const canvas = $('viewport');
    if (!canvas) return;
    let why = null;
    try { why = init(canvas); } catch (e) { gl = null; why = `the viewport failed: ${e.message}`; vp.errors.push(why); }
    if (why) { note(`${why}: the server-rendered preview stays.`); canvas.hidden = true; }
    if (window.explorer) window.explorer.viewport = api;
    if (G.viewportUi) G.viewportUi.wire(api, vp, canvas, gl !== null);
    schedule();
  }
  start();
})();
