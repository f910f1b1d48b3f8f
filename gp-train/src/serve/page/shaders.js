// gpbrdf explorer: the viewport's GLSL (WebGL2, GLSL ES 3.00). The BRDF lookup is gp-core's
// (geometry.rs HalfDiff::from_directions, table.rs TableShape::coordinates, bin_of,
// trilinear_blend) in f32; the shading follows gp-train/src/picture/render.rs (docs/EXPLORER.md,
// "The viewport"). Exposes window.gpbrdf.shaders = {mesh, quad, sample, add, display}.
'use strict';
(() => {
  const G = window.gpbrdf = window.gpbrdf || {};

  // The vertex stage of the mesh views: world position and normal out.
  const mesh = `#version 300 es
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
uniform mat4 uViewProj;
out vec3 vPos;
out vec3 vNormal;
void main() {
  vPos = aPos;
  vNormal = aNormal;
  gl_Position = uViewProj * vec4(aPos, 1.0);
}`;

  // A full-screen triangle pair (CLI view, accumulation, display).
  const quad = `#version 300 es
layout(location = 0) in vec2 aPos;
out vec3 vPos;
out vec3 vNormal;
void main() {
  vPos = vec3(0.0);
  vNormal = vec3(0.0, 0.0, 1.0);
  gl_Position = vec4(aPos, 0.0, 1.0);
}`;

  // One Monte Carlo sample per pixel of the radiance (directional lights exactly, the
  // environment by multiple importance sampling: one direction from the environment's CDF, one
  // cosine-weighted, one from the material's half-angle sampler; balance heuristic).
  const sample = `#version 300 es
precision highp float;
precision highp int;
precision highp sampler3D;
in vec3 vPos;
in vec3 vNormal;
out vec4 outColor;

const float PI = 3.14159265358979;
const float HALF_PI = 1.57079632679490;

uniform highp sampler3D uTableA;   // width φd, height θd, depth θh; RGB
uniform highp sampler3D uTableB;   // the compare material (split screen)
uniform ivec3 uShapeA;             // (T, D, P) = (θh, θd, φd) bins
uniform ivec3 uShapeB;
uniform highp sampler2D uHalfA;    // T x 2: row 0 the inclusive CDF over θh bins, row 1 each
uniform highp sampler2D uHalfB;    // bin's probability / (Δθh 2π) (viewport.js halfSampler)
uniform int uTrilinear;
uniform float uSplit;              // pixels left of it use table A, right of it B (compare mode)

uniform int uCliView;              // 1: gp-train render's orthographic sphere
uniform float uSize;               // the image's size in pixels (CLI view)
uniform vec2 uSub;                 // sub-sample (sx, sy) of 3 x 3 (CLI view)
uniform vec3 uEye;                 // camera position (mesh views)

uniform int uLights;
uniform vec3 uLightDir[2];         // unit, towards the light, world frame
uniform float uLightE[2];          // irradiance at normal incidence

uniform int uEnv;                  // 1: environment light
uniform highp sampler2D uEnvRad;   // W x H linear RGB, row 0 up (+y)
uniform highp sampler2D uEnvPdf;   // texel probability x W H / (2 π²): divide by sin θ
uniform highp sampler2D uEnvCond;  // per row, the inclusive CDF over columns
uniform highp sampler2D uEnvMarg;  // H x 1, the inclusive CDF over rows
uniform ivec2 uEnvSize;
uniform int uEnvImportance;        // 0: the environment has no light to importance-sample
uniform uint uFrame;

// ---- random numbers: PCG hash of pixel and frame ---------------------------------------
uint pcg(uint v) {
  uint s = v * 747796405u + 2891336453u;
  uint w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
  return (w >> 22u) ^ w;
}
uint seed;
float rnd() { seed = pcg(seed); return float(seed >> 8u) * (1.0 / 16777216.0); }

// ---- the table lookup (gp-core) ---------------------------------------------------------
float finiteOr0(float x) { return (isnan(x) || isinf(x)) ? 0.0 : x; }
int clampIndex(float x, int n) {
  if (x <= 0.0) return 0;
  if (x >= float(n - 1)) return n - 1;
  return int(x);
}
vec3 fetchBin(highp sampler3D t, int ith, int itd, int ipd) {
  return texelFetch(t, ivec3(ipd, itd, ith), 0).rgb;
}
// f(ωo, ωi) in the local frame (z = normal); 0 below the horizon.
vec3 brdf(highp sampler3D t, ivec3 shape, vec3 wo, vec3 wi) {
  if (dot(wi, wi) == 0.0 || dot(wo, wo) == 0.0) return vec3(0.0);
  wi = normalize(wi);
  wo = normalize(wo);
  if (wi.z <= 0.0 || wo.z <= 0.0) return vec3(0.0);
  vec3 h = normalize(wi + wo);
  float sinH = sqrt(h.x * h.x + h.y * h.y), cosH = h.z;
  float cp = 1.0, sp = 0.0;
  if (sinH > 0.0) { cp = h.x / sinH; sp = h.y / sinH; }
  float x1 = wi.x * cp + wi.y * sp;
  float y1 = -wi.x * sp + wi.y * cp;
  vec3 d = vec3(x1 * cosH - wi.z * sinH, y1, x1 * sinH + wi.z * cosH);
  float thetaH = atan(sinH, cosH);
  float dxy = sqrt(d.x * d.x + d.y * d.y);
  float thetaD = atan(dxy, d.z);
  float phiD = (d.x == 0.0 && d.y == 0.0) ? 0.0 : atan(d.y, d.x);
  int T = shape.x, D = shape.y, P = shape.z;
  float u = thetaH > 0.0 ? sqrt(thetaH / HALF_PI) * float(T) : 0.0;
  float v = thetaD / HALF_PI * float(D);
  float phi = phiD < 0.0 ? phiD + PI : phiD;
  float w = phi / PI * float(P);
  u = finiteOr0(u); v = finiteOr0(v); w = finiteOr0(w);
  if (uTrilinear == 0) {
    vec3 c = fetchBin(t, clampIndex(u, T), clampIndex(v, D), clampIndex(w, P));
    return max(c, vec3(0.0)); // a missing bin (< 0) is 0
  }
  // clamped_pair (θh, θd), wrapped_pair (φd)
  int h0 = clampIndex(u, T), h1 = h0; float fh = 0.0;
  if (!(h0 + 1 >= T || u <= 0.0)) { h1 = h0 + 1; fh = u - float(h0); }
  int d0 = clampIndex(v, D), d1 = d0; float fd = 0.0;
  if (!(d0 + 1 >= D || v <= 0.0)) { d1 = d0 + 1; fd = v - float(d0); }
  int p0 = clampIndex(w, P), p1 = (p0 + 1) % P;
  float fp = clamp(w - float(p0), 0.0, 1.0);
  vec3 sum = vec3(0.0), weight = vec3(0.0);
  for (int k = 0; k < 8; k++) {
    float wh = (k & 4) != 0 ? fh : 1.0 - fh;
    float wd = (k & 2) != 0 ? fd : 1.0 - fd;
    float wp = (k & 1) != 0 ? fp : 1.0 - fp;
    float wt = wh * wd * wp;
    if (wt == 0.0) continue;
    vec3 s = fetchBin(t, (k & 4) != 0 ? h1 : h0, (k & 2) != 0 ? d1 : d0, (k & 1) != 0 ? p1 : p0);
    vec3 ok = vec3(greaterThanEqual(s, vec3(0.0)));
    sum += ok * wt * s;
    weight += ok * wt;
  }
  return vec3(weight.x > 0.0 ? sum.x / weight.x : 0.0,
              weight.y > 0.0 ? sum.y / weight.y : 0.0,
              weight.z > 0.0 ? sum.z / weight.z : 0.0);
}

// ---- the environment (render.rs Environment::radiance: nearest texel) --------------------
ivec2 envTexel(vec3 w) {
  float theta = acos(clamp(w.y, -1.0, 1.0));
  float phi = atan(w.x, -w.z);
  float u = (phi / (2.0 * PI) + 0.5) * float(uEnvSize.x);
  float v = theta / PI * float(uEnvSize.y);
  return ivec2(min(int(max(u, 0.0)), uEnvSize.x - 1), min(int(max(v, 0.0)), uEnvSize.y - 1));
}
vec3 envRadiance(vec3 w) { return texelFetch(uEnvRad, envTexel(w), 0).rgb; }
float envPdf(vec3 w) {
  float s = sqrt(max(0.0, 1.0 - w.y * w.y));
  return s > 0.0 ? texelFetch(uEnvPdf, envTexel(w), 0).r / s : 0.0;
}
// The first index whose inclusive CDF value exceeds r (binary search over texelFetch).
int searchRow(float r) {
  int lo = 0, hi = uEnvSize.y - 1;
  for (int i = 0; i < 16 && lo < hi; i++) {
    int mid = (lo + hi) / 2;
    if (texelFetch(uEnvMarg, ivec2(mid, 0), 0).r > r) hi = mid; else lo = mid + 1;
  }
  return lo;
}
int searchCol(int row, float r) {
  int lo = 0, hi = uEnvSize.x - 1;
  for (int i = 0; i < 16 && lo < hi; i++) {
    int mid = (lo + hi) / 2;
    if (texelFetch(uEnvCond, ivec2(mid, row), 0).r > r) hi = mid; else lo = mid + 1;
  }
  return lo;
}
vec3 sampleEnv(float r1, float r2, float r3, float r4) {
  int row = searchRow(r1), col = searchCol(row, r2);
  float theta = (float(row) + r3) / float(uEnvSize.y) * PI;
  float phi = ((float(col) + r4) / float(uEnvSize.x) - 0.5) * 2.0 * PI;
  return vec3(sin(theta) * sin(phi), cos(theta), -sin(theta) * cos(phi));
}

// ---- the material's half-angle sampler: θh bin from a CDF, θh uniform in it, φh uniform --
// (θh bin i spans ((i / T)², ((i + 1) / T)²) · π/2, gp-core's mapping.)
float binEdge(int i, int T) { float a = float(i) / float(T); return a * a * HALF_PI; }
vec3 sampleHalf(highp sampler2D hs, int T, float r1, float r2, float r3) {
  int lo = 0, hi = T - 1;
  for (int i = 0; i < 16 && lo < hi; i++) {
    int mid = (lo + hi) / 2;
    if (texelFetch(hs, ivec2(mid, 0), 0).r > r1) hi = mid; else lo = mid + 1;
  }
  float a = binEdge(lo, T), b = binEdge(lo + 1, T);
  float th = a + r2 * (b - a), ph = 2.0 * PI * r3;
  return vec3(sin(th) * cos(ph), sin(th) * sin(ph), cos(th));
}
// The density of ωi (solid angle) that sampleHalf + reflection about h gives, local frame.
float halfPdf(highp sampler2D hs, int T, vec3 wo, vec3 wi) {
  vec3 h = wo + wi;
  if (dot(h, h) == 0.0) return 0.0;
  h = normalize(h);
  float oh = dot(wo, h), th = acos(clamp(h.z, -1.0, 1.0)), s = sin(th);
  if (oh <= 0.0 || h.z <= 0.0 || s <= 0.0) return 0.0;
  int i = clampIndex(sqrt(th / HALF_PI) * float(T), T);
  return texelFetch(hs, ivec2(i, 1), 0).r / s / (4.0 * oh);
}

// ---- shading: the local frame of render.rs ------------------------------------------------
vec3 shade(highp sampler3D t, highp sampler2D hs, ivec3 shape, vec3 n, vec3 view) {
  vec3 c = cross(vec3(0.0, 1.0, 0.0), n);
  if (dot(c, c) < 1e-12) c = cross(vec3(1.0, 0.0, 0.0), n); // n along ±y (meshes only)
  vec3 tg = normalize(c);
  vec3 bt = cross(n, tg);
  mat3 toLocal = transpose(mat3(tg, bt, n));
  mat3 toWorld = mat3(tg, bt, n);
  vec3 wo = toLocal * view;
  vec3 sum = vec3(0.0);
  for (int i = 0; i < 2; i++) {
    if (i >= uLights) break;
    vec3 wi = toLocal * uLightDir[i];
    if (wi.z <= 0.0) continue;
    sum += brdf(t, shape, wo, wi) * wi.z * uLightE[i];
  }
  if (uEnv == 1 && wo.z > 0.0) {
    // Three directions, each weighted by the balance heuristic: f L cos / (pc + pe + pm).
    bool envIs = uEnvImportance == 1;
    // Cosine-weighted.
    float r = rnd(), ph = 2.0 * PI * rnd();
    vec3 wi = vec3(sqrt(r) * cos(ph), sqrt(r) * sin(ph), sqrt(max(0.0, 1.0 - r)));
    vec3 ww = toWorld * wi;
    float pc = wi.z / PI;
    if (pc > 0.0) {
      float p = pc + (envIs ? envPdf(ww) : 0.0) + halfPdf(hs, shape.x, wo, wi);
      sum += brdf(t, shape, wo, wi) * envRadiance(ww) * wi.z / p;
    }
    // The environment's CDF.
    if (envIs) {
      vec3 we = sampleEnv(rnd(), rnd(), rnd(), rnd());
      vec3 wl = toLocal * we;
      float pe = envPdf(we);
      if (wl.z > 0.0 && pe > 0.0) {
        float p = pe + wl.z / PI + halfPdf(hs, shape.x, wo, wl);
        sum += brdf(t, shape, wo, wl) * envRadiance(we) * wl.z / p;
      }
    }
    // The material's half angle, ωi the mirror of ωo about it.
    vec3 h = sampleHalf(hs, shape.x, rnd(), rnd(), rnd());
    vec3 wm = 2.0 * dot(wo, h) * h - wo;
    float pm = halfPdf(hs, shape.x, wo, wm);
    if (wm.z > 0.0 && pm > 0.0) {
      vec3 wmw = toWorld * wm;
      float p = pm + wm.z / PI + (envIs ? envPdf(wmw) : 0.0);
      sum += brdf(t, shape, wo, wm) * envRadiance(wmw) * wm.z / p;
    }
  }
  return sum;
}

void main() {
  seed = pcg(uint(gl_FragCoord.x) + 65536u * uint(gl_FragCoord.y)) ^ pcg(uFrame * 9781u + 1u);
  vec3 n, view;
  if (uCliView == 1) {
    // render.rs pixel_uv: pixel (x, y), top row first; sub-sample (sx, sy) of 3 x 3.
    float x = floor(gl_FragCoord.x), y = uSize - 1.0 - floor(gl_FragCoord.y);
    float u = (x + (uSub.x + 0.5) / 3.0) / uSize * 2.0 - 1.0;
    float v = 1.0 - (y + (uSub.y + 0.5) / 3.0) / uSize * 2.0;
    float r2 = u * u + v * v;
    if (r2 >= 1.0) { outColor = vec4(0.0, 0.0, 0.0, 1.0); return; }
    n = vec3(u, v, sqrt(1.0 - r2));
    view = vec3(0.0, 0.0, 1.0);
  } else {
    n = normalize(vNormal);
    view = normalize(uEye - vPos);
  }
  vec3 c = gl_FragCoord.x < uSplit ? shade(uTableA, uHalfA, uShapeA, n, view) : shade(uTableB, uHalfB, uShapeB, n, view);
  outColor = vec4(c, 1.0);
}`;

  // sum' = sum + sample (ping-pong: float blending is an extension).
  const add = `#version 300 es
precision highp float;
uniform highp sampler2D uSum;
uniform highp sampler2D uSample;
out vec4 outColor;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  outColor = texelFetch(uSum, p, 0) + texelFetch(uSample, p, 0);
}`;

  // The tone map of gp-train render (render.rs tone_map): Reinhard, gamma 1/2.2, 8 bits.
  const display = `#version 300 es
precision highp float;
uniform highp sampler2D uSum;
uniform float uScale;   // exposure / frames
uniform float uSplit;   // draws the split line in compare mode (< 0: none)
out vec4 outColor;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  vec3 x = texelFetch(uSum, p, 0).rgb * uScale;
  vec3 o;
  for (int c = 0; c < 3; c++) {
    float v = x[c];
    float m = (isnan(v) || isinf(v)) ? 0.0 : max(v, 0.0) / (1.0 + max(v, 0.0));
    o[c] = clamp(floor(pow(m, 1.0 / 2.2) * 255.0 + 0.5), 0.0, 255.0) / 255.0;
  }
  if (uSplit >= 0.0 && abs(gl_FragCoord.x - uSplit) < 0.5) o = vec3(0.8);
  outColor = vec4(o, 1.0);
}`;

  G.shaders = { mesh, quad, sample, add, display };
})();
