//! A latent vector typed into `#latent-input`.

use std::time::Instant;

use serde_json::json;

use crate::page::{note, Explorer};

impl Explorer {
    /// (c) A latent vector typed into `#latent-input` with Enter becomes the current point, and
    /// the preview follows. Returns the text typed.
    pub fn step_type(&mut self) -> String {
        // Halfway between the first two materials, to 3 decimals.
        let text: String = self.info.latent[0]
            .iter()
            .zip(&self.info.latent[1])
            .map(|(a, b)| {
                let v = ((a + b) / 2.0 * 1000.0).round() / 1000.0;
                let v = if v == 0.0 { 0.0 } else { v };
                format!("{v}")
            })
            .collect::<Vec<_>>()
            .join(",");
        let input = self.wd.find("#latent-input");
        self.wd.clear(&input);
        self.wd.send_keys(&input, &format!("{text}\u{E007}"));
        let t = Instant::now();
        self.settle(&format!("after typing {text} + Enter into #latent-input"));
        let v = self.js(
            "const s = st(); return {ok: same(s.latent, arguments[0].split(',').map(Number)), state: s};",
            &[json!(text)],
        );
        assert_eq!(
            v["ok"],
            json!(true),
            "after typing {text:?} + Enter, state().latent is not that point: {}",
            v["state"]
        );
        note(&format!(
            "typed {text}: settled in {:.1} s",
            t.elapsed().as_secs_f64()
        ));
        self.check_preview("04-typed");
        self.check_nearest_preview(&text, "04-typed");
        self.shot("typed");
        text
    }
}
