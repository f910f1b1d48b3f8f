//! The WebGL2 viewport (docs/EXPLORER.md, "The viewport"): in the CLI view its accumulated
//! linear radiance matches `gp-train render --npy` (one directional light; then the dome
//! environment, converged progressively); orbiting, moving the light, changing the shape and
//! dragging the latent point each change the frame; no WebGL error.

use std::path::Path;
use std::time::{Duration, Instant};

use gp_train::io::npy::read_npy;
use serde_json::{json, Value};

use crate::common::ok;
use crate::common::server::Server;
use crate::common::webdriver::base64::base64_decode;
use crate::common::webdriver::wait_until;
use crate::page::{model_info, note, s, Explorer, POLL};

/// The viewport's size in the comparisons (small: the CLI's debug render is slow).
const SIZE: usize = 64;
/// The directional light of the comparison.
pub const LIGHT: [f64; 3] = [0.3, 0.5, 0.8];
/// Relative RMSE allowed with directional lights (f16 table, f32 shader arithmetic).
const LIGHT_RMSE: f64 = 0.02;
/// The dome at ENV_SPP: both images are unbiased Monte Carlo estimates (the viewport's ENV_SPP
/// frames of three MIS directions per pixel, the CLI's 16 × 16 cosine strata per sub-pixel), so
/// pixel by pixel they differ by noise falling as 1/√spp. A bias (a mapping, pdf or weighting
/// error) survives averaging over ENV_BLOCK × ENV_BLOCK pixel blocks, noise does not: the
/// block images must agree to ENV_BLOCK_RMSE and the disc's totals to ENV_MEAN.
const ENV_SPP: u64 = 256;
const ENV_BLOCK: usize = 16;
const ENV_BLOCK_RMSE: f64 = 0.03;
const ENV_MEAN: f64 = 0.01;

/// `const v = window.explorer.viewport` before every script.
pub fn vp(body: &str) -> String {
    format!("const v = window.explorer && window.explorer.viewport; if (!v) return {{missing: true}};\n{body}")
}

pub fn relative_rmse(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(
        a.len(),
        b.len(),
        "the viewport and the CLI images differ in size"
    );
    let (mut d, mut n) = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        d += (f64::from(*x) - f64::from(*y)).powi(2);
        n += f64::from(*y).powi(2);
    }
    (d / n.max(1e-300)).sqrt()
}

/// The SIZE × SIZE RGB image summed over `k` × `k` pixel blocks.
fn blocks(a: &[f32], k: usize) -> Vec<f32> {
    let n = SIZE / k;
    let mut out = vec![0.0f32; 3 * n * n];
    for (p, rgb) in a.chunks_exact(3).enumerate() {
        let (x, y) = (p % SIZE / k, p / SIZE / k);
        for (c, v) in rgb.iter().enumerate() {
            out[3 * (y * n + x) + c] += v;
        }
    }
    out
}

/// |Σa − Σb| / Σb.
pub fn total_difference(a: &[f32], b: &[f32]) -> f64 {
    let (x, y): (f64, f64) = (
        a.iter().map(|v| f64::from(*v)).sum(),
        b.iter().map(|v| f64::from(*v)).sum(),
    );
    (x - y).abs() / y.abs().max(1e-300)
}

impl Explorer {
    pub fn vp_state(&self) -> Value {
        self.js(&vp("return v.state();"), &[])
    }

    /// Waits until the viewport has WebGL2 and its first table (`what` names the wait).
    pub fn vp_ready(&self, what: &str, timeout: Duration) {
        wait_until(what, timeout, POLL, || {
            let st = self.vp_state();
            if st["webgl2"] == json!(true) && !st["latent"].is_null() {
                Ok(Some(()))
            } else {
                Err(st.to_string())
            }
        });
    }

    /// Waits until the viewport has `frames` accumulated frames of its current table, nothing
    /// pending (and `extra` holds of the state).
    pub fn vp_wait(&self, what: &str, frames: u64, extra: &dyn Fn(&Value) -> bool) -> Value {
        wait_until(
            &format!("the viewport: {what} (≥ {frames} frames, nothing pending)"),
            Duration::from_secs(300),
            POLL,
            || {
                let st = self.vp_state();
                let done = st["frames"].as_u64().unwrap_or(0) >= frames
                    && st["pending"] == json!(false)
                    && st["environmentReady"] == json!(true)
                    && extra(&st);
                if done {
                    Ok(Some(st))
                } else {
                    Err(st.to_string())
                }
            },
        )
    }

    /// The accumulated linear radiance, top row first, RGB.
    pub fn vp_linear(&self) -> Vec<f32> {
        let v = self.js(
            &vp("const a = v.readLinear(), u = new Uint8Array(a.buffer); let t = '';
                 for (let i = 0; i < u.length; i += 8192) t += String.fromCharCode.apply(null, u.subarray(i, i + 8192));
                 return btoa(t);"),
            &[],
        );
        let bytes = base64_decode(v.as_str().unwrap_or_else(|| panic!("readLinear: {v}"))).unwrap();
        bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    }

    /// The tone-mapped frame, as base64 of its RGBA bytes.
    fn vp_frame(&self) -> String {
        let v = self.js(
            &vp("const u = v.readPixels(); let t = '';
                 for (let i = 0; i < u.length; i += 8192) t += String.fromCharCode.apply(null, u.subarray(i, i + 8192));
                 return btoa(t);"),
            &[],
        );
        v.as_str()
            .unwrap_or_else(|| panic!("readPixels: {v}"))
            .to_string()
    }

    /// `gp-train render` of the current point at SIZE with `args`, its linear radiance.
    pub fn cli_render(&self, model: &Path, latent: &str, tag: &str, args: &[&str]) -> Vec<f32> {
        let npy = self.dir.join(format!("viewport-{tag}.npy"));
        let png = self.dir.join(format!("viewport-{tag}.png"));
        let size = SIZE.to_string();
        let latent = format!("--latent={latent}");
        let mut all = vec![
            "--quiet",
            "render",
            "--model",
            s(model),
            &latent,
            "--size",
            &size,
            "--out",
            s(&png),
            "--npy",
            s(&npy),
        ];
        all.extend_from_slice(args);
        ok(&all);
        // The CLI writes f32: the conversion back is exact.
        let npy = read_npy(&npy).unwrap_or_else(|e| panic!("{}: {e}", npy.display()));
        npy.data.iter().map(|v| *v as f32).collect()
    }

    /// The viewport's one-light CLI view at `x` against `cli`, with the default (reduced) table
    /// and then the full one: the two relative RMSEs, each asserted ≤ LIGHT_RMSE.
    pub fn light_rmse(&self, x: &[f64], cli: &[f32]) -> [f64; 2] {
        [false, true].map(|full| {
            self.js(&vp("v.setFull(arguments[0]);"), &[json!(full)]);
            let st = self.vp_wait("CLI view, one light", 9, &|st| {
                st["full"] == json!(full) && st["latent"].as_array().is_some_and(|a| a.len() == x.len())
            });
            let e = relative_rmse(&self.vp_linear(), cli);
            note(&format!("viewport vs gp-train render (one light, table {}): relative RMSE {e:.5}, timings {}", st["tableShape"], st["timings"]));
            assert!(e <= LIGHT_RMSE, "the viewport's CLI view differs from gp-train render by {e} (table {}, full {full})", st["tableShape"]);
            e
        })
    }

    /// The default 45 × 45 × 90 table of a MERL-sized model (synthetic, 90 × 90 × 180), reduced
    /// on the server, and its full table: the one-light CLI view against `gp-train render`.
    /// Run after the main server has stopped: this one serves the other model.
    pub fn step_viewport_merl_size(&mut self) {
        let t = Instant::now();
        let dir = self.dir.join("merl-size");
        ok(&[
            "--quiet",
            "synth",
            "--out",
            s(&dir.join("tables")),
            "--count",
            "3",
            "--resolution",
            "90x90x180",
        ]);
        let model = dir.join("model.gpb");
        ok(&[
            "--quiet",
            "fit",
            s(&dir.join("tables")),
            "--out",
            s(&model),
            "--dim",
            "2",
            "--space",
            "softplus",
        ]);
        let server = Server::start(&model, &[]);
        let info = model_info(server.addr);
        self.wd.navigate(&format!("{}/", server.url()));
        self.vp_ready("the page on the MERL-sized model", Duration::from_secs(120));
        let x: Vec<f64> = info.latent[0]
            .iter()
            .zip(&info.latent[1])
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        self.js("window.explorer.setLatent(arguments[0]);", &[json!(x)]);
        let text = self.js(
            "return window.explorer.state().latent.map(String).join(',');",
            &[],
        );
        let light = LIGHT.map(|c| c.to_string()).join(",");
        self.js(&vp("v.setSize(arguments[0]); v.setView('cli'); v.setEnvironment(null); v.setLight(arguments[1], 3);"), &[json!(SIZE), json!(LIGHT)]);
        let cli = self.cli_render(
            &model,
            text.as_str().unwrap(),
            "merl-light",
            &["--light", &light, "--light-irradiance", "3"],
        );
        let [reduced, full] = self.light_rmse(&x, &cli);
        let st = self.vp_state();
        assert_eq!(
            st["errors"],
            json!([]),
            "the viewport reported WebGL errors: {st}"
        );
        let exit = server.terminate(Duration::from_secs(10));
        assert!(
            exit.success(),
            "gp-train serve (MERL-sized model) exited with {exit}"
        );
        note(&format!("viewport on a 90×90×180 model: RMSE {reduced:.5} (45×45×90) / {full:.5} (full) with one light; step {:.1} s", t.elapsed().as_secs_f64()));
    }

    pub fn step_viewport(&mut self) {
        let t = Instant::now();
        let st = wait_until(
            "window.explorer.viewport",
            Duration::from_secs(60),
            POLL,
            || {
                let st = self.vp_state();
                if st["missing"] == json!(true) {
                    Err("no window.explorer.viewport".into())
                } else {
                    Ok(Some(st))
                }
            },
        );
        assert_eq!(
            st["webgl2"],
            json!(true),
            "the viewport has no WebGL2 here: {st}"
        );
        // A point between two materials.
        let x: Vec<f64> = self.info.latent[0]
            .iter()
            .zip(&self.info.latent[1])
            .map(|(a, b)| 0.6 * a + 0.4 * b)
            .collect();
        self.js("window.explorer.setLatent(arguments[0]);", &[json!(x)]);
        let text = self.js(
            "return window.explorer.state().latent.map(String).join(',');",
            &[],
        );
        let text = text.as_str().unwrap().to_string();
        let light = LIGHT.map(|c| c.to_string()).join(",");

        // (1) The CLI view, one directional light, no environment; reduced and full tables.
        self.js(&vp("v.setSize(arguments[0]); v.setView('cli'); v.setEnvironment(null); v.setLight(arguments[1], 3);"), &[json!(SIZE), json!(LIGHT)]);
        let cli = self.cli_render(
            &self.model,
            &text,
            "light",
            &["--light", &light, "--light-irradiance", "3"],
        );
        let numbers = self.light_rmse(&x, &cli);
        self.js(&vp("v.setFull(false);"), &[]);

        // (2) An environment alone (the dome: the sky's small sun makes the CLI's own estimate
        // too noisy to compare against), converged progressively, against the CLI's render.
        let env_cli = self.cli_render(
            &self.model,
            &text,
            "dome",
            &[
                "--no-lights",
                "--environment",
                "dome",
                "--environment-samples",
                "16",
            ],
        );
        self.js(
            &vp("v.setLightMode('none'); v.setMaxFrames(arguments[0]); v.setEnvironment('dome');"),
            &[json!(ENV_SPP)],
        );
        let t_env = Instant::now();
        let (mut pixel, mut block, mut total) = (0.0, 0.0, 0.0);
        for spp in [16, 64, ENV_SPP] {
            let st = self.vp_wait("the dome", spp, &|st| {
                st["environment"] == json!("dome") && st["full"] == json!(false)
            });
            let a = self.vp_linear();
            pixel = relative_rmse(&a, &env_cli);
            block = relative_rmse(&blocks(&a, ENV_BLOCK), &blocks(&env_cli, ENV_BLOCK));
            total = total_difference(&a, &env_cli);
            note(&format!("viewport vs gp-train render --environment dome: {} spp, relative RMSE {pixel:.4} per pixel, {block:.4} over {ENV_BLOCK}² blocks, totals {total:.4} ({:.1} s)", st["frames"], t_env.elapsed().as_secs_f64()));
        }
        assert!(block <= ENV_BLOCK_RMSE, "the dome at {ENV_SPP} spp differs from gp-train render's by {block} over {ENV_BLOCK}² blocks");
        assert!(
            total <= ENV_MEAN,
            "the dome's total at {ENV_SPP} spp differs from gp-train render's by {total}"
        );

        // (3) Orbit, the light, the shape, the latent point: each changes the frame.
        self.js(&vp("v.setEnvironment(null); v.setLightMode('studio'); v.setSize(128); v.setView('orbit');"), &[]);
        self.vp_wait("orbit view, studio lights", 9, &|st| {
            st["view"] == json!("orbit")
        });
        let mut frame = self.vp_frame();
        let mut changed = |x: &mut Explorer, what: &str, script: &str| {
            x.js(&vp(script), &[]);
            std::thread::sleep(Duration::from_millis(300));
            x.vp_wait(what, 9, &|_| true);
            let f = x.vp_frame();
            assert_ne!(f, frame, "{what} left the viewport's frame unchanged");
            frame = f;
        };
        changed(self, "orbit", "v.orbit(0.6, 0.3);");
        changed(self, "moving the light", "v.setLight([-0.6, 0.2, 0.7], 3);");
        changed(self, "the torus", "v.setShape('torus');");
        changed(self, "the shader ball", "v.setShape('ball');");
        // A real pointer drag on the canvas orbits.
        let az0 = self.vp_state()["az"].as_f64().unwrap();
        let canvas = self.wd.find("#viewport");
        self.wd.drag(&canvas, (128.0, 128.0), (188.0, 128.0), 6, 20);
        let az1 = self.vp_state()["az"].as_f64().unwrap();
        assert!(
            az1 != az0,
            "dragging on #viewport did not orbit (az {az0} → {az1})"
        );
        self.vp_wait("after the pointer drag", 9, &|_| true);
        frame = self.vp_frame();
        // Dragging the current point on the map changes the material.
        let at = self.js(
            "return window.explorer.latentToMap(window.explorer.state().latent);",
            &[],
        );
        let (mx, my) = (at[0].as_f64().unwrap(), at[1].as_f64().unwrap());
        let map = self.wd.find("#map");
        let r = self.wd.rect(&map);
        let to = (
            (mx + 0.25 * r.width).min(r.width - 2.0),
            (my - 0.2 * r.height).max(2.0),
        );
        self.wd.drag(&map, (mx, my), to, 8, 30);
        self.settle("after dragging the point on the map (viewport step)");
        let now = self.js("return window.explorer.state().latent;", &[]);
        self.vp_wait("after the map drag", 9, &|st| st["latent"] == now);
        assert_ne!(
            self.vp_frame(),
            frame,
            "dragging the latent point left the viewport's frame unchanged"
        );

        let st = self.vp_state();
        assert_eq!(
            st["errors"],
            json!([]),
            "the viewport reported WebGL errors: {st}"
        );
        self.shot("viewport");
        note(&format!(
            "viewport: RMSE {:.5} (reduced) / {:.5} (full) with one light; dome at {ENV_SPP} spp: {pixel:.4} per pixel, {block:.4} over {ENV_BLOCK}² blocks, totals {total:.4}; step {:.1} s",
            numbers[0], numbers[1], t.elapsed().as_secs_f64()
        ));
    }
}
