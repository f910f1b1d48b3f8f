//! The viewport's figures in docs/PERFORMANCE.md ("The viewport"), measured in headless
//! Chromium on the model `GPBRDF_VIEWPORT_MODEL` names (default: a MERL-sized synthetic one):
//!
//! ```sh
//! GPBRDF_VIEWPORT_MODEL=/tmp/full-d5.gpb cargo test --release -p gp-train \
//!   --test explorer_browser viewport_measurements -- --ignored --nocapture
//! ```
//!
//! At the midpoint of materials 0 and 50 (or the last): the table's fetch and upload, reduced
//! and full, and over five latent moves; ms per frame (`benchmark`, medians of 3 runs) per
//! view, shape and lighting; the environments' convergence in the CLI view at 64², against the
//! viewport's own 4096-frame image and against `gp-train render --environment-samples 32`.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde_json::{json, Value};

use crate::browser_available;
use crate::common::server::Server;
use crate::common::webdriver::WebDriver;
use crate::common::{ok, tempdir};
use crate::page::{model_info, note, s, Explorer};
use crate::viewport::{relative_rmse, total_difference, vp, LIGHT};

/// The frame-time cases: what they are, the script that sets them up, frames per run.
const FRAME_CASES: [(&str, &str, u32); 8] = [
    ("orbit, sphere, 256², studio lights", "v.setSize(256); v.setView('orbit'); v.setShape('sphere'); v.setEnvironment(null); v.setLightMode('studio');", 20),
    ("orbit, torus, 256², studio lights", "v.setShape('torus');", 20),
    ("orbit, shader ball, 256², studio lights", "v.setShape('ball');", 20),
    ("orbit, shader ball, 256², sky", "v.setLightMode('none'); v.setEnvironment('sky');", 20),
    ("CLI view, 256², one light", "v.setView('cli'); v.setEnvironment(null); v.setLight([0.3, 0.5, 0.8], 3);", 20),
    ("CLI view, 256², sky", "v.setLightMode('none'); v.setEnvironment('sky');", 20),
    ("CLI view, 64², one light", "v.setSize(64); v.setEnvironment(null); v.setLight([0.3, 0.5, 0.8], 3);", 100),
    ("CLI view, 64², sky", "v.setLightMode('none'); v.setEnvironment('sky');", 100),
];

#[test]
#[ignore = "a measurement: run by hand (see the module's docs)"]
fn viewport_measurements() {
    if !browser_available() {
        return;
    }
    let dir = tempdir("viewport-measure");
    let model = match std::env::var_os("GPBRDF_VIEWPORT_MODEL") {
        Some(p) => PathBuf::from(p),
        None => {
            let tables = dir.join("tables");
            ok(&[
                "--quiet",
                "synth",
                "--out",
                s(&tables),
                "--count",
                "3",
                "--resolution",
                "90x90x180",
            ]);
            let m = dir.join("model.gpb");
            ok(&["--quiet", "fit", s(&tables), "--out", s(&m), "--dim", "2"]);
            m
        }
    };
    let server = Server::start(&model, &[]);
    let info = model_info(server.addr);
    let wd = WebDriver::start(&dir.join("chromium-profile"));
    let mut x = Explorer::new(wd, server, [dir.clone(), dir.join("shots")], model, info);
    x.measure_viewport();
    drop(x);
    let _ = std::fs::remove_dir_all(&dir);
}

impl Explorer {
    fn measure_viewport(&mut self) {
        self.wd.navigate(&self.url);
        self.vp_ready("the viewport's first table", Duration::from_secs(600));
        let n = self.info.latent.len();
        let (a, b) = (&self.info.latent[0], &self.info.latent[50.min(n - 1)]);
        let x: Vec<f64> = a.iter().zip(b).map(|(p, q)| 0.5 * (p + q)).collect();
        self.js("window.explorer.setLatent(arguments[0]);", &[json!(x)]);
        self.js(&vp("v.setSize(256); v.setView('orbit'); v.setEnvironment(null); v.setLightMode('studio');"), &[]);

        // Tables: reduced, full, then five moves towards material 20 (not prefetched).
        let mut rows = Vec::new();
        for full in [false, true, false] {
            self.js(&vp("v.setFull(arguments[0]);"), &[json!(full)]);
            let st = self.vp_wait("a table", 9, &|st| {
                st["full"] == json!(full)
                    && st["latent"].as_array().is_some_and(|l| l.len() == x.len())
            });
            rows.push(format!(
                "| table {} | {} bytes | fetch {:.0} ms | upload {:.1} ms |",
                st["tableShape"],
                st["timings"]["bytes"],
                ms(&st, "fetchMs"),
                ms(&st, "uploadMs")
            ));
        }
        let c = &self.info.latent[20.min(n - 1)];
        for k in 1..=5 {
            let y: Vec<f64> = x
                .iter()
                .zip(c)
                .map(|(p, q)| p + (q - p) * k as f64 / 5.0)
                .collect();
            let now = self.set_latent(&y);
            let st = self.vp_wait("a latent move", 1, &|st| st["latent"] == now);
            rows.push(format!(
                "| move {k} | {} bytes | fetch {:.0} ms | upload {:.1} ms |",
                st["timings"]["bytes"],
                ms(&st, "fetchMs"),
                ms(&st, "uploadMs")
            ));
        }
        let now = self.set_latent(&x);
        self.vp_wait("back at the point", 9, &|st| st["latent"] == now);

        // One light in the CLI view against gp-train render, reduced and full tables.
        let text = self.js(
            "return window.explorer.state().latent.map(String).join(',');",
            &[],
        );
        let text = text.as_str().unwrap_or_default().to_string();
        let light = LIGHT.map(|c| c.to_string()).join(",");
        self.js(
            &vp("v.setSize(64); v.setView('cli'); v.setLight(arguments[0], 3);"),
            &[json!(LIGHT)],
        );
        let model = self.model.clone();
        let cli = self.cli_render(
            &model,
            &text,
            "light",
            &["--light", &light, "--light-irradiance", "3"],
        );
        let [reduced, full] = self.light_rmse(&x, &cli);
        rows.push(format!(
            "| one light, CLI view 64² | reduced {reduced:.5} | full {full:.5} |"
        ));
        self.js(&vp("v.setFull(false);"), &[]);

        // Frame times: frames rendered at once, after a read-back.
        self.js(&vp("v.setMaxFrames(1);"), &[]);
        for (what, setup, frames) in FRAME_CASES {
            self.js(&vp(setup), &[]);
            self.vp_wait(what, 1, &|_| true);
            let mut t: Vec<f64> = (0..3)
                .map(|_| {
                    self.js(&vp("return v.benchmark(arguments[0]);"), &[json!(frames)])
                        .as_f64()
                        .unwrap_or(f64::NAN)
                })
                .collect();
            t.sort_by(f64::total_cmp);
            rows.push(format!(
                "| frame: {what} | {:.1} ms (median of {t:.1?}) |",
                t[1]
            ));
        }

        // Convergence in the CLI view at 64².
        let text = self.js(
            "return window.explorer.state().latent.map(String).join(',');",
            &[],
        );
        let text = text.as_str().unwrap_or_default().to_string();
        for env in ["sky", "dome"] {
            self.js(&vp("v.setSize(64); v.setView('cli'); v.setLightMode('none'); v.setMaxFrames(1); v.setEnvironment(arguments[0]);"), &[json!(env)]);
            self.vp_wait(env, 1, &|st| st["environment"] == json!(env));
            let t = Instant::now();
            let mut images = Vec::new();
            let mut done = 1;
            for spp in [16u32, 64, 256, 1024, 4096] {
                // In calls of at most 256 frames: each script has a time limit.
                while done < spp {
                    let k = (spp - done).min(256);
                    self.js(&vp("v.benchmark(arguments[0]);"), &[json!(k)]);
                    done += k;
                }
                images.push((spp, self.vp_linear(), t.elapsed().as_secs_f64()));
            }
            let t = Instant::now();
            let model = self.model.clone();
            let cli = self.cli_render(
                &model,
                &text,
                env,
                &[
                    "--no-lights",
                    "--environment",
                    env,
                    "--environment-samples",
                    "32",
                ],
            );
            let cli_s = t.elapsed().as_secs_f64();
            let last = images.last().map(|i| i.1.clone()).unwrap_or_default();
            for (spp, a, secs) in &images {
                rows.push(format!("| {env}, {spp} frames | {secs:.1} s | vs 4096 frames {:.4} | vs CLI {:.4} | totals {:.4} |", relative_rmse(a, &last), relative_rmse(a, &cli), total_difference(a, &cli)));
            }
            rows.push(format!(
                "| {env}: gp-train render --environment-samples 32 | {cli_s:.1} s |"
            ));
        }
        let st: Value = self.vp_state();
        assert_eq!(
            st["errors"],
            json!([]),
            "the viewport reported WebGL errors: {st}"
        );
        note(&format!(
            "viewport measurements on {}:\n{}",
            self.model.display(),
            rows.join("\n")
        ));
    }
}

impl Explorer {
    /// Moves the page's point to `x`; the point as the page holds it.
    fn set_latent(&self, x: &[f64]) -> Value {
        self.js("window.explorer.setLatent(arguments[0]);", &[json!(x)]);
        self.js("return window.explorer.state().latent;", &[])
    }
}

fn ms(st: &Value, key: &str) -> f64 {
    st["timings"][key].as_f64().unwrap_or(f64::NAN)
}
