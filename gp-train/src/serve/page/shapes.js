// gpbrdf explorer: the viewport's geometry, generated in code: a sphere, a torus and a
// shader-ball-like lathe with concave grooves. Each is {positions, normals, indices} (unit
// normals, counter-clockwise triangles seen from outside), about the size of the unit sphere.
// Exposes window.gpbrdf.shapes = {names, make(name)}.
'use strict';
(() => {
  const G = window.gpbrdf = window.gpbrdf || {};

  // A (rows + 1) x (cols + 1) grid of vertices from f(i / rows, j / cols) -> [p, n].
  function grid(rows, cols, f) {
    const positions = [], normals = [], indices = [];
    for (let i = 0; i <= rows; i++) {
      for (let j = 0; j <= cols; j++) {
        const [p, n] = f(i / rows, j / cols);
        const l = Math.hypot(n[0], n[1], n[2]) || 1;
        positions.push(p[0], p[1], p[2]);
        normals.push(n[0] / l, n[1] / l, n[2] / l);
      }
    }
    const at = (i, j) => i * (cols + 1) + j;
    for (let i = 0; i < rows; i++) {
      for (let j = 0; j < cols; j++) {
        indices.push(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1));
      }
    }
    return { positions: new Float32Array(positions), normals: new Float32Array(normals), indices: new Uint32Array(indices) };
  }

  // Unit sphere; rows run from the top (+y) down, columns around y.
  function sphere(rows = 96, cols = 192) {
    return grid(rows, cols, (a, b) => {
      const th = a * Math.PI, ph = b * 2 * Math.PI;
      const n = [Math.sin(th) * Math.sin(ph), Math.cos(th), Math.sin(th) * Math.cos(ph)];
      return [n, n];
    });
  }

  // Torus of radii 0.72 and 0.3, tilted 60° about x towards the camera.
  function torus(R = 0.72, r = 0.3, rows = 96, cols = 192) {
    const c = Math.cos(Math.PI / 3), s = Math.sin(Math.PI / 3);
    const tilt = (v) => [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]];
    return grid(rows, cols, (a, b) => {
      const ph = b * 2 * Math.PI, th = -a * 2 * Math.PI; // around the tube, outwards first
      const ring = [Math.sin(ph), 0, Math.cos(ph)];
      const n = [Math.cos(th) * ring[0], Math.sin(th), Math.cos(th) * ring[2]];
      const p = [R * ring[0] + r * n[0], r * n[1], R * ring[2] + r * n[2]];
      return [tilt(p), tilt(n)];
    });
  }

  // A surface of revolution about y through the profile [(radius, height)] (from the top of the
  // axis down to the bottom of it), normals from the profile's tangent.
  function lathe(profile, cols = 160) {
    const m = profile.length - 1;
    const tangent = (i) => {
      const a = profile[Math.max(0, i - 1)], b = profile[Math.min(m, i + 1)];
      return [b[0] - a[0], b[1] - a[1]];
    };
    return grid(m, cols, (a, b) => {
      const i = Math.round(a * m), ph = b * 2 * Math.PI;
      const [r, y] = profile[i], [dr, dy] = tangent(i);
      const nr = -dy, ny = dr; // the outward normal of a profile going downwards
      const sp = Math.sin(ph), cp = Math.cos(ph);
      return [[r * sp, y, r * cp], [nr * sp, ny, nr * cp]];
    });
  }

  // A shader ball: a sphere with two grooves cut round it (concave), on a neck and a stand.
  function ball() {
    const profile = [];
    const R = 0.62, cy = 0.28, grooves = [0.6, -0.15], N = 240;
    // The ball from its top down to where the neck starts.
    const end = Math.PI - 0.55;
    for (let k = 0; k <= N; k++) {
      const t = (k / N) * end;
      let r = R;
      for (const g of grooves) r -= 0.07 * Math.exp(-(((t - Math.acos(g)) / 0.07) ** 2));
      profile.push([r * Math.sin(t), cy + r * Math.cos(t)]);
    }
    // The neck: a concave curve down to the stand.
    const [r0, y0] = profile[profile.length - 1];
    for (let k = 1; k <= 30; k++) {
      const s = k / 30;
      profile.push([r0 + (0.26 - r0) * s - 0.06 * Math.sin(Math.PI * s), y0 + (-0.7 - y0) * s]);
    }
    // The stand: a flat-topped disc with a rounded rim, then its flat bottom.
    const top = -0.7, rim = 0.72, thick = 0.2;
    for (let k = 1; k <= 12; k++) profile.push([0.26 + (rim - 0.08 - 0.26) * (k / 12), top]);
    for (let k = 1; k <= 24; k++) {
      const a = Math.PI / 2 - (k / 24) * Math.PI;
      profile.push([rim - 0.08 + 0.08 * Math.cos(a), top - thick / 2 + (thick / 2) * Math.sin(a)]);
    }
    for (let k = 1; k <= 12; k++) profile.push([(rim - 0.08) * (1 - k / 12), top - thick]);
    return lathe(profile);
  }

  const makers = { sphere, torus, ball };
  const cache = new Map();
  G.shapes = {
    names: Object.keys(makers),
    make(name) {
      if (!makers[name]) throw new Error(`no shape ${name} (${Object.keys(makers).join(', ')})`);
      if (!cache.has(name)) cache.set(name, makers[name]());
      return cache.get(name);
    },
  };
})();
