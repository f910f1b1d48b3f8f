//! What a model holds besides its rows ([`ModelContents`]), and where its rows come from
//! ([`RowSource`]).

use std::borrow::Cow;
use std::ops::Range;

use gp_core::format::FitReport;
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
