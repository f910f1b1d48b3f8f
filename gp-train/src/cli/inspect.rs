//! `gp-train inspect`: a model's header and materials, as text or JSON.

use gp_core::host::ModelExt;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::output::report;
use crate::error::{Error, Result};
use crate::model_file::open::with_model;

/// `gp-train inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Also check the payload checksum (reads the whole file).
    #[arg(long)]
    pub verify: bool,
}

/// Runs `gp-train inspect`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    inspect(&a.model, a.json, a.verify, out)
}

/// Prints a model's header and materials, as text or JSON.
pub fn inspect(path: &Path, json: bool, verify: bool, out: &mut dyn Write) -> Result<()> {
    with_model(path, verify, |model| print(path, model, json, verify, out))
}

fn print(
    path: &Path,
    model: &gp_core::Model<'_>,
    json: bool,
    verify: bool,
    out: &mut dyn Write,
) -> Result<()> {
    if json {
        let text = serde_json::to_string_pretty(&as_json(model, verify))
            .map_err(|e| Error::Internal(format!("inspect: {e}")))?;
        return report(out, format_args!("{text}\n"));
    }
    print_text(path, model, verify, out)
}

/// The header and materials as `inspect --json` prints them.
fn as_json(model: &gp_core::Model<'_>, verify: bool) -> serde_json::Value {
    let bytes = model.bytes();
    let h = model.header();
    let materials: Vec<serde_json::Value> = (0..model.material_count())
        .map(|i| {
            serde_json::json!({
                "name": model.material_name(i).unwrap_or(""),
                "latent": model.latent_point(i).unwrap_or_default().to_vec(),
            })
        })
        .collect();
    serde_json::json!({
        "format_version": gp_core::host::format::FORMAT_VERSION,
        "latent_dim": h.latent_dim,
        "material_count": h.materials,
        "nugget": h.nugget,
        "log_likelihood": h.fit.log_likelihood,
        "initial_log_likelihood": h.fit.initial_log_likelihood,
        "placement_log_likelihood": h.fit.placement_log_likelihood,
        "optimizer": format!("{:?}", h.fit.optimizer),
        "placement_weight": format!("{:?}", h.fit.placement_weight),
        "space": format!("{:?}", h.space),
        "evaluations": h.fit.evaluations,
        "cond_k": h.fit.cond_k,
        "jitter": h.fit.jitter,
        "seed": h.fit.seed,
        "precision": format!("{:?}", h.precision),
        "layout": format!("{:?}", h.layout),
        "valid_bins": h.valid_bins,
        "basis_len": model.basis_len(),
        "has_rows": model.has_rows(),
        "singular_values": (0..if model.basis_len() > 0 { model.material_count() } else { 0 })
            .map(|k| model.singular_value(k))
            .collect::<Vec<_>>(),
        "file_size": bytes.len(),
        "payload_verified": verify,
        "table": {
            "theta_h": h.table.theta_h,
            "theta_d": h.table.theta_d,
            "phi_d": h.table.phi_d,
            "channels": h.table.channels,
        },
        "materials": materials,
        "attachments": (0..model.attachment_count())
            .map(|a| serde_json::json!({
                "name": model.attachment_name(a).unwrap_or(""),
                "len": model.attachment_len(a),
            }))
            .collect::<Vec<_>>(),
    })
}

/// "basis of K vectors …" for a basis model, else nothing.
fn basis_line(model: &gp_core::Model<'_>) -> String {
    let k = model.basis_len();
    if k == 0 {
        return String::new();
    }
    let n = model.material_count();
    let total: f64 = (0..n).map(|j| model.singular_value(j).powi(2)).sum();
    let kept: f64 = (0..k).map(|j| model.singular_value(j).powi(2)).sum();
    format!(
        "basis of {k} of {n} components ({:.6} of the centred rows' energy), {}\n",
        if total > 0.0 { kept / total } else { 1.0 },
        if model.has_rows() {
            "rows kept"
        } else {
            "no rows"
        }
    )
}

/// The header and materials as text.
fn print_text(
    path: &Path,
    model: &gp_core::Model<'_>,
    verify: bool,
    out: &mut dyn Write,
) -> Result<()> {
    let bytes = model.bytes();
    let h = model.header();
    report(
        out,
        format_args!(
            "{}\nformat version {}, {} bytes{}\nlatent dim {}, {} materials, table {}x{}x{}x{}, {} valid bins\n\
             precision {:?}, layout {:?}, kernel {:?}, nugget {:e}, jitter {:e}, space {:?}\n\
             log-likelihood {:.9e} (PCA start {:.9e}), optimizer {:?}, {} evaluations, placement {:?}, seed {}\n\
             cond(K) {:.3e}\n{}materials:\n",
            path.display(),
            gp_core::host::format::FORMAT_VERSION,
            bytes.len(),
            if verify { ", payload checksum verified" } else { "" },
            h.latent_dim,
            h.materials,
            h.table.theta_h,
            h.table.theta_d,
            h.table.phi_d,
            h.table.channels,
            h.valid_bins,
            h.precision,
            h.layout,
            h.kernel,
            h.nugget,
            h.fit.jitter,
            h.space,
            h.fit.log_likelihood,
            h.fit.initial_log_likelihood,
            h.fit.optimizer,
            h.fit.evaluations,
            h.fit.placement_weight,
            h.fit.seed,
            h.fit.cond_k,
            basis_line(model),
        ),
    )?;
    for i in 0..model.material_count() {
        let latent: Vec<String> = model
            .latent_point(i)
            .unwrap_or_default()
            .iter()
            .map(|x| format!("{x:+.6}"))
            .collect();
        report(
            out,
            format_args!(
                "  {:4} {:40} [{}]\n",
                i,
                model.material_name(i).unwrap_or("?"),
                latent.join(", ")
            ),
        )?;
    }
    if model.attachment_count() > 0 {
        report(out, format_args!("attachments:\n"))?;
    }
    for a in 0..model.attachment_count() {
        report(
            out,
            format_args!(
                "  {:4} {:40} {} values per material\n",
                a,
                model.attachment_name(a).unwrap_or("?"),
                model.attachment_len(a)
            ),
        )?;
    }
    Ok(())
}
