//! `/api/table`: the material at a latent point as a compact table for a shader — RGB per bin in
//! gp-core's bin order, at the model's resolution or a reduced one, as f16 or f32.
//!
//! A reduced table's sample (ith, itd, ipd) holds the material's trilinear lookup (every row,
//! negative values clamped) at that sample's angles ([`TableShape::bin_angles`]), so that a
//! shader's trilinear lookup of the reduced table with gp-core's rule approximates the
//! material's own. The full table is the baked material ([`Material::bake`]): the model's own
//! samples, −1 where the model has no data. docs/EXPLORER.md has the lookup rule.
//! [`environment_texels`] is `/api/environment`'s answer.

use gp_core::host::trilinear_blend;
use gp_core::{Interpolation, Material, MaterialOptions, TableShape, EXACT_CAPACITY};

use crate::picture::environments;
use crate::serve::explorer::Explorer;
use crate::serve::ApiError;

/// The default `resolution`, each axis clamped to the model's own.
pub const DEFAULT_RESOLUTION: [u32; 3] = [45, 45, 90];
/// The smallest axis of a table (trilinear lookups need two samples).
pub const MIN_AXIS: u32 = 2;

/// How the values are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// IEEE half floats, little-endian (values beyond 65504 saturate there).
    F16,
    /// IEEE single floats, little-endian.
    F32,
}

impl Encoding {
    /// `encoding`'s value (default f16); the error names the parameter.
    pub fn parse(text: Option<&str>) -> Result<Self, String> {
        match text {
            None | Some("f16") => Ok(Encoding::F16),
            Some("f32") => Ok(Encoding::F32),
            Some(other) => Err(format!("encoding: {other:?} is not f16 or f32")),
        }
    }

    /// Its name, as the `X-Table-Encoding` header gives it.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::F16 => "f16",
            Encoding::F32 => "f32",
        }
    }

    /// Bytes per value.
    pub fn bytes(self) -> usize {
        match self {
            Encoding::F16 => 2,
            Encoding::F32 => 4,
        }
    }
}

/// The table shape `resolution` asks for (`TxDxP` or `full`; default
/// [`DEFAULT_RESOLUTION`] clamped to `model`'s shape), each axis from [`MIN_AXIS`] to the
/// model's own. The error names the parameter.
pub fn parse_resolution(text: Option<&str>, model: TableShape) -> Result<TableShape, String> {
    let own = [model.theta_h, model.theta_d, model.phi_d];
    let dims = match text {
        None => [0, 1, 2].map(|k| DEFAULT_RESOLUTION[k].min(own[k]).max(MIN_AXIS.min(own[k]))),
        Some("full") => own,
        Some(text) => {
            let parts: Vec<&str> = text.split('x').collect();
            if parts.len() != 3 {
                return Err(format!(
                    "resolution: {text:?} is not TxDxP (e.g. 45x45x90) or full"
                ));
            }
            let mut dims = [0u32; 3];
            for (k, (d, p)) in dims.iter_mut().zip(parts).enumerate() {
                let axis = ["θh", "θd", "φd"][k];
                *d = p.trim().parse().map_err(|_| {
                    format!("resolution: {axis} {p:?} of {text:?} is not a whole number")
                })?;
                if !(MIN_AXIS..=own[k]).contains(d) {
                    return Err(format!(
                        "resolution: {axis} {d} is out of range ({MIN_AXIS} to the model's {})",
                        own[k]
                    ));
                }
            }
            dims
        }
    };
    TableShape::new(dims[0], dims[1], dims[2], 3).map_err(|e| format!("resolution: {e}"))
}

/// A table as `/api/table` sends it.
#[derive(Clone, Debug)]
pub struct EncodedTable {
    /// Its shape.
    pub shape: TableShape,
    /// Its encoding.
    pub encoding: Encoding,
    /// bins × 3 values, RGB interleaved per bin, bins in gp-core's order, little-endian.
    pub bytes: Vec<u8>,
}

/// The table's values (bins × 3, RGB interleaved per bin, gp-core's bin order) of `material`
/// at `shape`: the bake when `shape` is the model's own, else the material's trilinear lookup
/// of its bake at each sample's angles, clamped at 0 (bake and lookup agree to f32 rounding).
pub fn table_values<const M: usize>(
    material: &Material<'_, M>,
    shape: TableShape,
) -> Result<Vec<f32>, ApiError> {
    let own = material.model().table_shape();
    let bins = own.bins();
    let mut baked = vec![0.0f32; 3 * bins];
    material
        .bake(&mut baked)
        .map_err(|e| ApiError::internal(format!("bake: {e}")))?;
    let mut out = vec![0.0f32; 3 * shape.bins()];
    if same_bins(shape, own) {
        for (b, rgb) in out.chunks_exact_mut(3).enumerate() {
            for (c, v) in rgb.iter_mut().enumerate() {
                *v = baked[c * bins + b];
            }
        }
        return Ok(out);
    }
    let sample = |b: usize| {
        [0, 1, 2].map(|c| {
            let v = baked[c * bins + b];
            (v >= 0.0).then_some(f64::from(v))
        })
    };
    for (b, rgb) in out.chunks_exact_mut(3).enumerate() {
        let hd = shape.bin_angles(shape.bin_at(b));
        let v = trilinear_blend(own, &hd, sample);
        for (o, x) in rgb.iter_mut().zip(v) {
            let x = x.max(0.0) as f32;
            *o = if x.is_finite() { x } else { 0.0 };
        }
    }
    Ok(out)
}

fn same_bins(a: TableShape, b: TableShape) -> bool {
    (a.theta_h, a.theta_d, a.phi_d) == (b.theta_h, b.theta_d, b.phi_d)
}

/// `values` in `encoding`, little-endian.
pub fn encode(values: &[f32], encoding: Encoding) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(values.len() * encoding.bytes());
    match encoding {
        Encoding::F32 => values
            .iter()
            .for_each(|v| bytes.extend_from_slice(&v.to_le_bytes())),
        Encoding::F16 => values.iter().for_each(|v| {
            let h = half::f16::from_f32(v.clamp(-65504.0, 65504.0));
            bytes.extend_from_slice(&h.to_le_bytes());
        }),
    }
    bytes
}

/// `/api/environment`: the built-in environment `name`'s texels as f32 RGB, little-endian,
/// row-major, top row (+y) first, and its width and height. The error names the parameter.
pub fn environment_texels(name: Option<&str>) -> Result<(Vec<u8>, usize, usize), String> {
    let names = environments::NAMES.join(", ");
    let name = name.ok_or_else(|| format!("name: missing (one of {names})"))?;
    let env = environments::by_name(name)
        .ok_or_else(|| format!("name: {name:?} is not a built-in environment ({names})"))?;
    let bytes = env
        .texels()
        .iter()
        .flatten()
        .flat_map(|v| (*v as f32).to_le_bytes())
        .collect();
    Ok((bytes, env.width(), env.height()))
}

impl Explorer {
    /// `/api/table`: the material at `latent` (every row, trilinear, clamped: `/api/render.png`'s
    /// options) as a table of `shape` in `encoding`.
    pub fn table(
        &self,
        latent: &[f64],
        shape: TableShape,
        encoding: Encoding,
    ) -> Result<EncodedTable, ApiError> {
        let model = self.model()?;
        let options = MaterialOptions {
            interpolation: Interpolation::Trilinear,
            clamp_negative: true,
            ..Default::default()
        };
        let mut scratch = vec![0.0; model.material_count()];
        let m: Material<'_, EXACT_CAPACITY> =
            Material::new_with_scratch(&model, latent, options, &mut scratch)
                .map_err(|e| ApiError::bad_request(format!("latent: {e}")))?;
        let values = table_values(&m, shape)?;
        Ok(EncodedTable {
            shape,
            encoding,
            bytes: encode(&values, encoding),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(t: u32, d: u32, p: u32) -> TableShape {
        TableShape::new(t, d, p, 3).unwrap()
    }

    #[test]
    fn resolutions_default_clamp_and_errors_name_the_parameter() {
        let merl = gp_core::MERL_SHAPE;
        assert_eq!(parse_resolution(None, merl).unwrap(), shape(45, 45, 90));
        assert_eq!(
            parse_resolution(None, shape(16, 16, 32)).unwrap(),
            shape(16, 16, 32)
        );
        assert_eq!(parse_resolution(Some("full"), merl).unwrap(), merl);
        assert_eq!(
            parse_resolution(Some("2x3x4"), merl).unwrap(),
            shape(2, 3, 4)
        );
        for bad in [
            "1x45x90",
            "91x45x90",
            "45x45",
            "45x45x90x1",
            "ax45x90",
            "",
            "45x-1x90",
        ] {
            let e = parse_resolution(Some(bad), merl).unwrap_err();
            assert!(e.starts_with("resolution: "), "{bad}: {e}");
        }
        assert!(parse_resolution(Some("17x16x32"), shape(16, 16, 32))
            .unwrap_err()
            .contains("model's 16"));
    }

    #[test]
    fn encodings() {
        assert_eq!(Encoding::parse(None).unwrap(), Encoding::F16);
        assert_eq!(Encoding::parse(Some("f32")).unwrap(), Encoding::F32);
        assert!(Encoding::parse(Some("f64"))
            .unwrap_err()
            .starts_with("encoding: "));
        let b = encode(&[1.0, -1.0, 1e9, 0.5], Encoding::F16);
        let back: Vec<f32> = b
            .chunks_exact(2)
            .map(|c| half::f16::from_le_bytes([c[0], c[1]]).to_f32())
            .collect();
        assert_eq!(back, vec![1.0, -1.0, 65504.0, 0.5]);
        assert_eq!(encode(&[2.0], Encoding::F32), 2.0f32.to_le_bytes().to_vec());
    }
}
