//! MERL files dropped on the page, projected as `gp-train project` projects them.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

use crate::common::ok;
use crate::common::webdriver::base64::base64_encode;
use crate::common::webdriver::wait_until;
use crate::page::{distance, floats, note, s, script, Explorer, DIM, SETTLE_TIMEOUT};

impl Explorer {
    /// (d) Two MERL files dropped on the page — a training material's own table and one baked
    /// at another material's point — are projected as `gp-train project` projects them, each
    /// onto its own material.
    pub fn step_drop(&mut self, tables: &Path) {
        let own = 2usize;
        let baked_at = 5usize;
        let own_name = self.info.names[own].clone();
        let baked_name = self.info.names[baked_at].clone();
        let own_file = tables.join(format!("{own_name}.binary"));
        assert!(own_file.exists(), "synth wrote no {}", own_file.display());
        let baked_file = self.dir.join(format!("baked-at-{baked_name}.binary"));
        ok(&[
            "--quiet",
            "bake",
            s(&self.model),
            &format!("--latent={}", self.material_latent_text[baked_at]),
            "--out",
            s(&baked_file),
        ]);
        // What the command line makes of them.
        let reference_json = self.dir.join("project.json");
        ok(&[
            "--quiet",
            "project",
            s(&self.model),
            s(&own_file),
            s(&baked_file),
            "--json",
            s(&reference_json),
        ]);
        let reference: Value =
            serde_json::from_slice(&std::fs::read(&reference_json).unwrap()).unwrap();
        let reference = reference.as_array().unwrap().clone();
        assert_eq!(reference.len(), 2, "project --json: {reference:?}");

        let files: Vec<(String, PathBuf, usize, &Value)> = vec![
            (format!("{own_name}.binary"), own_file, own, &reference[0]),
            (
                baked_file
                    .file_name()
                    .unwrap()
                    .to_str()
                    .unwrap()
                    .to_string(),
                baked_file.clone(),
                baked_at,
                &reference[1],
            ),
        ];
        let payload: Vec<Value> = files
            .iter()
            .map(|(name, path, _, _)| json!([name, base64_encode(&std::fs::read(path).unwrap())]))
            .collect();
        let t = Instant::now();
        let events = self.js(
            r#"
            const files = arguments[0].map(([name, b64]) => {
              const bin = atob(b64);
              const bytes = new Uint8Array(bin.length);
              for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
              return new File([bytes], name, {type: 'application/octet-stream'});
            });
            const dt = new DataTransfer();
            for (const f of files) dt.items.add(f);
            const prevented = {};
            for (const type of ['dragenter', 'dragover', 'drop']) {
              const ev = new DragEvent(type, {bubbles: true, cancelable: true, composed: true,
                                              dataTransfer: dt});
              document.body.dispatchEvent(ev);
              prevented[type] = ev.defaultPrevented;
            }
            return prevented;
            "#,
            &[json!(payload)],
        );
        // A real drop reaches the page only if dragover is cancelled, and the browser opens the
        // file instead unless drop is.
        assert_eq!(
            (events["dragover"].clone(), events["drop"].clone()),
            (json!(true), json!(true)),
            "the page must preventDefault() dragover and drop (else a real drop opens the file): {events}"
        );
        let names: Vec<String> = files.iter().map(|f| f.0.clone()).collect();
        let imported = wait_until(
            &format!("state().imported to hold {names:?} with latent points (busy false)"),
            SETTLE_TIMEOUT,
            Duration::from_millis(200),
            || {
                let v = self
                    .wd
                    .try_execute(
                        &script("const s = st(); return {busy: s.busy, imported: s.imported};"),
                        &[],
                    )
                    .map_err(|e| e.to_string())?;
                let list = v["imported"].as_array().cloned().unwrap_or_default();
                let done = names.iter().all(|n| {
                    list.iter()
                        .any(|e| e["name"] == json!(n) && e["latent"].is_array())
                });
                if done && v["busy"] == json!(false) {
                    Ok(Some(list))
                } else {
                    Err(v.to_string())
                }
            },
        );
        note(&format!(
            "projected in {:.1} s: {}",
            t.elapsed().as_secs_f64(),
            Value::Array(imported.clone())
        ));
        for (name, _, material, reference) in &files {
            let entry = imported.iter().find(|e| e["name"] == json!(name)).unwrap();
            let latent = floats(&entry["latent"]);
            assert_eq!(latent.len(), DIM, "{name}: imported latent {entry}");
            assert!(
                latent.iter().all(|v| v.is_finite()),
                "{name}: imported latent {entry}"
            );
            let error = entry["error"]
                .as_f64()
                .unwrap_or_else(|| panic!("{name}: imported error is not a number: {entry}"));
            assert!(error.is_finite() && error >= 0.0, "{name}: error {entry}");
            let nearest = entry["nearest_material"]
                .as_str()
                .unwrap_or_else(|| panic!("{name}: no nearest_material: {entry}"));
            // The page shows the server's answer, which is the command line's.
            let ref_latent = floats(&reference["latent"]);
            let ref_error = reference["error"].as_f64().unwrap();
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()));
            assert!(
                latent.iter().zip(&ref_latent).all(|(a, b)| close(*a, *b))
                    && close(error, ref_error)
                    && reference["nearest_material"] == json!(nearest),
                "{name}: the page's import {entry} is not gp-train project's {reference}"
            );
            // Each file is its own material's.
            let expected = &self.info.names[*material];
            assert_eq!(
                nearest, expected,
                "{name}: nearest_material {nearest}, not {expected}"
            );
            let own_point = &self.info.latent[*material];
            let to_own = distance(&latent, own_point);
            let spacing = self
                .info
                .latent
                .iter()
                .enumerate()
                .filter(|(i, _)| i != material)
                .map(|(_, p)| distance(p, own_point))
                .fold(f64::INFINITY, f64::min);
            note(&format!(
                "{name}: latent {latent:?}, error {error:.3e}, nearest {nearest}; {to_own:.4} \
                 from {expected}'s point (the nearest other material is {spacing:.4} away)"
            ));
            assert!(
                to_own < 0.5 * spacing,
                "{name} projected to {latent:?}, {to_own:.4} from {expected}'s point \
                 {own_point:?}: not nearer to it than halfway to the next material ({spacing:.4})"
            );
        }
        self.settle("after the drop");
        self.shot("dropped");
    }
}
