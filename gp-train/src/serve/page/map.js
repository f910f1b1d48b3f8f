// gpbrdf explorer: the latent map — slice math, drawing and pointer input on canvas #map.
// Loaded after plots.js, before explorer.js; exposes window.gpbrdf.slice and gpbrdf.createMap.
'use strict';
(() => {
  const { prep, fieldImage } = window.gpbrdf.plots;
  const THUMB_R = 13; // CSS px radius of a training material's sphere disc

  // ---- slice math -------------------------------------------------------------------------
  // A basis is principal ('pc': rows of principal_axes about center) or coordinate ('x': unit
  // vectors about 0). Coordinate k of x is (x − origin)·vecs[k].
  function basisOf(model, kind) {
    const d = model.latent_dim;
    if (kind === 'pc') {
      const vecs = model.principal_axes || [];
      return { kind, origin: model.center || new Array(d).fill(0), vecs, n: vecs.length };
    }
    const vecs = [];
    for (let k = 0; k < d; k++) vecs.push(Array.from({ length: d }, (_, j) => (j === k ? 1 : 0)));
    return { kind, origin: new Array(d).fill(0), vecs, n: d };
  }
  function parseAxis(name) {
    const m = /^(pc|x)([1-9][0-9]*)$/.exec(String(name));
    return m ? { kind: m[1], k: Number(m[2]) - 1 } : null;
  }
  function coord(basis, x, k) {
    const v = basis.vecs[k];
    let s = 0;
    for (let j = 0; j < x.length; j++) s += (x[j] - basis.origin[j]) * v[j];
    return s;
  }
  // x with its coordinate k set to `value`, the others (for an orthonormal basis) kept.
  function withCoord(basis, x, k, value) {
    const v = basis.vecs[k], dc = value - coord(basis, x, k);
    return x.map((xj, j) => xj + dc * v[j]);
  }
  // Valid axes pair for a model: two distinct axes of one kind that the model has.
  function validAxes(model, axes) {
    if (!Array.isArray(axes) || axes.length !== 2) return false;
    const a = parseAxis(axes[0]), b = parseAxis(axes[1]);
    if (!a || !b || a.kind !== b.kind || a.k === b.k) return false;
    const n = basisOf(model, a.kind).n;
    return a.k < n && b.k < n;
  }

  // The select options: pc1…pcn (as many as principal_axes rows), then x1…xd.
  function axisOptions(model) {
    const out = [], np = (model.principal_axes || []).length;
    for (let k = 1; k <= np; k++) out.push([`pc${k}`, `pc${k} (principal)`]);
    for (let k = 1; k <= model.latent_dim; k++) out.push([`x${k}`, `x${k}`]);
    return out;
  }
  // Axes a, b after the select `changed` ('a' or 'b') changed: the other one is made of the
  // same kind and distinct, keeping its index when it can.
  function fixAxes(model, a, b, changed) {
    const pa = parseAxis(a), pb = parseAxis(b);
    if (pa.kind === pb.kind && pa.k !== pb.k) return [a, b];
    const keep = changed === 'a' ? pa : pb, other = (changed === 'a' ? pb : pa).k;
    const n = basisOf(model, keep.kind).n;
    const k = other !== keep.k && other < n ? other : (keep.k === 0 ? 1 : 0);
    return changed === 'a' ? [a, `${keep.kind}${k + 1}`] : [`${keep.kind}${k + 1}`, b];
  }

  // ---- sliders for the coordinates off the slice (same basis as the map's axes) ----------
  function createSliders(box, map, app) {
    const short = (v) => String(Number(v.toFixed(3)));
    function build() {
      const basis = map.basis(), rows = [];
      for (let k = 0; k < basis.n; k++) {
        if (map.inSlice(k)) continue;
        const cs = app.model.latent.map((y) => coord(basis, y, k)).concat([coord(basis, app.latent, k)]);
        let lo = Math.min(...cs), hi = Math.max(...cs);
        const pad = Math.max(0.15 * (hi - lo), 0.05);
        lo -= pad;
        hi += pad;
        const row = document.createElement('div'), name = `${basis.kind}${k + 1}`;
        row.className = 'slider-row';
        row.innerHTML = `<label for="slice-${name}">${name}</label><input type="range" id="slice-${name}"><output></output>`;
        const input = row.querySelector('input');
        Object.assign(input, { min: lo, max: hi, step: (hi - lo) / 1000 });
        input.dataset.k = k;
        input.setAttribute('aria-label', `${name} coordinate`);
        input.addEventListener('input', () => app.onMove(withCoord(basis, app.latent, k, Number(input.value)), 'drag'));
        input.addEventListener('change', () => app.onMove(null, 'release'));
        rows.push(row);
      }
      box.replaceChildren(...rows);
      box.hidden = rows.length === 0;
    }
    function sync() {
      const basis = map.basis();
      for (const input of box.querySelectorAll('input')) {
        const c = coord(basis, app.latent, Number(input.dataset.k));
        if (document.activeElement !== input) input.value = c;
        input.nextElementSibling.textContent = short(c);
      }
    }
    return { build, sync };
  }

  // ---- the map ------------------------------------------------------------------------------
  function createMap(canvas, app) {
    let basis = null, ia = 0, ib = 1, axes = null, extent = [-1, 1, -1, 1];
    let field = null, fieldImg = null, hover = null, drag = null, showNames = true;
    const thumbs = new Map();
    let size = 0;

    const uv = (x) => [coord(basis, x, ia), ib === null ? 0 : coord(basis, x, ib)];
    const toPx = ([u, v]) => [((u - extent[0]) / (extent[1] - extent[0])) * size, ((extent[3] - v) / (extent[3] - extent[2])) * size];
    const toUv = (px, py) => [extent[0] + (px / size) * (extent[1] - extent[0]), extent[3] - (py / size) * (extent[3] - extent[2])];
    // The latent point at slice position (u, v): x + (u − u_x)A + (v − v_x)B.
    function toLatent(u, v, x = app.latent) {
      let y = withCoord(basis, x, ia, u);
      if (ib !== null) y = withCoord(basis, y, ib, v);
      return y;
    }
    // Squared distance of y from the slice through x, over the basis's other coordinates.
    function offSlice2(y, x) {
      let s = 0;
      for (let k = 0; k < basis.n; k++) {
        if (k === ia || k === ib) continue;
        const dk = coord(basis, y, k) - coord(basis, x, k);
        s += dk * dk;
      }
      return s;
    }

    function setAxes(next, x) {
      const a = parseAxis(next[0]), b = parseAxis(next[1]);
      axes = next.slice();
      basis = basisOf(app.model, a.kind);
      ia = a.k;
      ib = b ? b.k : null;
      const pts = app.model.latent.map(uv);
      if (x) pts.push(uv(x));
      let u0 = Infinity, u1 = -Infinity, v0 = Infinity, v1 = -Infinity;
      for (const [u, v] of pts) {
        u0 = Math.min(u0, u); u1 = Math.max(u1, u);
        v0 = Math.min(v0, v); v1 = Math.max(v1, v);
      }
      if (!Number.isFinite(u0)) [u0, u1, v0, v1] = [-1, 1, -1, 1];
      let side = Math.max(u1 - u0, v1 - v0);
      if (!(side > 1e-9)) side = 2;
      side *= 1.3; // ~15 % margin on each side
      const cu = (u0 + u1) / 2, cv = (v0 + v1) / 2;
      extent = [cu - side / 2, cu + side / 2, cv - side / 2, cv + side / 2];
      field = fieldImg = null;
      draw();
    }

    function setField(f) {
      field = f;
      fieldImg = f ? fieldImage(f) : null;
      draw();
    }

    function resize() {
      size = canvas.clientWidth;
      draw();
    }

    function hitTest(px, py) {
      let best = null, bestD = Infinity;
      const consider = (p, x, what) => {
        const [qx, qy] = toPx(uv(x));
        const d = Math.hypot(qx - px, qy - py);
        if (d <= THUMB_R + 2 && d < bestD) { best = { what, x, label: p }; bestD = d; }
      };
      app.imported.forEach((m) => m.latent && consider(m.name, m.latent, 'imported'));
      if (!best) app.model.latent.forEach((x, i) => consider(app.model.names[i], x, 'training'));
      return best;
    }

    // A name with a white halo, flipped to the left of its point near the right edge.
    function label(ctx, text, x, y, bold, ink = '#333', gap = 0) {
      ctx.font = `${bold ? '600 ' : ''}11px system-ui, sans-serif`;
      const w = ctx.measureText(text).width;
      ctx.textAlign = 'left';
      if (gap && x + w > size - 2) x -= w + 2 * gap;
      ctx.lineWidth = 3;
      ctx.strokeStyle = 'rgba(255,255,255,0.9)';
      ctx.strokeText(text, x, y);
      ctx.fillStyle = bold ? '#000' : ink;
      ctx.fillText(text, x, y);
    }

    function drawGrid(ctx) {
      const span = extent[1] - extent[0];
      const step = Math.pow(10, Math.floor(Math.log10(span / 4)));
      const nice = span / step > 20 ? step * 5 : span / step > 8 ? step * 2 : step;
      const tick = (text, x, y) => {
        ctx.lineWidth = 3;
        ctx.strokeStyle = 'rgba(255,255,255,0.8)';
        ctx.strokeText(text, x, y);
        ctx.fillStyle = '#777';
        ctx.fillText(text, x, y);
        ctx.lineWidth = 1;
      };
      ctx.lineWidth = 1;
      ctx.font = '10px system-ui, sans-serif';
      for (let t = Math.ceil(extent[0] / nice) * nice; t <= extent[1]; t += nice) {
        const [px] = toPx([t, 0]);
        ctx.strokeStyle = Math.abs(t) < nice / 2 ? '#c9c9c2' : '#ecece8';
        ctx.beginPath(); ctx.moveTo(Math.round(px) + 0.5, 0); ctx.lineTo(Math.round(px) + 0.5, size); ctx.stroke();
        ctx.textAlign = 'center'; ctx.textBaseline = 'bottom';
        tick(String(Number(t.toPrecision(3))), px, size - 2);
      }
      for (let t = Math.ceil(extent[2] / nice) * nice; t <= extent[3]; t += nice) {
        const [, py] = toPx([0, t]);
        ctx.strokeStyle = Math.abs(t) < nice / 2 ? '#c9c9c2' : '#ecece8';
        ctx.beginPath(); ctx.moveTo(0, Math.round(py) + 0.5); ctx.lineTo(size, Math.round(py) + 0.5); ctx.stroke();
        ctx.textAlign = 'left'; ctx.textBaseline = 'middle';
        tick(String(Number(t.toPrecision(3))), 3, py);
      }
      ctx.textBaseline = 'bottom';
      label(ctx, `${axes[0]} →`, size - 4, size - 14, true, '#000', 1);
      ctx.textBaseline = 'top';
      if (axes[1]) label(ctx, `↑ ${axes[1]}`, 22, 4, true);
    }

    function draw() {
      if (!basis || !app.latent) return;
      const { ctx } = prep(canvas);
      size = canvas.clientWidth;
      ctx.fillStyle = '#fbfbf9';
      ctx.fillRect(0, 0, size, size);
      if (fieldImg && field && String(field.axes) === String(axes)) {
        const [x0, y0] = toPx([field.extent[0], field.extent[3]]), [x1, y1] = toPx([field.extent[1], field.extent[2]]);
        ctx.imageSmoothingEnabled = true;
        ctx.globalAlpha = 0.9;
        ctx.drawImage(fieldImg, x0, y0, x1 - x0, y1 - y0);
        ctx.globalAlpha = 1;
      }
      drawGrid(ctx);
      const x = app.latent, side = extent[1] - extent[0];
      // the path segment
      if (app.path) {
        const [ax, ay] = toPx(uv(app.model.latent[app.path[0]])), [bx, by] = toPx(uv(app.model.latent[app.path[1]]));
        ctx.setLineDash([5, 4]);
        ctx.strokeStyle = '#7a5cc7';
        ctx.lineWidth = 1.5;
        ctx.beginPath(); ctx.moveTo(ax, ay); ctx.lineTo(bx, by); ctx.stroke();
        ctx.setLineDash([]);
      }
      // training points, farthest from the slice first; faded with that distance
      const order = app.model.latent.map((y, i) => ({ i, y, off: offSlice2(y, x) })).sort((p, q) => q.off - p.off);
      const fade = (off) => Math.max(0.25, Math.exp(-off / Math.pow(0.2 * side, 2)));
      ctx.textAlign = 'left';
      ctx.textBaseline = 'middle';
      for (const { i, y, off } of order) {
        const [px, py] = toPx(uv(y));
        ctx.globalAlpha = fade(off);
        const img = thumbs.get(i);
        ctx.save();
        ctx.beginPath(); ctx.arc(px, py, THUMB_R, 0, 2 * Math.PI);
        if (img) {
          ctx.clip();
          ctx.imageSmoothingEnabled = true;
          ctx.drawImage(img, px - THUMB_R, py - THUMB_R, 2 * THUMB_R, 2 * THUMB_R);
        } else {
          ctx.fillStyle = '#d8d8d2';
          ctx.fill();
        }
        ctx.restore();
        ctx.strokeStyle = hover && hover.label === app.model.names[i] ? '#000' : 'rgba(60,60,60,0.6)';
        ctx.lineWidth = 1;
        ctx.beginPath(); ctx.arc(px, py, THUMB_R, 0, 2 * Math.PI); ctx.stroke();
        ctx.globalAlpha = 1;
        if (showNames) label(ctx, app.model.names[i], px + THUMB_R + 3, py, false, fade(off) < 0.6 ? '#8a8a85' : '#333', THUMB_R + 3);
      }
      // imported measurements: orange diamonds
      for (const m of app.imported) {
        if (!m.latent) continue;
        const [px, py] = toPx(uv(m.latent));
        ctx.fillStyle = '#f08c00';
        ctx.strokeStyle = '#6b3d00';
        ctx.lineWidth = 1.5;
        ctx.beginPath();
        ctx.moveTo(px, py - 9); ctx.lineTo(px + 9, py); ctx.lineTo(px, py + 9); ctx.lineTo(px - 9, py);
        ctx.closePath(); ctx.fill(); ctx.stroke();
        label(ctx, m.name, px + 12, py, true, '#000', 12);
      }
      // hovered name on top
      if (hover) {
        const [px, py] = toPx(uv(hover.x));
        label(ctx, hover.label, px + THUMB_R + 3, py, true, '#000', THUMB_R + 3);
      }
      // the current point
      const [cx, cy] = toPx(uv(x));
      ctx.strokeStyle = '#fff';
      ctx.lineWidth = 4;
      ctx.beginPath(); ctx.arc(cx, cy, 7, 0, 2 * Math.PI); ctx.stroke();
      ctx.strokeStyle = '#c2185b';
      ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(cx, cy, 7, 0, 2 * Math.PI); ctx.stroke();
      ctx.beginPath();
      ctx.moveTo(cx - 12, cy); ctx.lineTo(cx - 4, cy); ctx.moveTo(cx + 4, cy); ctx.lineTo(cx + 12, cy);
      ctx.moveTo(cx, cy - 12); ctx.lineTo(cx, cy - 4); ctx.moveTo(cx, cy + 4); ctx.lineTo(cx, cy + 12);
      ctx.stroke();
    }

    // ---- pointer and keyboard ----
    const pos = (e) => {
      const r = canvas.getBoundingClientRect();
      return [e.clientX - r.left, e.clientY - r.top];
    };
    const latentAt = (px, py) => toLatent(...toUv(px, py));
    canvas.addEventListener('pointerdown', (e) => {
      if (!basis || e.button !== 0) return;
      const [px, py] = pos(e);
      canvas.setPointerCapture(e.pointerId);
      drag = { px, py, moved: false, hit: hitTest(px, py) };
      if (!drag.hit) app.onMove(latentAt(px, py), 'drag');
      e.preventDefault();
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!basis) return;
      const [px, py] = pos(e);
      const [u, v] = toUv(px, py);
      if (drag) {
        if (!drag.moved && Math.hypot(px - drag.px, py - drag.py) > 3) drag.moved = true;
        if (drag.moved) app.onMove(latentAt(px, py), 'drag');
      } else {
        const h = hitTest(px, py);
        if ((h && h.label) !== (hover && hover.label)) { hover = h; draw(); }
        canvas.style.cursor = h ? 'pointer' : 'crosshair';
      }
      app.onHover(`${axes[0]} ${u.toFixed(3)}, ${axes[1] || ''} ${ib === null ? '' : v.toFixed(3)}${hover ? ` — ${hover.label}` : ''}`);
    });
    const end = (e, cancelled) => {
      if (!drag) return;
      const d = drag;
      drag = null;
      if (canvas.hasPointerCapture(e.pointerId)) canvas.releasePointerCapture(e.pointerId);
      if (!cancelled && !d.moved && d.hit) app.onMove(d.hit.x.slice(), 'final');
      else app.onMove(null, 'release');
    };
    canvas.addEventListener('pointerup', (e) => end(e, false));
    canvas.addEventListener('pointercancel', (e) => end(e, true));
    canvas.addEventListener('pointerleave', () => {
      if (hover && !drag) { hover = null; draw(); }
    });
    canvas.addEventListener('keydown', (e) => {
      const k = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] }[e.key];
      if (!k || !basis) return;
      e.preventDefault();
      const s = (e.shiftKey ? 0.1 : 0.01) * (extent[1] - extent[0]);
      const [u, v] = uv(app.latent);
      app.onMove(toLatent(u + k[0] * s, v + k[1] * s), 'drag');
    });
    new ResizeObserver(resize).observe(canvas);

    return {
      setAxes, setField, draw, resize, uv, toLatent,
      latentToMap: (x) => toPx(uv(x)),
      mapToLatent: (px, py) => latentAt(px, py),
      basis: () => basis,
      inSlice: (k) => k === ia || k === ib,
      extent: () => extent.slice(),
      axes: () => axes.slice(),
      setThumb: (i, img) => { thumbs.set(i, img); draw(); },
      setNames: (on) => { showNames = on; draw(); },
      // The coordinates of x off the slice, as a key: the field changes only when they do.
      offKey: (x) => {
        const out = [];
        for (let k = 0; k < basis.n; k++) if (k !== ia && k !== ib) out.push(coord(basis, x, k));
        return out.join(',');
      },
    };
  }

  window.gpbrdf.slice = { basisOf, parseAxis, coord, withCoord, validAxes, axisOptions, fixAxes };
  window.gpbrdf.createSliders = createSliders;
  window.gpbrdf.createMap = createMap;
})();
