//! A model written again in another precision and/or layout, or with a basis (`gp-train
//! convert`, and the f16 twin `gp-train bench` measures): its latent points, factor and fit
//! report are copied, and its rows (and basis) are its stored values in physical units, so
//! converting an f32 model to f16 rounds once.

use gp_core::host::ModelExt;
use std::path::Path;

use gp_core::host::format::{Layout, Precision};
use gp_core::Model;

use crate::error::Error;
use crate::error::Result;
use crate::model_file::contents::{physical, Attachment, Basis, ModelContents, RowSource};
use crate::model_file::writer::{model_bytes, write_model};

/// What a model holds, as owned arrays that [`ModelContents`] borrows.
struct Owned {
    names: Vec<String>,
    latent: Vec<f64>,
    factor: Vec<f64>,
    valid: Vec<bool>,
    mean: Vec<f64>,
    deviation_norms: Vec<f64>,
    deviation_max: Vec<f64>,
    value_max: Vec<f64>,
    space_scales: Vec<f32>,
    attachments: Vec<Attachment>,
    basis: Option<Basis>,
    keep_rows: bool,
}

fn owned(model: &Model<'_>) -> Owned {
    let (n, bins, dim) = (
        model.material_count(),
        model.table_shape().bins(),
        model.latent_dim(),
    );
    // max |Z_i| per row and the mean's, in the order the layout stores the values.
    let mut value_max = vec![0.0f64; n + 1];
    let mut see = |i: usize, b: usize| {
        for c in 0..3 {
            value_max[i] = value_max[i].max((physical(model, i, c, b) as f64).abs());
        }
    };
    match model.layout() {
        Layout::BinMajor => (0..bins).for_each(|b| (0..=n).for_each(|i| see(i, b))),
        Layout::RowMajor => (0..=n).for_each(|i| (0..bins).for_each(|b| see(i, b))),
    }
    Owned {
        names: (0..n)
            .map(|i| model.material_name(i).unwrap_or("").to_string())
            .collect(),
        latent: (0..n * dim)
            .map(|k| model.latent(k / dim, k % dim))
            .collect(),
        factor: (0..n * n).map(|k| model.factor(k / n, k % n)).collect(),
        valid: (0..bins).map(|b| model.is_valid_bin(b)).collect(),
        mean: (0..3 * bins)
            .map(|cb| physical(model, n, cb / bins, cb % bins) as f64)
            .collect(),
        deviation_norms: (0..n).map(|i| model.deviation_norm(i)).collect(),
        deviation_max: (0..n).map(|i| model.deviation_max(i)).collect(),
        value_max,
        space_scales: if model.space().has_scales() {
            (0..3 * bins)
                .map(|bc| model.space_scale(bc % 3, bc / 3) as f32)
                .collect()
        } else {
            Vec::new()
        },
        attachments: (0..model.attachment_count())
            .map(|a| Attachment::of_model(model, a))
            .collect(),
        basis: Basis::of_model(model),
        keep_rows: model.has_rows(),
    }
}

fn contents<'a>(model: &Model<'_>, o: &'a Owned) -> ModelContents<'a> {
    ModelContents {
        names: &o.names,
        shape: model.table_shape(),
        latent_dim: model.latent_dim(),
        latent: &o.latent,
        factor: &o.factor,
        nugget: model.header().nugget,
        report: model.header().fit,
        valid: &o.valid,
        mean: &o.mean,
        deviation_norms: &o.deviation_norms,
        deviation_max: &o.deviation_max,
        value_max: &o.value_max,
        space: model.space(),
        space_scales: &o.space_scales,
        attachments: &o.attachments,
        basis: o.basis.as_ref(),
        keep_rows: o.keep_rows,
    }
}

/// Runs `use_it` on the description of what `model` holds (for a basis factored from its rows).
pub fn with_contents<T>(model: &Model<'_>, use_it: impl FnOnce(&ModelContents<'_>) -> T) -> T {
    let o = owned(model);
    use_it(&contents(model, &o))
}

/// Writes `model` to `path` in `precision` and `layout`; returns the file's size.
pub fn write_converted(
    path: &Path,
    model: &Model<'_>,
    precision: Precision,
    layout: Layout,
) -> Result<u64> {
    write_owned(path, model, &owned(model), precision, layout)
}

/// Writes `model` to `path` with `basis` in place of any basis it had, with its rows or
/// without (`keep_rows`; a model that has none cannot keep them); returns the file's size.
pub fn write_with_basis(
    path: &Path,
    model: &Model<'_>,
    precision: Precision,
    layout: Layout,
    basis: Basis,
    keep_rows: bool,
) -> Result<u64> {
    let o = owned_with_basis(model, basis, keep_rows)?;
    write_owned(path, model, &o, precision, layout)
}

/// The bytes [`write_with_basis`] would write, in memory (`bench`'s basis twins).
pub fn bytes_with_basis(
    model: &Model<'_>,
    precision: Precision,
    layout: Layout,
    basis: Basis,
    keep_rows: bool,
) -> Result<Vec<u8>> {
    let o = owned_with_basis(model, basis, keep_rows)?;
    model_bytes(
        &contents(model, &o),
        &RowSource::Model(model),
        precision,
        layout,
    )
}

/// What `model` holds, with `basis` in place of its own and its rows kept or not.
fn owned_with_basis(model: &Model<'_>, basis: Basis, keep_rows: bool) -> Result<Owned> {
    if keep_rows && !model.has_rows() {
        return Err(Error::InvalidArgument(
            "the model stores no rows to keep (it is a basis model written without them)".into(),
        ));
    }
    let mut o = owned(model);
    o.basis = Some(basis);
    o.keep_rows = keep_rows;
    Ok(o)
}

/// Writes what `o` holds of `model` to `path`, rows and basis from `model`'s own values.
fn write_owned(
    path: &Path,
    model: &Model<'_>,
    o: &Owned,
    precision: Precision,
    layout: Layout,
) -> Result<u64> {
    write_model(
        path,
        &contents(model, o),
        &RowSource::Model(model),
        precision,
        layout,
    )
}

/// The bytes [`write_converted`] would write, in memory.
pub fn converted_bytes(model: &Model<'_>, precision: Precision, layout: Layout) -> Result<Vec<u8>> {
    let o = owned(model);
    model_bytes(
        &contents(model, &o),
        &RowSource::Model(model),
        precision,
        layout,
    )
}

/// Writes `model` to `path` again with `extra` attached after its own attachments (same
/// precision and layout, so its stored values are copied unchanged); returns the file's size.
pub fn write_attached(path: &Path, model: &Model<'_>, extra: Attachment) -> Result<u64> {
    let mut o = owned(model);
    o.attachments.push(extra);
    write_owned(path, model, &o, model.precision(), model.layout())
}
