//! The last steps: the address restores the view (after a reload, and written by hand), the
//! whole page, nothing logged as an error, and SIGTERM stopping the server.

use std::time::{Duration, Instant};

use serde_json::json;

use crate::page::{log_line, note, Explorer};

impl Explorer {
    /// (e) Reloading the page's own address restores the point and the slice.
    pub fn step_reload(&mut self) {
        let before = self.js(
            "const s = st(); return {latent: arr(s.latent).map(String), axes: axesText(s.axes)};",
            &[],
        );
        let url = self.wd.current_url();
        assert!(
            url.contains("latent=") && url.contains("axes="),
            "the address {url} does not hold latent= and axes="
        );
        note(&format!("reloading {url}"));
        self.wd.navigate(&url);
        self.settle("after reloading");
        self.js(
            "performance.setResourceTimingBufferSize(100000); return null;",
            &[],
        );
        let v = self.js(
            "const s = st();
             return {ok: same(s.latent, arguments[0].latent.map(Number))
                         && axesText(s.axes) === arguments[0].axes,
                     latent: arr(s.latent), axes: axesText(s.axes)};",
            std::slice::from_ref(&before),
        );
        assert_eq!(
            v["ok"],
            json!(true),
            "reloading {url}: the view was {before}, is {v}"
        );
        self.check_preview("05-reloaded");
        self.shot("reloaded");
    }

    /// (e) An address written by hand, with coordinate axes, opens that view.
    pub fn step_shared_address(&mut self, typed: &str) {
        let url = format!("{}?latent={typed}&axes=x1,x3", self.url);
        self.wd.navigate(&url);
        self.settle(&format!("after opening {url}"));
        self.js(
            "performance.setResourceTimingBufferSize(100000); return null;",
            &[],
        );
        let v = self.js(
            "const s = st();
             return {ok: same(s.latent, arguments[0].split(',').map(Number))
                         && axesText(s.axes) === 'x1,x3',
                     latent: arr(s.latent), axes: axesText(s.axes)};",
            &[json!(typed)],
        );
        assert_eq!(
            v["ok"],
            json!(true),
            "opening {url}: state is {v}, not latent {typed}, axes x1,x3"
        );
        self.check_preview("06-shared-address");
        self.shot("shared-address");
    }

    /// The whole page (the window as tall as the document), also as `explorer.png`.
    pub fn step_full_view(&mut self) {
        let v = self.js(
            "return {h: document.documentElement.scrollHeight, extra: window.outerHeight - window.innerHeight};",
            &[],
        );
        let height = v["h"].as_u64().unwrap_or(900).clamp(900, 4000) as u32;
        let extra = v["extra"].as_u64().unwrap_or(0).min(400) as u32;
        self.wd.set_window_size(1280, height + extra);
        std::thread::sleep(Duration::from_millis(300));
        self.settle("after resizing the window");
        let path = self.shot("full-view");
        std::fs::copy(&path, self.shots.join("explorer.png")).unwrap();
        self.wd.set_window_size(1280, 900);
        self.assert_same_origin();
    }

    /// (f) Nothing in the browser log at level SEVERE: no console.error, no uncaught exception or
    /// rejection, no failed load (a 4xx/5xx answer included).
    pub fn step_console(&mut self) {
        self.collect_log("console");
        let severe: Vec<String> = self
            .log
            .iter()
            .filter(|(_, e)| e["level"] == json!("SEVERE"))
            .map(|(step, e)| format!("  during {step}: {}", log_line(e)))
            .collect();
        assert!(
            severe.is_empty(),
            "the browser logged errors (a request for /favicon.ico that gets a 404 counts: give \
             the page an icon, e.g. <link rel=\"icon\" href=\"data:,\">):\n{}",
            severe.join("\n")
        );
        note(&format!(
            "browser log: {} entries, none SEVERE",
            self.log.len()
        ));
    }

    /// SIGTERM with the page still open: the server exits, successfully, within 10 s.
    pub fn step_sigterm(&mut self) {
        let server = self.server.take().expect("the server runs");
        let t = Instant::now();
        let exit = server.terminate(Duration::from_secs(10));
        note(&format!(
            "server exited ({exit}) {:.1} s after SIGTERM",
            t.elapsed().as_secs_f64()
        ));
        assert!(
            exit.success(),
            "gp-train serve exited with {exit} after SIGTERM (its stderr is above)"
        );
    }
}
