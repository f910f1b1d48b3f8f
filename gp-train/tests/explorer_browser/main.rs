//! The material explorer (`gp-train serve`, docs/EXPLORER.md) in a real browser: headless
//! Chromium driven through chromedriver against a server on a small model.
//!
//! Steps: the page loads and settles; a click on the map, a drag and a typed latent vector each
//! move the current point, and the `#preview` canvas then holds exactly the pixels of
//! `/api/render.png` at `previewLatent` (which are `gp-train render`'s); dropped MERL files are
//! projected as `gp-train project` projects them; the address restores the view; the WebGL2
//! viewport matches `gp-train render` and follows camera, light, shape and point; nothing is logged
//! as an error; SIGTERM stops the server. Screenshots of every step go to
//! `target/explorer-screenshots/`.
//!
//! Needs `/usr/bin/chromium` and `/usr/bin/chromedriver` (`.ci/run` installs them): without them
//! the test is skipped, except under `CI=true`, where it fails.

#[path = "../common/mod.rs"]
mod common;

mod import;
mod measure;
mod page;
mod pixels;
mod pointer;
mod reload;
mod typed;
mod viewport;

use std::path::Path;
use std::time::Instant;

use common::server::{small_model, Server};
use common::tempdir;
use common::webdriver::{WebDriver, CHROMEDRIVER, CHROMIUM};
use page::{model_info, note, screenshot_dir, Explorer, DIM, MATERIALS};

#[test]
fn explorer_in_chromium() {
    if !browser_available() {
        return;
    }
    let started = Instant::now();
    let dir = tempdir("explorer-browser");
    let shots = screenshot_dir();

    // The model, with gp-train's own commands.
    let t = Instant::now();
    let (model, tables) = small_model(&dir, DIM, "softplus");
    note(&format!(
        "model built in {:.1} s",
        t.elapsed().as_secs_f64()
    ));

    let server = Server::start(&model, &[]);
    let prefix = format!("serving {} at http://127.0.0.1:", model.display());
    assert!(
        server.first_line.starts_with(&prefix) && server.first_line.ends_with('/'),
        "the first stdout line of gp-train serve is {:?}, not \"{prefix}PORT/\"",
        server.first_line
    );
    assert!(
        server.addr.ip().is_loopback() && server.addr.port() != 0,
        "served at {}",
        server.addr
    );
    note(&format!("server: {}", server.first_line));
    let info = model_info(server.addr);
    assert_eq!(info.dim, DIM, "/api/model latent_dim");
    assert_eq!(info.names.len(), MATERIALS);

    let t = Instant::now();
    let wd = WebDriver::start(&dir.join("chromium-profile"));
    note(&format!(
        "chromium session up in {:.1} s",
        t.elapsed().as_secs_f64()
    ));
    let mut x = Explorer::new(wd, server, [dir.clone(), shots], model.clone(), info);

    x.step_load();
    let clicked = x.step_click();
    x.step_drag(&clicked);
    let typed = x.step_type();
    x.step_drop(&tables);
    x.step_reload();
    x.step_shared_address(&typed);
    x.step_full_view();
    x.step_viewport();
    x.step_console();
    x.step_sigterm();
    x.step_viewport_merl_size();
    // The browser closes (and its profile is released) before the scratch folder goes.
    drop(x);
    let _ = std::fs::remove_dir_all(&dir);
    note(&format!(
        "explorer_browser passed in {:.1} s",
        started.elapsed().as_secs_f64()
    ));
}

/// True if Chromium and chromedriver are installed; false (a skip) if not, unless `CI=true`.
pub fn browser_available() -> bool {
    let missing: Vec<&str> = [CHROMIUM, CHROMEDRIVER]
        .into_iter()
        .filter(|p| !Path::new(p).exists())
        .collect();
    if missing.is_empty() {
        return true;
    }
    let what = missing.join(" and ");
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "{what} missing: the explorer's browser test needs Chromium and chromedriver; \
             .ci/run installs them (apt-get install chromium chromium-driver)"
        );
    }
    eprintln!(
        "skipping explorer_browser: {what} missing (install chromium and chromium-driver, as \
         .ci/run does, to run it; under CI=true this is a failure)"
    );
    false
}
