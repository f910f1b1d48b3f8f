//! What a model holds besides its rows ([`ModelContents`]), and where its rows come from
//! ([`RowSource`]).

use std::borrow::Cow;
use std::ops::Range;

use gp_core::host::format::{FitReport, Layout};
use gp_core::host::DataSpaceExt;
use gp_core::host::ModelExt;
use gp_core::{DataSpace, Model, TableShape};

use crate::error::{Error, Result};
use crate::io::inputs::InputSet;

/// Everything in a model but its rows. Values are physical (MERL scales applied); per-bin
/// arrays are channel-planar (3 · bins).
#[derive(Clone, Copy, Debug)]
pub struct ModelContents<'a> {
    /// Material names, one per row (no NUL).
    pub names: &'a [String],
    /// Table shape.
    pub shape: TableShape,
    /// Latent dimension d.
    pub latent_dim: usize,
    /// Latent points, N × d row-major.
    pub latent: &'a [f64],
    /// Lower Cholesky factor of K + (δ + jitter) I, N × N row-major.
    pub factor: &'a [f64],
    /// The nugget δ.
    pub nugget: f64,
    /// The fit report.
    pub report: FitReport,
    /// Per bin: valid (measured) in every input.
    pub valid: &'a [bool],
    /// Mean material; 0 at invalid bins.
    pub mean: &'a [f64],
    /// ‖Zc_i‖₂ per material.
    pub deviation_norms: &'a [f64],
    /// max |Zc_i| per material.
    pub deviation_max: &'a [f64],
    /// max |Z_i| per material, then the mean's (N + 1): they set the f16 row scales.
    pub value_max: &'a [f64],
    /// The data space the mean and rows are in.
    pub space: DataSpace,
    /// Its scale per value, channel-interleaved (3 · bins), or empty when it has none.
    pub space_scales: &'a [f32],
    /// Per-material vectors stored with the model ([`gp_core::Material::attachment`]).
    pub attachments: &'a [Attachment],
    /// A truncated basis of the centred rows, stored besides (or instead of) the rows.
    pub basis: Option<&'a Basis>,
    /// Whether the rows are written (a basis model may leave them out; any other keeps them).
    pub keep_rows: bool,
}

/// A truncated basis of a model's centred rows in its data space, `Zc = U S Vᵀ`: the first K
/// vectors `B_k = Zcᵀ U_k` and what bounds the rest (format version 5).
#[derive(Clone, Debug, PartialEq)]
pub struct Basis {
    /// Uᵀ, N × N row-major: row k is component k's weight on each material.
    pub projection: Vec<f64>,
    /// The singular values S_k, decreasing (N).
    pub singular_values: Vec<f64>,
    /// max |B_k| over the valid values, every component (N).
    pub component_max: Vec<f64>,
    /// The stored vectors B_0 … B_{K−1}, each channel-planar (3 · bins), 0 at invalid bins.
    pub vectors: Vec<Vec<f32>>,
}

impl Basis {
    /// The basis `model` stores (None without one), its vectors in the data space.
    pub fn of_model(model: &Model<'_>) -> Option<Self> {
        let (n, k, bins) = (
            model.material_count(),
            model.basis_len(),
            model.table_shape().bins(),
        );
        if k == 0 {
            return None;
        }
        Some(Basis {
            projection: (0..n * n)
                .map(|ki| model.basis_projection(ki / n, ki % n))
                .collect(),
            singular_values: (0..n).map(|j| model.singular_value(j)).collect(),
            component_max: (0..n).map(|j| model.component_max(j)).collect(),
            vectors: (0..k)
                .map(|j| {
                    (0..3 * bins)
                        .map(|cb| {
                            (model.basis_value(j, cb / bins, cb % bins) as f64
                                * model.basis_scale(j)) as f32
                        })
                        .collect()
                })
                .collect(),
        })
    }
}

/// A per-material vector stored with a model: N rows of `len` values, interpolated with each
/// material's kriging weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Attachment {
    /// Its name: unique in the model, non-empty, no NUL.
    pub name: String,
    /// Values per material, K.
    pub len: usize,
    /// The rows, N × K row-major, in the model's material order.
    pub rows: Vec<f64>,
    /// The mean row ā (K), which takes the weight the rows do not.
    pub mean: Vec<f64>,
}

impl Attachment {
    /// An attachment of N = `rows.len() / len` rows, its mean the rows' mean (in f64).
    pub fn new(name: impl Into<String>, len: usize, rows: Vec<f64>) -> Self {
        let n = rows.len().checked_div(len).unwrap_or(0);
        let mut mean = vec![0.0; len];
        for row in rows.chunks_exact(len.max(1)) {
            mean.iter_mut().zip(row).for_each(|(m, v)| *m += v);
        }
        mean.iter_mut().for_each(|m| *m /= n.max(1) as f64);
        Attachment {
            name: name.into(),
            len,
            rows,
            mean,
        }
    }

    /// max over k of |aᵢ − ā| per material, of the values as stored (f32), so that a model
    /// written again (`convert`, `attach`) stores the same bounds.
    pub fn deviation_max(&self) -> Vec<f64> {
        let stored = |v: f64| v as f32 as f64;
        self.rows
            .chunks_exact(self.len.max(1))
            .map(|row| {
                row.iter()
                    .zip(&self.mean)
                    .fold(0.0f64, |m, (v, a)| m.max((stored(*v) - stored(*a)).abs()))
            })
            .collect()
    }

    /// Attachment `a` of `model`, as stored (f32 values, widened).
    pub fn of_model(model: &Model<'_>, a: usize) -> Self {
        let (n, len) = (model.material_count(), model.attachment_len(a));
        Attachment {
            name: model.attachment_name(a).unwrap_or("").to_string(),
            len,
            rows: (0..n * len)
                .map(|ik| model.attachment_value(a, ik / len, ik % len) as f64)
                .collect(),
            mean: (0..len)
                .map(|k| model.attachment_value(a, n, k) as f64)
                .collect(),
        }
    }
}

/// The scale of channel `c`, bin `b` in channel-interleaved space scales (1 where there are
/// none, as for spaces without scales).
pub(crate) fn scale_at(scales: &[f32], c: usize, b: usize) -> f64 {
    scales.get(b * 3 + c).map_or(1.0, |s| *s as f64)
}

impl ModelContents<'_> {
    /// A physical value of channel `c`, bin `b` in the contents' data space.
    pub(crate) fn in_space(&self, rho: f64, c: usize, b: usize) -> f64 {
        match self.space {
            DataSpace::Linear => rho,
            space => space.from_physical(rho, scale_at(self.space_scales, c, b)),
        }
    }

    /// Checks that every array has the length N, d and the shape imply.
    pub(crate) fn check(&self) -> Result<()> {
        let (n, d, bins) = (self.names.len(), self.latent_dim, self.shape.bins());
        let lengths = [
            ("latent", self.latent.len(), n * d),
            ("factor", self.factor.len(), n * n),
            ("valid", self.valid.len(), bins),
            ("mean", self.mean.len(), 3 * bins),
            ("deviation_norms", self.deviation_norms.len(), n),
            ("deviation_max", self.deviation_max.len(), n),
            ("value_max", self.value_max.len(), n + 1),
            (
                "space_scales",
                self.space_scales.len(),
                if self.space.has_scales() { 3 * bins } else { 0 },
            ),
        ];
        for (what, got, want) in lengths {
            if got != want {
                return Err(Error::Internal(format!(
                    "model contents: {what} holds {got} values, not {want}"
                )));
            }
        }
        if let Some(basis) = self.basis {
            let k = basis.vectors.len();
            if k == 0
                || k > n
                || basis.projection.len() != n * n
                || basis.singular_values.len() != n
                || basis.component_max.len() != n
                || basis.vectors.iter().any(|v| v.len() != 3 * bins)
            {
                return Err(Error::Internal(format!(
                    "model contents: a basis of {k} vectors for {n} materials of {bins} bins \
                     has arrays of other lengths"
                )));
            }
        } else if !self.keep_rows {
            return Err(Error::Internal(
                "model contents: a model without a basis must keep its rows".into(),
            ));
        }
        if self.attachments.len() > gp_core::host::format::MAX_ATTACHMENTS as usize {
            return Err(Error::InvalidArgument(format!(
                "a model holds at most {} attachments",
                gp_core::host::format::MAX_ATTACHMENTS
            )));
        }
        for (k, a) in self.attachments.iter().enumerate() {
            if a.name.is_empty() || a.name.contains('\0') {
                return Err(Error::InvalidArgument(format!(
                    "attachment name {:?} must be non-empty and hold no NUL",
                    a.name
                )));
            }
            if self.attachments[..k].iter().any(|b| b.name == a.name) {
                return Err(Error::InvalidArgument(format!(
                    "the model already has an attachment named {:?}; names must be unique",
                    a.name
                )));
            }
            if a.len == 0
                || a.len > u32::MAX as usize
                || a.rows.len() != n * a.len
                || a.mean.len() != a.len
            {
                return Err(Error::Internal(format!(
                    "attachment {:?}: {} rows of {} values for {n} materials",
                    a.name,
                    a.rows.len(),
                    a.len
                )));
            }
            if let Some(i) = a
                .rows
                .iter()
                .chain(&a.mean)
                .position(|v| !(*v as f32).is_finite())
            {
                return Err(Error::InvalidArgument(format!(
                    "attachment {:?}: value {i} is not finite in f32",
                    a.name
                )));
            }
        }
        Ok(())
    }
}

/// Where the writer gets the rows: physical f32 values, channel-planar, 0 at bins that are not
/// valid in every input.
#[derive(Clone, Copy, Debug)]
pub enum RowSource<'a> {
    /// Rows held in memory, N × (3 · bins).
    Memory(&'a [Vec<f32>]),
    /// The fit's inputs, read from their files again (`fit --low-memory`).
    Inputs(&'a InputSet),
    /// The stored rows of an existing model (`convert`): its stored values times its row scales.
    Model(&'a gp_core::Model<'a>),
}

impl RowSource<'_> {
    /// Row `i`, whole (3 · bins values).
    pub(crate) fn row(&self, i: usize, contents: &ModelContents<'_>) -> Result<Cow<'_, [f32]>> {
        let bins = contents.shape.bins();
        Ok(match self {
            RowSource::Memory(rows) => Cow::Borrowed(&rows[i][..]),
            RowSource::Inputs(inputs) => {
                let m = crate::io::merl::MerlFile::read(&inputs.paths[i])?;
                Cow::Owned(
                    (0..3 * bins)
                        .map(|cb| {
                            let (c, b) = (cb / bins, cb % bins);
                            if contents.valid[b] {
                                let rho = m.values[cb] * gp_core::MERL_SCALES[c];
                                contents.in_space(rho, c, b) as f32
                            } else {
                                0.0
                            }
                        })
                        .collect(),
                )
            }
            RowSource::Model(model) => Cow::Owned(
                (0..3 * bins)
                    .map(|cb| physical(model, i, cb / bins, cb % bins))
                    .collect(),
            ),
        })
    }

    /// Bins `range` of every row: `out[i][c · len + k]` is row i, channel c, bin `start + k`.
    pub(crate) fn chunk(
        &self,
        range: Range<usize>,
        contents: &ModelContents<'_>,
    ) -> Result<Vec<Vec<f32>>> {
        let bins = contents.shape.bins();
        let len = range.len();
        Ok(match self {
            RowSource::Memory(rows) => rows
                .iter()
                .map(|r| {
                    (0..3)
                        .flat_map(|c| {
                            r[c * bins + range.start..c * bins + range.end]
                                .iter()
                                .copied()
                        })
                        .collect()
                })
                .collect(),
            RowSource::Inputs(inputs) => inputs
                .read_chunk(range.clone())?
                .into_iter()
                .map(|r| {
                    (0..3 * len)
                        .map(|ck| {
                            let (c, b) = (ck / len, range.start + ck % len);
                            if contents.valid[b] {
                                contents.in_space(r[ck], c, b) as f32
                            } else {
                                0.0
                            }
                        })
                        .collect()
                })
                .collect(),
            RowSource::Model(model) if model.layout() == Layout::BinMajor => {
                // Bin by bin: each bin's block of rows is read once, sequentially.
                let n = contents.names.len();
                let mut out = vec![vec![0.0f32; 3 * len]; n];
                for k in 0..len {
                    for (i, row) in out.iter_mut().enumerate() {
                        for c in 0..3 {
                            row[c * len + k] = physical(model, i, c, range.start + k);
                        }
                    }
                }
                out
            }
            RowSource::Model(model) => (0..contents.names.len())
                .map(|i| {
                    (0..3 * len)
                        .map(|ck| physical(model, i, ck / len, range.start + ck % len))
                        .collect()
                })
                .collect(),
        })
    }
}

/// A stored value of row `i` of `model` (N: the mean) in physical units.
pub(crate) fn physical(model: &Model<'_>, i: usize, c: usize, b: usize) -> f32 {
    let stored = if i == model.material_count() {
        model.mean_value(c, b)
    } else {
        model.row_value(i, c, b)
    };
    (stored as f64 * model.row_scale(i)) as f32
}
