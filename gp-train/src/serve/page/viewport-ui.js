// gpbrdf explorer: the viewport's controls and pointer (viewport.js calls wire()): drag to
// orbit, Shift+drag (or drag the light's dot) to move the light, wheel to zoom; the selects,
// exposure, full-resolution and compare toggles; the readout. Exposes window.gpbrdf.viewportUi.
'use strict';
(() => {
  const G = window.gpbrdf = window.gpbrdf || {};
  const $ = (id) => document.getElementById(id);
  let api = null, vp = null, canvas = null;

  // The light's direction from a point of the canvas (CSS px): where it points on the sphere
  // that fills the view, in the camera's frame.
  function lightFrom(ex, ey) {
    const r = canvas.getBoundingClientRect();
    let x = (ex / r.width) * 2 - 1, y = 1 - (ey / r.height) * 2;
    const l2 = x * x + y * y;
    if (l2 > 0.998) { const l = Math.sqrt(l2 / 0.998); x /= l; y /= l; }
    const z = Math.sqrt(Math.max(0, 1 - x * x - y * y));
    const { right, up, back } = api.camera();
    return [0, 1, 2].map((k) => x * right[k] + y * up[k] + z * back[k]);
  }
  // The dot on the canvas where the light comes from (hidden when it is behind the object).
  function placeDot() {
    const dot = $('viewport-light');
    if (!dot) return;
    const l = vp.lights.length === 1 ? vp.lights[0].direction : null;
    if (!l || !api.available()) { dot.hidden = true; return; }
    const { right, up, back } = api.camera();
    const d = (a) => a[0] * l[0] + a[1] * l[1] + a[2] * l[2];
    if (d(back) < 0) { dot.hidden = true; return; }
    const r = canvas.getBoundingClientRect(), box = canvas.parentElement.getBoundingClientRect();
    dot.hidden = false;
    dot.style.left = `${r.left - box.left + ((d(right) + 1) / 2) * r.width}px`;
    dot.style.top = `${r.top - box.top + ((1 - d(up)) / 2) * r.height}px`;
  }

  function pointer() {
    let drag = null;
    const start = (e, light) => {
      e.preventDefault();
      drag = { x: e.clientX, y: e.clientY, light, id: e.pointerId };
      canvas.setPointerCapture(e.pointerId);
      if (light) moveLight(e);
    };
    const moveLight = (e) => {
      const r = canvas.getBoundingClientRect();
      const E = vp.lights.length === 1 ? vp.lights[0].irradiance : 3;
      api.setLight(lightFrom(e.clientX - r.left, e.clientY - r.top), E);
      sync();
    };
    canvas.addEventListener('pointerdown', (e) => start(e, e.shiftKey));
    const dot = $('viewport-light');
    if (dot) dot.addEventListener('pointerdown', (e) => { e.stopPropagation(); start(e, true); });
    canvas.addEventListener('pointermove', (e) => {
      if (!drag || e.pointerId !== drag.id) return;
      if (drag.light) { moveLight(e); return; }
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag.x = e.clientX; drag.y = e.clientY;
      if (dx || dy) { api.orbit(-dx * 0.01, dy * 0.01); sync(); }
    });
    const end = () => { drag = null; };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      if (vp.view === 'cli') api.setView('orbit');
      api.zoom(Math.exp(e.deltaY * 0.001));
      sync();
    }, { passive: false });
  }

  // The controls show the state (after a hook or a drag changed it).
  function sync() {
    const set = (id, v) => { const el = $(id); if (el && document.activeElement !== el) el.value = v; };
    set('viewport-view', vp.view);
    set('viewport-shape', vp.shape);
    set('viewport-lights', ['studio', 'single', 'none'].includes(vp.lightMode) ? vp.lightMode : 'single');
    set('viewport-env', vp.env || 'none');
    const f = $('viewport-full'), c = $('viewport-compare');
    if (f) f.checked = vp.full;
    if (c) c.checked = vp.compare;
    placeDot();
  }
  function update() {
    const out = $('viewport-readout');
    if (!out) return;
    const s = api.state(), t = s.timings;
    const shape = s.tableShape ? s.tableShape.join('×') : '–';
    out.textContent = `${s.frames}/${s.maxFrames} frames · table ${shape}${s.pending ? ' (loading…)' : ''}`
      + (t.frameMs != null ? ` · ${t.frameMs.toFixed(1)} ms/frame` : '');
    placeDot();
  }

  function wire(a, state, c, ok) {
    api = a; vp = state; canvas = c;
    const panel = $('viewport-controls');
    if (!ok) { if (panel) panel.hidden = true; return; }
    const on = (id, ev, fn) => { const el = $(id); if (el) el.addEventListener(ev, fn); };
    const shapes = $('viewport-shape');
    if (shapes) shapes.replaceChildren(...G.shapes.names.map((n) => new Option(n, n)));
    const envs = $('viewport-env');
    const names = (G.app && G.app.model && G.app.model.environments) || ['sky', 'dome'];
    if (envs) envs.replaceChildren(new Option('none', 'none'), ...names.map((n) => new Option(n, n)));
    on('viewport-view', 'change', (e) => api.setView(e.target.value));
    on('viewport-shape', 'change', (e) => api.setShape(e.target.value));
    on('viewport-lights', 'change', (e) => { api.setLightMode(e.target.value); sync(); });
    on('viewport-env', 'change', (e) => api.setEnvironment(e.target.value === 'none' ? null : e.target.value)
      .catch((err) => { $('viewport-note').textContent = err.message; }));
    on('viewport-exposure', 'input', (e) => {
      const x = 2 ** Number(e.target.value);
      $('viewport-exposure-value').textContent = `×${x.toPrecision(3)}`;
      api.setExposure(x);
    });
    on('viewport-full', 'change', (e) => api.setFull(e.target.checked));
    on('viewport-compare', 'change', (e) => api.setCompare(e.target.checked));
    pointer();
    sync();
  }

  G.viewportUi = { wire, update: () => { if (api) update(); }, sync: () => { if (api) sync(); } };
})();
