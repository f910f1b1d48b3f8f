//! `gp-train serve`: the material explorer ([`crate::serve`]), a web page for browsing a model.

use std::io::Write;
use std::net::IpAddr;
use std::path::{Path, PathBuf};

use crate::cli::output::report;
use crate::error::Result;
use crate::serve::{serve as run_server, serving_line, ServeOptions, DEFAULT_PORT};

/// `gp-train serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// Address to bind. Anything but loopback lets other machines browse the model.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: IpAddr,
    /// TCP port; 0 picks a free one (the first line printed names it).
    #[arg(long, default_value_t = DEFAULT_PORT)]
    pub port: u16,
    /// Open the page in the default browser.
    #[arg(long)]
    pub open: bool,
    /// Renders, bakes and projections running at once (default: the number of cores).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Serve the page's files from this folder instead of the copies compiled in (for working
    /// on the page: edits show on reload).
    #[arg(long, hide = true)]
    pub page_dir: Option<PathBuf>,
}

/// Runs `gp-train serve`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    let mut options = ServeOptions {
        host: a.host,
        port: a.port,
        page_dir: a.page_dir,
        ..Default::default()
    };
    if let Some(workers) = a.workers {
        options.workers = workers.max(1);
    }
    serve(&a.model, &options, a.open, out)
}

/// Serves `model` until SIGINT or SIGTERM; the first line written to `out` is
/// `serving MODEL at http://HOST:PORT/`.
pub fn serve(model: &Path, options: &ServeOptions, open: bool, out: &mut dyn Write) -> Result<()> {
    run_server(model, options, |address| {
        let line = serving_line(model, address);
        report(out, format_args!("{line}\n"))?;
        out.flush()
            .map_err(|e| crate::Error::write("<stdout>", e))?;
        if open {
            open_browser(&format!("http://{address}/"));
        }
        Ok(())
    })
}

/// Asks the desktop to open `url`; a failure is only a note, the server goes on.
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(opener)
        .arg(url)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
    {
        eprintln!("gp-train: could not open a browser ({opener}: {e}); open {url} by hand");
    }
}
