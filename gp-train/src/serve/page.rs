//! The page, its script and style, compiled into the binary (no build step, no network).

use std::path::Path;

/// One file of the page: its URL path, content type and compiled-in text.
pub struct Asset {
    /// The URL path, `/` for the page.
    pub path: &'static str,
    /// File name in `gp-train/src/serve/page/`.
    pub file: &'static str,
    /// Its `Content-Type`.
    pub content_type: &'static str,
    /// Its text.
    pub text: &'static str,
}

const HTML: &str = "text/html; charset=utf-8";
const JS: &str = "text/javascript; charset=utf-8";
const CSS: &str = "text/css; charset=utf-8";

/// The asset of `file` in `page/`, served at `path`.
macro_rules! asset {
    ($path:literal, $file:literal, $content_type:expr) => {
        Asset {
            path: $path,
            file: $file,
            content_type: $content_type,
            text: include_str!(concat!("page/", $file)),
        }
    };
}

/// Every file of the page.
pub const ASSETS: &[Asset] = &[
    asset!("/", "index.html", HTML),
    asset!("/explorer.js", "explorer.js", JS),
    asset!("/map.js", "map.js", JS),
    asset!("/plots.js", "plots.js", JS),
    asset!("/shaders.js", "shaders.js", JS),
    asset!("/shapes.js", "shapes.js", JS),
    asset!("/viewport-ui.js", "viewport-ui.js", JS),
    asset!("/viewport.js", "viewport.js", JS),
    asset!("/explorer.css", "explorer.css", CSS),
];

/// The asset at URL `path`, if any.
pub fn find(path: &str) -> Option<&'static Asset> {
    let path = if path == "/index.html" { "/" } else { path };
    ASSETS.iter().find(|a| a.path == path)
}

/// The asset's text: compiled in, or read from `page_dir` when given (only the files listed
/// in [`ASSETS`] are ever read).
pub fn text(asset: &Asset, page_dir: Option<&Path>) -> Result<String, String> {
    match page_dir {
        None => Ok(asset.text.to_string()),
        Some(dir) => std::fs::read_to_string(dir.join(asset.file))
            .map_err(|e| format!("{}: {e}", dir.join(asset.file).display())),
    }
}
