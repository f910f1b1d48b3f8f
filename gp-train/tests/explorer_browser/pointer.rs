//! The first steps: the page loads and settles, a click on the map moves the current point
//! (the preview is then `gp-train render`'s image), and so does a drag.

use std::time::Instant;

use serde_json::Value;

use crate::common::ok;
use crate::page::{distance, note, percent_decode, s, Explorer, DIM};
use crate::pixels::decode_png;

impl Explorer {
    /// (a) The page loads, `explorer.state()` appears and settles, and the preview already holds
    /// the render at the initial point.
    pub fn step_load(&mut self) {
        let t = Instant::now();
        self.wd.navigate(&self.url);
        let settled = self.settle("first load");
        // Keep every resource timing (the default buffer holds 250): they tell which render
        // URLs the page asked for.
        self.js(
            "performance.setResourceTimingBufferSize(100000); return null;",
            &[],
        );
        note(&format!(
            "loaded and settled in {:.1} s: {}",
            t.elapsed().as_secs_f64(),
            settled.state
        ));
        assert_eq!(
            settled.latent().len(),
            DIM,
            "state().latent: {}",
            settled.state
        );
        for key in ["axes", "previewSize", "imported"] {
            assert!(
                !settled.state[key].is_null(),
                "state() has no {key}: {}",
                settled.state
            );
        }
        assert!(
            settled.state["imported"].is_array(),
            "state().imported is not a list: {}",
            settled.state
        );
        // The training latents as the browser reads them from the server (exact numbers).
        let texts = self.wd.execute_async(
            "const done = arguments[arguments.length - 1];
             fetch('/api/model').then(r => r.json())
               .then(m => done(m.latent.map(p => p.map(String).join(','))))
               .catch(e => done('error: ' + e));",
            &[],
        );
        self.material_latent_text = texts
            .as_array()
            .unwrap_or_else(|| panic!("/api/model in the browser: {texts}"))
            .iter()
            .map(|t| t.as_str().unwrap().to_string())
            .collect();
        let info = self.js(
            "return {title: document.title,
                     ranges: document.querySelectorAll('input[type=range]').length,
                     map: (() => { const m = document.querySelector('#map');
                                   return m ? m.tagName + ' ' + m.width + 'x' + m.height : null; })()};",
            &[],
        );
        note(&format!("page: {info}"));
        assert!(
            info["map"]
                .as_str()
                .is_some_and(|m| m.starts_with("CANVAS")),
            "#map is not a canvas: {info}"
        );
        self.check_preview("01-loaded");
        self.assert_same_origin();
        self.shot("loaded");
    }

    /// (b) A click on the map (away from the training points) moves the current point; the
    /// preview then holds `/api/render.png` at it, which is also `gp-train render`'s image, and
    /// `#nearest-preview` the nearest material's render.
    pub fn step_click(&mut self) -> Vec<f64> {
        let map = self.wd.find("#map");
        let rect = self.wd.rect(&map);
        let before = self.settle("before the click").latent();
        // Points away from the centre, where the training points cluster least; the first whose
        // click lands off every training point is used.
        let candidates = [
            (0.37, 0.41),
            (0.63, 0.58),
            (0.29, 0.69),
            (0.71, 0.27),
            (0.55, 0.83),
            (0.17, 0.21),
        ];
        let mut clicked = None;
        for (fx, fy) in candidates {
            let t = Instant::now();
            let (ex, ey) = (fx * rect.width, fy * rect.height);
            self.wd.click_at(&map, ex, ey);
            let settled = self.settle(&format!("after a click at ({ex:.0}, {ey:.0}) on #map"));
            let latent = settled.latent();
            let on_point = self
                .info
                .latent
                .iter()
                .position(|p| distance(p, &latent) < 1e-9);
            note(&format!(
                "click at ({ex:.0}, {ey:.0}) of {}x{} CSS px: latent {latent:?} (settled in {:.1} s)",
                rect.width,
                rect.height,
                t.elapsed().as_secs_f64()
            ));
            assert_ne!(
                latent, before,
                "a click on #map at ({ex:.0}, {ey:.0}) did not move the current point"
            );
            match on_point {
                Some(i) => note(&format!(
                    "that is training material {}'s point; trying another spot",
                    self.info.names[i]
                )),
                None => {
                    clicked = Some(settled);
                    break;
                }
            }
        }
        let settled = clicked.expect("every candidate click landed on a training point");
        let (path, api_png) = self.check_preview("02-clicked");
        // The same pixels as the command line's render.
        let latent_text = percent_decode(
            path.split("latent=")
                .nth(1)
                .unwrap()
                .split('&')
                .next()
                .unwrap(),
        );
        let cli_png = self.dir.join("clicked-cli.png");
        let size = settled.preview_size().to_string();
        ok(&[
            "--quiet",
            "render",
            "--model",
            s(&self.model),
            &format!("--latent={latent_text}"),
            "--size",
            &size,
            "--out",
            s(&cli_png),
        ]);
        let cli = decode_png(&std::fs::read(&cli_png).unwrap(), "gp-train render's PNG");
        assert!(
            cli.width == api_png.width && cli.height == api_png.height && cli.data == api_png.data,
            "GET {path} and gp-train render --latent={latent_text} --size {size} differ"
        );
        note("02-clicked: /api/render.png == gp-train render");
        self.check_nearest_preview(&latent_text, "02-clicked");
        self.shot("clicked");
        settled.latent()
    }

    /// A drag across the map: the point follows, and once the pointer stops the preview is the
    /// full-size render at the point where it stopped.
    pub fn step_drag(&mut self, clicked: &[f64]) {
        let full_size = self.settle("before the drag").preview_size();
        let map = self.wd.find("#map");
        let rect = self.wd.rect(&map);
        let renders_before = self.render_requests();
        let t = Instant::now();
        self.wd.drag(
            &map,
            (0.30 * rect.width, 0.55 * rect.height),
            (0.68 * rect.width, 0.36 * rect.height),
            10,
            40,
        );
        let settled = self.settle("after a drag on #map");
        let renders = self.render_requests();
        let during: Vec<&Value> = renders.iter().skip(renders_before.len()).collect();
        note(&format!(
            "drag settled in {:.1} s at {:?}; page render requests since: {} (sizes {:?})",
            t.elapsed().as_secs_f64(),
            settled.latent(),
            during.len(),
            during
                .iter()
                .filter_map(|u| u.as_str())
                .filter_map(|u| u.split("size=").nth(1))
                .map(|s| s.split('&').next().unwrap_or(""))
                .collect::<std::collections::BTreeSet<_>>()
        ));
        assert_ne!(
            settled.latent(),
            clicked,
            "a drag across #map did not move the current point"
        );
        assert_eq!(
            settled.preview_size(),
            full_size,
            "after the pointer stopped, previewSize is not the full size it was before the drag"
        );
        self.check_preview("03-dragged");
        self.shot("dragged");
    }

    pub fn render_requests(&self) -> Vec<Value> {
        self.js(
            "return performance.getEntriesByType('resource').map(e => e.name)
               .filter(n => n.includes('/api/render.png'));",
            &[],
        )
        .as_array()
        .unwrap()
        .clone()
    }
}
