// gpbrdf explorer: the page's state, requests and panels (docs/EXPLORER.md). Uses plots.js and
// map.js (window.gpbrdf); exposes the test hooks window.explorer = {state(), setLatent(array)}
// and its state as window.gpbrdf.app (which viewport.js follows).
'use strict';
(() => {
  const G = window.gpbrdf, { slice, plots } = G;
  const $ = (id) => document.getElementById(id);
  const FULL = 256, SMALL = 64, THUMB = 48, NEIGH = 64, STOP_MS = 150;

  const app = {
    model: null, latent: null, axes: ['pc1', 'pc2'], path: null, imported: [],
    previewLatent: null, previewSize: 0, material: null,
    onMove: (x, mode) => move(x, mode), onHover: (t) => { $('readout').textContent = t; },
  };
  let map = null, sliders = null, loading = true;
  G.app = app;

  // ---- requests: counted (busy), errors reported, 503 retried -----------------------------------
  let inflight = 0;
  const timers = new Set();
  const channels = [];
  function busy() {
    return loading || inflight > 0 || timers.size > 0 || channels.some((c) => c.pending()) || queue.size() > 0;
  }
  function showBusy() { $('busy').hidden = !busy(); }
  function later(fn, ms) {
    const id = setTimeout(() => { timers.delete(id); fn(); showBusy(); }, ms);
    timers.add(id);
    return id;
  }
  function cancel(id) { if (id != null) { clearTimeout(id); timers.delete(id); } }

  const sleep = (ms, signal) => new Promise((ok, fail) => {
    const t = setTimeout(ok, ms);
    if (signal) signal.addEventListener('abort', () => { clearTimeout(t); fail(new DOMException('aborted', 'AbortError')); });
  });
  async function api(url, { as = 'json', method = 'GET', body, signal, headers } = {}) {
    inflight++;
    showBusy();
    try {
      for (let attempt = 0; ; attempt++) {
        const r = await fetch(url, { method, body, signal, headers });
        if (r.status === 503 && attempt < 10) {
          await sleep(1000 * (Number(r.headers.get('Retry-After')) || 1) + 200 * Math.random(), signal);
          continue;
        }
        if (!r.ok) {
          let msg = `${r.status} ${r.statusText}`;
          try { const j = await r.json(); if (j && j.error) msg = j.error; } catch (_) { /* not JSON */ }
          throw new Error(msg);
        }
        if (as === 'image') return await createImageBitmap(await r.blob(), { premultiplyAlpha: 'none', colorSpaceConversion: 'none' });
        return await r.json();
      }
    } finally {
      inflight--;
      showBusy();
    }
  }
  function report(err, what) {
    if (err && err.name === 'AbortError') return;
    status(`${what}: ${err && err.message ? err.message : err}`, true);
  }
  function status(text, isError) {
    Object.assign($('status'), { textContent: text, title: text, className: `status ${isError ? 'error' : 'info'}` });
  }

  // One request at a time; while it runs, the latest call waits and the ones before it are dropped.
  function channel(run, what) {
    let running = false, next = null;
    const go = (arg) => {
      if (running) { next = { arg }; showBusy(); return; }
      running = true;
      let job; // started now, so that a request it makes is numbered before any later one
      try { job = Promise.resolve(run(arg)); } catch (e) { job = Promise.reject(e); }
      job.catch((e) => report(e, what)).finally(() => {
        running = false;
        if (next) { const n = next; next = null; go(n.arg); } else showBusy();
      });
    };
    go.pending = () => next !== null;
    go.clear = () => { next = null; };
    channels.push(go);
    return go;
  }

  // Thumbnails: a few at a time so they never crowd out the preview; stale jobs are skipped.
  const queue = {
    jobs: [], active: 0,
    size() { return this.jobs.length + this.active; },
    push(job, front) { if (front) this.jobs.unshift(job); else this.jobs.push(job); this.pump(); },
    pump() {
      while (this.active < 3 && this.jobs.length) {
        const job = this.jobs.shift();
        if (job.stale && job.stale()) continue;
        this.active++;
        job.run().catch((e) => report(e, job.what)).finally(() => { this.active--; this.pump(); showBusy(); });
      }
      showBusy();
    },
  };

  const fmt = (x) => x.map(String).join(',');
  const renderUrl = (x, size) => `/api/render.png?latent=${fmt(x)}&size=${size}`;
  const short = (v, n = 4) => (Number.isFinite(v) ? String(Number(v.toFixed(n))) : String(v));
  function sci(v) {
    if (!Number.isFinite(v)) return String(v);
    if (v === 0) return '0';
    return Math.abs(v) >= 1e-3 && Math.abs(v) < 1e4 ? String(Number(v.toPrecision(4))) : v.toExponential(3);
  }

  // ---- preview ------------------------------------------------------------------------------
  let renderSeq = 0, shownSeq = 0, finalCtl = null, stopTimer = null, lastCommit = null;
  function showPreview(img, x, size, seq) {
    if (seq < shownSeq) return;
    shownSeq = seq;
    const ctx = $('preview').getContext('2d');
    ctx.imageSmoothingEnabled = size !== FULL; // the full one 1:1, the small one scaled up
    ctx.imageSmoothingQuality = 'high';
    ctx.drawImage(img, 0, 0, FULL, FULL);
    app.previewLatent = x;
    app.previewSize = size;
    $('preview-caption').textContent = size === FULL ? 'current' : 'current (preview…)';
  }
  const small = channel(async (x) => {
    const seq = ++renderSeq;
    showPreview(await api(renderUrl(x, SMALL), { as: 'image' }), x, SMALL, seq);
  }, 'preview');

  // The current point moves: 'drag' renders a small preview now and the full one when the
  // pointer rests; 'final' commits at once; 'release' (x null) commits the point as it is.
  function move(x, mode) {
    if (x) setCurrent(x);
    if (mode !== 'drag') return commit(mode === 'final');
    small(app.latent.slice());
    cancel(stopTimer);
    stopTimer = later(() => commit(false), STOP_MS);
    scheduleUrl();
    return Promise.resolve();
  }
  function setCurrent(x) {
    app.latent = x.slice();
    map.draw();
    syncControls();
  }
  function commit(force) {
    cancel(stopTimer);
    stopTimer = null;
    const x = app.latent.slice(), key = fmt(x);
    if (!force && key === lastCommit) { showBusy(); return Promise.resolve(); }
    lastCommit = key;
    small.clear();
    if (finalCtl) finalCtl.abort();
    const ctl = finalCtl = new AbortController(), signal = ctl.signal;
    const seq = ++renderSeq;
    const shown = fullRender(x, signal).then((img) => showPreview(img, x, FULL, seq)).catch((e) => report(e, 'render'));
    api(`/api/material?latent=${key}`, { signal }).then((m) => { if (!signal.aborted) showMaterial(m); }).catch((e) => report(e, 'material'));
    lobe(x);
    neighbours(x, signal);
    refreshField();
    updateUrl();
    return shown;
  }
  // Full-size renders of the last few points (the nearest material is often the current one).
  const fullCache = new Map();
  function fullRender(x, signal) {
    const key = fmt(x);
    if (fullCache.has(key)) return Promise.resolve(fullCache.get(key));
    return api(renderUrl(x, FULL), { as: 'image', signal }).then((img) => {
      fullCache.set(key, img);
      if (fullCache.size > 16) fullCache.delete(fullCache.keys().next().value);
      return img;
    });
  }

  // ---- material panel -------------------------------------------------------------------------
  function showMaterial(m) {
    app.material = m;
    $('sigma').textContent = sci(m.sigma);
    $('negative-energy').textContent = sci(m.negative_energy);
    $('error-bound').textContent = sci(m.error_bound_max);
    plots.weights($('weights'), m.weights);
    plots.nearest($('nearest'), m.nearest, (n) => move(app.model.latent[n.index], 'final'));
    plots.albedo($('albedo'), m);
    const first = m.nearest[0];
    if (!first) return;
    $('nearest-caption').textContent = `nearest: ${first.name}`;
    const draw = (img) => { const ctx = $('nearest-preview').getContext('2d'); ctx.imageSmoothingEnabled = false; ctx.drawImage(img, 0, 0); };
    fullRender(app.model.latent[first.index]).then((img) => { if (app.material === m) draw(img); })
      .catch((e) => report(e, 'nearest render'));
  }

  const lobe = channel(async (x) => {
    const ti = $('theta-i').value;
    const data = await api(`/api/lobe?latent=${fmt(x)}&theta_i=${ti}`);
    plots.lobe($('lobe'), data);
  }, 'lobe');

  // ---- neighbourhood ----------------------------------------------------------------------
  let neighbourGen = 0;
  function neighbours(x, signal) {
    const gen = ++neighbourGen, ext = map.extent(), step = 0.1 * (ext[1] - ext[0]);
    app.neighbours = [];
    const [u, v] = map.uv(x), axes = map.axes();
    $('step-note').textContent = `(step ${short(step, 3)})`;
    const spots = [[`−${axes[0]}`, u - step, v], [`+${axes[0]}`, u + step, v]];
    if (axes[1]) spots.push([`−${axes[1]}`, u, v - step], [`+${axes[1]}`, u, v + step]);
    const cells = $('neighbours').children;
    spots.forEach(([name, uu, vv], k) => {
      const y = app.neighbours[k] = map.toLatent(uu, vv, x), cell = cells[k];
      cell.querySelector('span').textContent = name;
      cell.onclick = () => move(y, 'final');
      cell.title = `go to ${name}: ${y.map((c) => short(c)).join(', ')}`;
      queue.push({
        what: 'neighbour render',
        stale: () => gen !== neighbourGen,
        run: async () => {
          const img = await api(renderUrl(y, NEIGH), { as: 'image', signal });
          if (gen !== neighbourGen) return;
          const ctx = cell.querySelector('canvas').getContext('2d');
          ctx.drawImage(img, 0, 0);
        },
      }, true);
    });
  }

  // ---- map: axes, sliders, background -------------------------------------------------------
  function setAxes(axes) {
    app.axes = axes.slice();
    $('axis-u').value = axes[0];
    $('axis-v').value = axes[1];
    map.setAxes(axes, app.latent);
    sliders.build();
    syncControls();
    plots.legend($('legend'), '', null);
    lastField = null;
  }
  function pickAxes(changed) {
    setAxes(slice.fixAxes(app.model, $('axis-u').value, $('axis-v').value, changed));
    refreshField();
    updateUrl();
  }
  function syncControls() {
    sliders.sync();
    if (document.activeElement !== $('latent-input')) $('latent-input').value = app.latent.map((c) => short(c, 5)).join(', ');
    $('download-merl').href = `/api/bake?latent=${fmt(app.latent)}`;
  }

  let lastField = null, fieldCtl = null;
  function refreshField() {
    const layer = $('layer').value;
    if (layer === 'none') {
      if (fieldCtl) fieldCtl.abort();
      lastField = null;
      map.setField(null);
      plots.legend($('legend'), '', null);
      return;
    }
    const axes = map.axes(), ext = map.extent();
    const key = `${layer}|${axes}|${ext}|${map.offKey(app.latent)}`;
    if (key === lastField) return;
    lastField = key;
    if (fieldCtl) fieldCtl.abort();
    const ctl = fieldCtl = new AbortController();
    const n = layer === 'sigma' ? 64 : 32;
    const url = `/api/field?latent=${fmt(app.latent)}&axes=${axes}&extent=${ext.map(String).join(',')}&n=${n}&layer=${layer}`;
    api(url, { signal: ctl.signal }).then((f) => {
      if (ctl.signal.aborted) return;
      f.axes = axes;
      f.layer = f.layer || layer;
      f.extent = f.extent || ext;
      map.setField(f);
      const label = { sigma: 'σ(x)', negative_energy: 'negative energy', albedo_excess: 'albedo above contributors' };
      plots.legend($('legend'), label[layer] || layer, f);
    }).catch((e) => { lastField = null; report(e, 'background'); });
  }

  // ---- address bar --------------------------------------------------------------------------
  let urlTimer = null;
  function updateUrl() {
    clearTimeout(urlTimer);
    urlTimer = null;
    const layer = $('layer').value;
    const q = `?latent=${fmt(app.latent)}&axes=${app.axes.join(',')}${layer === 'none' ? '' : `&layer=${layer}`}`;
    if (location.search !== q) history.replaceState(null, '', q);
  }
  function scheduleUrl() { if (!urlTimer) urlTimer = setTimeout(updateUrl, 300); }
  function readUrl() {
    const q = new URLSearchParams(location.search), notes = [];
    let latent = null, axes = null;
    if (q.has('latent')) {
      const x = parseLatent(q.get('latent'));
      if (x) latent = x; else notes.push(`ignored latent=${q.get('latent')} (need ${app.model.latent_dim} finite numbers)`);
    }
    if (q.has('axes')) {
      const a = q.get('axes').split(',');
      if (slice.validAxes(app.model, a)) axes = a; else notes.push(`ignored axes=${q.get('axes')}`);
    }
    if (q.has('layer')) {
      const known = [...$('layer').options].filter((o) => !o.disabled).map((o) => o.value);
      if (known.includes(q.get('layer'))) $('layer').value = q.get('layer');
      else notes.push(`ignored layer=${q.get('layer')}`);
    }
    if (notes.length) status(notes.join('; '), true);
    return { latent, axes };
  }
  const NUMBER = /^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/;
  function parseLatent(text) {
    const parts = String(text).split(',').map((s) => s.trim());
    if (parts.length !== app.model.latent_dim || !parts.every((p) => NUMBER.test(p))) return null;
    const x = parts.map(Number);
    return x.every(Number.isFinite) ? x : null;
  }

  // ---- latent input, export --------------------------------------------------------------
  async function applyInput() {
    const text = $('latent-input').value.trim(), x = parseLatent(text);
    $('latent-error').textContent = '';
    if (x) { move(x, 'final'); return; }
    // Let the server name the problem (the 400 message names the parameter).
    try {
      await api(`/api/material?latent=${encodeURIComponent(text.replace(/\s+/g, ''))}`);
      $('latent-error').textContent = `need ${app.model.latent_dim} comma-separated numbers`;
    } catch (e) {
      $('latent-error').textContent = e.message;
      status(e.message, true);
    }
  }
  async function copy(text, what) {
    const box = $('copy-fallback'), area = $('copy-text');
    area.value = text;
    try {
      await navigator.clipboard.writeText(text);
      status(`copied ${what}`, false);
      box.hidden = true;
    } catch (_) {
      box.hidden = false;
      $('copy-note').textContent = `The clipboard is not available here: select the ${what} below and copy it.`;
      area.focus();
      area.select();
      status(`copy ${what} by hand (clipboard unavailable)`, false);
    }
  }
  const xml = (s) => String(s).replace(/&/g, '&amp;').replace(/"/g, '&quot;').replace(/</g, '&lt;').replace(/>/g, '&gt;');
  const mitsuba = () => `<bsdf type="gpbrdf">\n    <string name="model" value="${xml(app.model.file)}"/>\n    <string name="latent" value="${fmt(app.latent)}"/>\n</bsdf>`;

  // ---- import -----------------------------------------------------------------------------
  let importChain = Promise.resolve();
  // Each file gets its entry at once (latent null until the projection answers; a failed one
  // is taken out again and stays listed as failed).
  function importFiles(files) {
    for (const file of files) {
      const entry = { name: file.name, latent: null, error: null, nearest_material: null };
      app.imported.push(entry);
      const li = document.createElement('li');
      li.className = 'pending';
      li.textContent = `${file.name} — projecting…`;
      $('imported').append(li);
      importChain = importChain.then(() => projectFile(file, entry, li));
    }
  }
  async function projectFile(file, entry, li) {
    try {
      const r = await api(`/api/project?name=${encodeURIComponent(file.name)}`, {
        method: 'POST', body: file, headers: { 'Content-Type': 'application/octet-stream' },
      });
      const p = Array.isArray(r) ? r[0] : r;
      Object.assign(entry, { error: p.error, nearest_material: p.nearest_material, latent: p.latent.slice() });
      li.className = '';
      li.innerHTML = '<button type="button" class="link"></button> <span class="hint"></span>';
      li.querySelector('button').textContent = entry.name;
      li.querySelector('button').addEventListener('click', () => move(entry.latent.slice(), 'final'));
      li.querySelector('.hint').textContent = `error ${sci(entry.error)}, nearest ${entry.nearest_material}`;
      li.title = `latent ${fmt(entry.latent)}`;
      map.draw();
      status(`projected ${entry.name}`, false);
    } catch (e) {
      app.imported.splice(app.imported.indexOf(entry), 1);
      li.className = 'failed';
      li.textContent = `${file.name} — ${e.message}`;
      report(e, `import ${file.name}`);
    }
  }
  function wireDrop() {
    let depth = 0;
    const zone = $('dropzone');
    const hasFiles = (e) => e.dataTransfer && Array.from(e.dataTransfer.types || []).includes('Files');
    // Capture on window: sees drops on any element of the page.
    window.addEventListener('dragenter', (e) => { if (hasFiles(e)) { depth++; zone.hidden = false; } }, true);
    window.addEventListener('dragleave', () => { if (--depth <= 0) { depth = 0; zone.hidden = true; } }, true);
    window.addEventListener('dragover', (e) => {
      e.preventDefault(); // without it a drop opens the file in the tab
      if (e.dataTransfer) e.dataTransfer.dropEffect = 'copy';
    }, true);
    window.addEventListener('drop', (e) => {
      e.preventDefault();
      depth = 0;
      zone.hidden = true;
      const files = e.dataTransfer ? Array.from(e.dataTransfer.files || []) : [];
      if (files.length) importFiles(files);
    }, true);
  }

  // ---- set-up ------------------------------------------------------------------------------
  function wire() {
    $('axis-u').addEventListener('change', () => pickAxes('a'));
    $('axis-v').addEventListener('change', () => pickAxes('b'));
    $('layer').addEventListener('change', () => { refreshField(); updateUrl(); });
    $('show-names').addEventListener('change', (e) => map.setNames(e.target.checked));
    $('latent-input').addEventListener('keydown', (e) => { if (e.key === 'Enter') { e.preventDefault(); applyInput(); } });
    $('latent-input').addEventListener('input', () => { $('latent-error').textContent = ''; });
    $('theta-i').addEventListener('input', () => {
      $('theta-i-value').textContent = `${$('theta-i').value}°`;
      lobe(app.latent.slice());
    });
    const along = () => {
      const t = Number($('path-t').value), a = app.model.latent[app.path[0]], b = app.model.latent[app.path[1]];
      $('path-t-value').textContent = t.toFixed(3);
      return a.map((ak, k) => (1 - t) * ak + t * b[k]);
    };
    const pathPick = () => {
      app.path = [Number($('path-a').value), Number($('path-b').value)];
      map.draw();
    };
    $('path-a').addEventListener('change', pathPick);
    $('path-b').addEventListener('change', pathPick);
    $('path-t').addEventListener('input', () => move(along(), 'drag'));
    $('path-t').addEventListener('change', () => move(along(), 'release'));
    $('copy-latent').addEventListener('click', () => copy(fmt(app.latent), 'latent vector'));
    $('copy-mitsuba').addEventListener('click', () => copy(mitsuba(), 'Mitsuba snippet'));
    $('import-file').addEventListener('change', (e) => { importFiles(Array.from(e.target.files)); e.target.value = ''; });
    $('status').addEventListener('click', () => { $('status').textContent = ''; $('status').className = 'status'; });
    wireDrop();
  }

  async function start() {
    wire();
    plots.albedo($('albedo'), null);
    plots.lobe($('lobe'), null);
    let model;
    try {
      model = await api('/api/model');
    } catch (e) {
      loading = false;
      report(e, 'model');
      showBusy();
      return;
    }
    app.model = model;
    document.title = `gpbrdf explorer — ${model.file}`;
    $('model-file').textContent = model.file;
    map = G.createMap($('map'), app);
    for (const id of ['axis-u', 'axis-v']) $(id).replaceChildren(...slice.axisOptions(model).map(([v, t]) => new Option(t, v)));
    sliders = G.createSliders($('sliders'), map, app);
    const names = model.names.map((n, i) => new Option(n, String(i)));
    $('path-a').replaceChildren(...names.map((o) => o.cloneNode(true)));
    $('path-b').replaceChildren(...names);
    if (model.names.length > 1) $('path-b').value = '1';
    app.path = model.names.length > 1 ? [0, 1] : null;
    // Plausibility layers are for the linear space (elsewhere nothing goes negative, and the
    // albedo attachment is only interpolated).
    for (const o of $('layer').options) o.disabled = !['none', 'sigma'].includes(o.value) && model.space !== 'linear';
    const fromUrl = readUrl();
    app.latent = fromUrl.latent || (model.latent[0] ? model.latent[0].slice() : model.center.slice());
    const np = (model.principal_axes || []).length;
    let axes = fromUrl.axes || (np >= 2 ? ['pc1', 'pc2'] : ['x1', 'x2']);
    if (!slice.validAxes(model, axes)) axes = model.latent_dim >= 2 ? ['x1', 'x2'] : ['x1', ''];
    setAxes(axes);
    loading = false;
    // Thumbnails once the first preview is in: on a busy server it comes first.
    move(app.latent, 'final').finally(() => model.latent.forEach((x, i) => queue.push({
      what: `thumbnail of ${model.names[i]}`,
      run: async () => map.setThumb(i, await api(renderUrl(x, THUMB), { as: 'image' })),
    })));
  }

  window.explorer = {
    state: () => ({
      latent: app.latent ? app.latent.slice() : null,
      axes: app.axes.slice(),
      previewLatent: app.previewLatent ? app.previewLatent.slice() : null,
      previewSize: app.previewSize,
      busy: busy(),
      imported: app.imported.map((m) => ({ ...m, latent: m.latent && m.latent.slice() })),
    }),
    // The CSS pixel in #map of a latent point (projected onto the slice), and back.
    latentToMap: (x) => map.latentToMap(Array.from(x, Number)),
    mapToLatent: (px, py) => map.mapToLatent(px, py),
    setLatent: (array) => {
      if (!app.model) throw new Error('the model is not loaded yet');
      const x = Array.from(array, Number);
      if (x.length !== app.model.latent_dim || !x.every(Number.isFinite)) {
        throw new Error(`setLatent: need ${app.model.latent_dim} finite numbers`);
      }
      move(x, 'final');
    },
  };
  start();
})();
