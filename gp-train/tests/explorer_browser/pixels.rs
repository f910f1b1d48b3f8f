//! Pixel checks: a canvas's RGBA pixels against a PNG from the server, `#preview` against
//! `/api/render.png` at `previewLatent`, `#nearest-preview` against the nearest material's render.

use std::path::Path;

use serde_json::json;

use crate::common::http;
pub use crate::common::png::{decode_png, Image};
use crate::common::webdriver::base64::base64_decode;
use crate::page::{get_json, note, Explorer};

pub fn write_rgba_png(path: &Path, width: usize, height: usize, rgba: &[u8]) {
    let file = std::fs::File::create(path).unwrap();
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().unwrap();
    writer.write_image_data(rgba).unwrap();
    writer.finish().unwrap();
}

/// Compares canvas RGBA pixels with a decoded PNG: every RGB equal, canvas alpha 255 (and the
/// PNG's, if it has alpha). `Err` describes the differences.
pub fn compare_pixels(canvas: &[u8], png: &Image) -> Result<(), String> {
    let n = png.width * png.height;
    if canvas.len() != 4 * n {
        return Err(format!(
            "canvas holds {} bytes, the PNG is {}x{} ({} RGBA bytes)",
            canvas.len(),
            png.width,
            png.height,
            4 * n
        ));
    }
    let mut differing = 0usize;
    let mut first = None;
    let mut max_diff = 0u8;
    for i in 0..n {
        let c = &canvas[4 * i..4 * i + 4];
        let p = &png.data[png.channels * i..png.channels * (i + 1)];
        let alpha = if png.channels == 4 { p[3] } else { 255 };
        let diff = (0..3).map(|k| c[k].abs_diff(p[k])).max().unwrap();
        if diff != 0 || c[3] != 255 || alpha != 255 {
            differing += 1;
            max_diff = max_diff.max(diff);
            if first.is_none() {
                first = Some(format!(
                    "pixel ({}, {}): canvas rgba {:?}, PNG {:?}",
                    i % png.width,
                    i / png.width,
                    c,
                    p
                ));
            }
        }
    }
    if differing == 0 {
        Ok(())
    } else {
        Err(format!(
            "{differing} of {n} pixels differ (largest channel difference {max_diff}, or alpha \
             not 255); first: {}",
            first.unwrap()
        ))
    }
}

impl Explorer {
    /// The RGBA pixels of the canvas `css`: (width, height, CSS box, bytes).
    pub fn canvas(&self, css: &str) -> (usize, usize, String, Vec<u8>) {
        let v = self.js(
            r#"
            const c = document.querySelector(arguments[0]);
            if (!c) return {error: 'no element ' + arguments[0]};
            if (c.tagName !== 'CANVAS')
              return {error: arguments[0] + ' is a <' + c.tagName.toLowerCase() + '>, not a canvas'};
            if (c.width === 0 || c.height === 0)
              return {error: arguments[0] + ' is ' + c.width + 'x' + c.height};
            const g = c.getContext('2d');
            if (!g) return {error: arguments[0] + ' has no 2d context (another context type?)'};
            const d = g.getImageData(0, 0, c.width, c.height).data;
            let bin = '';
            for (let i = 0; i < d.length; i += 0x8000)
              bin += String.fromCharCode.apply(null, d.subarray(i, i + 0x8000));
            const r = c.getBoundingClientRect();
            return {w: c.width, h: c.height, box: r.width + 'x' + r.height + ' CSS px',
                    rgba: btoa(bin)};
            "#,
            &[json!(css)],
        );
        if let Some(e) = v["error"].as_str() {
            panic!("reading {css}'s pixels: {e}");
        }
        let w = v["w"].as_u64().unwrap() as usize;
        let h = v["h"].as_u64().unwrap() as usize;
        let rgba = base64_decode(v["rgba"].as_str().unwrap()).unwrap();
        assert_eq!(rgba.len(), 4 * w * h, "{css}: getImageData size");
        (w, h, v["box"].as_str().unwrap_or("").to_string(), rgba)
    }

    /// Asserts that the canvas `css` holds exactly the pixels of the PNG at `path` on the
    /// server; on a mismatch both images are saved next to the screenshots.
    pub fn assert_canvas_is(&self, css: &str, path: &str, label: &str) -> Image {
        let (w, h, css_box, rgba) = self.canvas(css);
        let r = http::get(self.addr, path);
        assert_eq!(r.status, 200, "GET {path}: {}", r.text());
        assert!(
            r.header("content-type")
                .is_some_and(|t| t.starts_with("image/png")),
            "GET {path}: Content-Type {:?}",
            r.header("content-type")
        );
        let png = decode_png(&r.body, path);
        let result = if (w, h) != (png.width, png.height) {
            Err(format!(
                "{css} is {w}x{h} canvas pixels, the PNG {}x{}",
                png.width, png.height
            ))
        } else {
            compare_pixels(&rgba, &png)
        };
        if let Err(why) = result {
            let canvas_path = self.shots.join(format!("{label}-canvas.png"));
            let server_path = self.shots.join(format!("{label}-server.png"));
            write_rgba_png(&canvas_path, w, h, &rgba);
            std::fs::write(&server_path, &r.body).unwrap();
            panic!(
                "{css} ({w}x{h}, shown {css_box}) does not hold the pixels of GET {path}: {why}\n\
                 saved {} and {}",
                canvas_path.display(),
                server_path.display()
            );
        }
        note(&format!("{label}: {css} ({w}x{h}) == GET {path}"));
        png
    }

    /// Checks `#preview` against `/api/render.png` at `previewLatent` and `previewSize`, asked
    /// for with the page's own request if the page made one (its number formatting), else with
    /// the browser's `String(x)` of each coordinate. Returns the request path and the image.
    pub fn check_preview(&self, label: &str) -> (String, Image) {
        let v = self.js(
            r#"
            const s = st();
            const want = arr(s.previewLatent);
            const urls = performance.getEntriesByType('resource').map(e => e.name)
              .filter(n => n.includes('/api/render.png'));
            let page = null;
            for (const n of urls) {
              const u = new URL(n);
              const l = u.searchParams.get('latent');
              if (l === null) continue;
              const size = Number(u.searchParams.get('size') ?? 256);
              if (same(l.split(',').map(Number), want) && size === s.previewSize)
                page = u.pathname + u.search;
            }
            return {page, exact: want.map(String).join(','), size: s.previewSize,
                    recent: urls.slice(-3), busy: s.busy, same: same(s.previewLatent, s.latent)};
            "#,
            &[],
        );
        assert_eq!(
            v["same"],
            json!(true),
            "{label}: previewLatent != latent when checking: {v}"
        );
        let size = v["size"]
            .as_u64()
            .unwrap_or_else(|| panic!("{label}: previewSize {v}"));
        assert!(
            (8..=1024).contains(&size),
            "{label}: previewSize {size} outside the API's 8..=1024"
        );
        let path = match v["page"].as_str() {
            Some(p) => p.to_string(),
            None => {
                note(&format!(
                    "{label}: no page request for /api/render.png at previewLatent and previewSize \
                     among the resource timings (recent: {}); asking with String(x) formatting",
                    v["recent"]
                ));
                format!(
                    "/api/render.png?latent={}&size={size}",
                    v["exact"].as_str().unwrap()
                )
            }
        };
        let image = self.assert_canvas_is("#preview", &path, label);
        (path, image)
    }

    /// Checks `#nearest-preview` against the render of the training material nearest to the
    /// current point (`/api/material`'s `nearest[0]`) at that material's latent point, at the
    /// canvas's own size.
    pub fn check_nearest_preview(&self, latent_text: &str, label: &str) {
        let m = get_json(self.addr, &format!("/api/material?latent={latent_text}"));
        let index = m["nearest"][0]["index"]
            .as_u64()
            .unwrap_or_else(|| panic!("/api/material nearest: {m}")) as usize;
        let (w, h, _, _) = self.canvas("#nearest-preview");
        assert_eq!(w, h, "#nearest-preview is {w}x{h}, not square");
        let path = format!(
            "/api/render.png?latent={}&size={w}",
            self.material_latent_text[index]
        );
        self.assert_canvas_is(
            "#nearest-preview",
            &path,
            &format!("{label}-nearest-{}", self.info.names[index]),
        );
    }

    /// Every resource the page loaded came from the server (or `data:`/`blob:`).
    pub fn assert_same_origin(&self) {
        let v = self.js(
            r#"
            return performance.getEntriesByType('resource').map(e => e.name)
              .concat([location.href])
              .filter(n => !n.startsWith(location.origin + '/') && !n.startsWith('data:')
                           && !n.startsWith('blob:'));
            "#,
            &[],
        );
        assert_eq!(
            v,
            json!([]),
            "the page loaded resources from beyond the server"
        );
    }
}
