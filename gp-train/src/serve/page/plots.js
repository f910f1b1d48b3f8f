// gpbrdf explorer: small charts (directional albedo, polar lobe), colour maps and the map legend.
// Loaded before map.js and explorer.js; everything lives in window.gpbrdf.plots.
'use strict';
(() => {
  const RGB = ['#d1352b', '#2e9a3a', '#2f5fd0'];
  const INK = '#333', GRID = '#e2e2de', FAINT = '#888';

  // Sizes a canvas's backing store to its CSS box and the device pixel ratio; draws in CSS px.
  function prep(canvas) {
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth || canvas.width, h = canvas.clientHeight || canvas.height;
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      canvas.width = Math.round(w * dpr);
      canvas.height = Math.round(h * dpr);
    }
    const ctx = canvas.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    ctx.font = '11px system-ui, sans-serif';
    ctx.lineJoin = 'round';
    return { ctx, w, h };
  }

  // Sequential colour maps, light at 0 so that names and thumbnails stay readable on top.
  const MAPS = {
    sigma: [[255, 255, 255], [232, 241, 249], [203, 223, 240], [166, 197, 226], [128, 167, 208], [96, 135, 184]],
    negative_energy: [[255, 255, 255], [253, 233, 223], [250, 201, 181], [241, 153, 127], [219, 100, 82], [181, 52, 45]],
    albedo_excess: [[255, 255, 255], [254, 240, 217], [253, 212, 158], [253, 187, 132], [252, 141, 89], [215, 48, 31]],
  };
  function colour(layer, t) {
    const stops = MAPS[layer] || MAPS.sigma;
    t = Math.min(1, Math.max(0, Number.isFinite(t) ? t : 0)) * (stops.length - 1);
    const i = Math.min(stops.length - 2, Math.floor(t)), f = t - i;
    return stops[i].map((c, k) => Math.round(c + f * (stops[i + 1][k] - c)));
  }

  // The value range a layer's colours span: σ is 0 to 1; the negative energy share and the
  // albedo excess 0 to their largest value on the grid (at least 1e-6 so that an all-zero
  // field stays white).
  function range(layer, values) {
    if (layer === 'sigma') return [0, 1];
    let hi = 0;
    for (const v of values) if (Number.isFinite(v) && v > hi) hi = v;
    return [0, Math.max(hi, 1e-6)];
  }

  // The field as a K × K image (row 0 at the top, as /api/field orders it).
  function fieldImage(field) {
    const n = field.n, [lo, hi] = range(field.layer, field.values);
    const c = document.createElement('canvas');
    c.width = n;
    c.height = n;
    const ctx = c.getContext('2d'), img = ctx.createImageData(n, n);
    for (let k = 0; k < n * n; k++) {
      const [r, g, b] = colour(field.layer, (field.values[k] - lo) / (hi - lo));
      img.data.set([r, g, b, 255], 4 * k);
    }
    ctx.putImageData(img, 0, 0);
    return c;
  }

  function fmt(v) {
    if (v === 0) return '0';
    const a = Math.abs(v);
    if (a >= 1e4 || a < 1e-3) return v.toExponential(1);
    return String(Number(v.toPrecision(3)));
  }

  function legend(canvas, label, field) {
    const { ctx, w, h } = prep(canvas);
    if (!field) return;
    const [lo, hi] = range(field.layer, field.values);
    const x0 = 4, x1 = w - 4, bar = 10;
    for (let x = x0; x < x1; x++) {
      const [r, g, b] = colour(field.layer, (x - x0) / (x1 - x0 - 1));
      ctx.fillStyle = `rgb(${r},${g},${b})`;
      ctx.fillRect(x, 2, 1, bar);
    }
    ctx.strokeStyle = '#999';
    ctx.strokeRect(x0 - 0.5, 1.5, x1 - x0 + 1, bar + 1);
    ctx.fillStyle = INK;
    ctx.textBaseline = 'top';
    ctx.textAlign = 'left';
    ctx.fillText(fmt(lo), x0, bar + 5);
    ctx.textAlign = 'right';
    ctx.fillText(fmt(hi), x1, bar + 5);
    ctx.textAlign = 'center';
    ctx.fillText(label, (x0 + x1) / 2, bar + 5);
    void h;
  }

  function message(ctx, w, h, text) {
    ctx.fillStyle = FAINT;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    ctx.fillText(text, w / 2, h / 2);
  }

  // Directional albedo against θo: one curve per channel.
  function albedo(canvas, material) {
    const { ctx, w, h } = prep(canvas);
    if (!material || !material.albedo || !material.albedo.length) {
      message(ctx, w, h, material ? 'no albedo' : '…');
      return;
    }
    const th = material.albedo_theta_o, a = material.albedo;
    let top = 1;
    for (const row of a) for (const v of row) if (Number.isFinite(v)) top = Math.max(top, v * 1.05);
    const L = 34, R = w - 8, T = 16, B = h - 26;
    const X = (t) => L + (t / 90) * (R - L), Y = (v) => B - (v / top) * (B - T);
    ctx.strokeStyle = GRID;
    ctx.fillStyle = FAINT;
    ctx.lineWidth = 1;
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    const step = top > 2 ? 0.5 : 0.25;
    for (let v = 0; v <= top + 1e-9; v += step) {
      ctx.beginPath();
      ctx.moveTo(L, Math.round(Y(v)) + 0.5);
      ctx.lineTo(R, Math.round(Y(v)) + 0.5);
      ctx.stroke();
      ctx.fillText(String(v), L - 4, Y(v));
    }
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (let t = 0; t <= 90; t += 30) {
      ctx.beginPath();
      ctx.moveTo(Math.round(X(t)) + 0.5, T);
      ctx.lineTo(Math.round(X(t)) + 0.5, B);
      ctx.stroke();
      ctx.fillText(`${t}°`, X(t), B + 4);
    }
    ctx.fillStyle = INK;
    ctx.textAlign = 'left';
    ctx.fillText('directional albedo vs θo', L, 1);
    ctx.lineWidth = 1.6;
    for (let c = 0; c < 3; c++) {
      ctx.strokeStyle = RGB[c];
      ctx.beginPath();
      a.forEach((row, k) => (k ? ctx.lineTo : ctx.moveTo).call(ctx, X(th[k]), Y(row[c])));
      ctx.stroke();
    }
  }

  // The BRDF in the plane of incidence, log-scaled radius over four decades, light from the
  // left at θi (ωi = (−sin θi, 0, cos θi)), mirror direction at +θi.
  function lobe(canvas, data) {
    const { ctx, w, h } = prep(canvas);
    if (!data || !data.rgb || !data.rgb.length) {
      message(ctx, w, h, data ? 'no lobe' : '…');
      return;
    }
    let hi = 0;
    for (const row of data.rgb) for (const v of row) if (Number.isFinite(v) && v > hi) hi = v;
    const cx = w / 2, cy = h - 14, R = Math.min(w / 2 - 10, h - 30);
    if (!(hi > 0)) {
      message(ctx, w, h, 'zero in this plane');
      return;
    }
    const top = Math.ceil(Math.log10(hi)), decades = 4, bottom = top - decades;
    const rad = (v) => (v > 0 ? Math.max(0, (Math.log10(v) - bottom) / decades) * R : 0);
    const at = (deg, r) => [cx + r * Math.sin((deg * Math.PI) / 180), cy - r * Math.cos((deg * Math.PI) / 180)];
    ctx.lineWidth = 1;
    ctx.strokeStyle = GRID;
    ctx.fillStyle = FAINT;
    ctx.textAlign = 'left';
    ctx.textBaseline = 'bottom';
    for (let k = 1; k <= decades; k++) {
      ctx.beginPath();
      ctx.arc(cx, cy, (k / decades) * R, Math.PI, 2 * Math.PI);
      ctx.stroke();
      ctx.fillText(`1e${bottom + k}`, cx + (k / decades) * R - 18, cy + 12);
    }
    for (let deg = -90; deg <= 90; deg += 30) {
      ctx.beginPath();
      ctx.moveTo(cx, cy);
      ctx.lineTo(...at(deg, R));
      ctx.stroke();
    }
    const ti = data.theta_i;
    ctx.setLineDash([4, 3]);
    ctx.strokeStyle = '#b0b0a8';
    ctx.beginPath();
    ctx.moveTo(cx, cy);
    ctx.lineTo(...at(ti, R));
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.strokeStyle = '#e08a00';
    ctx.lineWidth = 2;
    const [lx, ly] = at(-ti, R);
    ctx.beginPath();
    ctx.moveTo(lx, ly);
    ctx.lineTo(cx, cy);
    ctx.stroke();
    ctx.fillStyle = '#e08a00';
    ctx.beginPath();
    ctx.arc(lx, ly, 3.5, 0, 2 * Math.PI);
    ctx.fill();
    ctx.lineWidth = 1.6;
    for (let c = 0; c < 3; c++) {
      ctx.strokeStyle = RGB[c];
      ctx.beginPath();
      data.theta_o.forEach((t, k) => (k ? ctx.lineTo : ctx.moveTo).call(ctx, ...at(t, rad(data.rgb[k][c]))));
      ctx.stroke();
    }
    ctx.fillStyle = INK;
    ctx.textAlign = 'left';
    ctx.textBaseline = 'top';
    ctx.fillText(`BRDF, plane of incidence, θi = ${ti}°`, 4, 1);
  }

  // ---- the material panel's lists ----
  const short = (v) => (Number.isFinite(v) ? String(Number(v.toFixed(3))) : String(v));
  // Kriging weights as bars scaled to the largest |w|; negative ones red.
  function weights(ol, list) {
    const top = Math.max(1e-12, ...list.map((w) => Math.abs(w.weight)));
    ol.replaceChildren(...list.map((w) => {
      const li = document.createElement('li');
      li.innerHTML = '<span class="name"></span><span class="bar"><i></i></span><span class="num"></span>';
      li.querySelector('.name').textContent = w.name;
      li.title = `${w.name}: weight ${w.weight}`;
      const bar = li.querySelector('i');
      bar.style.width = `${(100 * Math.abs(w.weight)) / top}%`;
      if (w.weight < 0) bar.className = 'neg';
      li.querySelector('.num').textContent = short(w.weight);
      return li;
    }));
  }
  // Nearest training materials as buttons calling go(entry).
  function nearest(ol, list, go) {
    ol.replaceChildren(...list.map((n) => {
      const li = document.createElement('li'), b = document.createElement('button'), d = document.createElement('span');
      b.type = 'button';
      b.className = 'link';
      b.textContent = n.name;
      b.title = `go to ${n.name}`;
      b.addEventListener('click', () => go(n));
      d.className = 'num';
      d.textContent = short(n.distance);
      d.title = 'latent distance';
      li.append(b, d);
      return li;
    }));
  }

  window.gpbrdf = window.gpbrdf || {};
  window.gpbrdf.plots = { prep, colour, fieldImage, legend, albedo, lobe, fmt, RGB, weights, nearest };
})();
