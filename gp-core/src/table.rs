//! [`MerlTable`]: a borrowed view of a tabulated isotropic BRDF in MERL layout.
//!
//! [`MerlTable`]'s documentation has the details and the examples.

use core::f64::consts::{FRAC_PI_2, PI};

use crate::error::Error;
use crate::geometry::{HalfDiff, IsotropicAngles, Vec3};

/// The MERL channel scales: physical value = stored value × scale (red, green, blue).
pub const MERL_SCALES: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];

/// The standard MERL table: 90 θh × 90 θd × 180 φd bins, 3 channels.
pub const MERL_SHAPE: TableShape = TableShape {
    theta_h: 90,
    theta_d: 90,
    phi_d: 180,
    channels: 3,
};

/// Dimensions of a tabulated BRDF.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct TableShape {
    /// Bins along θh (square-root spaced).
    pub theta_h: u32,
    /// Bins along θd (uniform on [0, π/2)).
    pub theta_d: u32,
    /// Bins along φd (uniform on [0, π)).
    pub phi_d: u32,
    /// Channels: 3 (RGB) or 1 (grey, returned on all three channels).
    pub channels: u32,
}

/// The bin a half/difference angle falls in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BinIndex {
    /// θh bin.
    pub theta_h: u32,
    /// θd bin.
    pub theta_d: u32,
    /// φd bin.
    pub phi_d: u32,
}

/// How a lookup turns angles into a value.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
pub enum Interpolation {
    /// The bin the angles fall in, as the MERL reference does.
    #[default]
    Nearest,
    /// Trilinear blend of the 8 surrounding samples (θ clamps, φd wraps).
    Trilinear,
}

impl TableShape {
    /// A validated shape: every dimension positive, channels 1 or 3, value count fits `usize`.
    pub const fn new(theta_h: u32, theta_d: u32, phi_d: u32, channels: u32) -> Result<Self, Error> {
        if channels != 1 && channels != 3 {
            return Err(Error::UnsupportedChannels { channels });
        }
        let shape = TableShape {
            theta_h,
            theta_d,
            phi_d,
            channels,
        };
        match shape.checked_values() {
            Some(_) if theta_h > 0 && theta_d > 0 && phi_d > 0 => Ok(shape),
            _ => Err(Error::InvalidShape {
                theta_h,
                theta_d,
                phi_d,
            }),
        }
    }

    const fn checked_values(&self) -> Option<usize> {
        let bins = (self.theta_h as u64) * (self.theta_d as u64);
        let bins = match bins.checked_mul(self.phi_d as u64) {
            Some(b) => b,
            None => return None,
        };
        match bins.checked_mul(self.channels as u64) {
            Some(v) if v <= usize::MAX as u64 => Some(v as usize),
            _ => None,
        }
    }

    /// Bins per channel: nθh · nθd · nφd.
    pub const fn bins(&self) -> usize {
        self.theta_h as usize * self.theta_d as usize * self.phi_d as usize
    }

    /// Values in the table: bins × channels.
    pub const fn values(&self) -> usize {
        self.bins() * self.channels as usize
    }

    /// Whether this is the standard 90 × 90 × 180 RGB MERL shape.
    pub fn is_standard(&self) -> bool {
        *self == MERL_SHAPE
    }

    /// Offset of a bin within one channel's plane.
    pub const fn bin_offset(&self, bin: BinIndex) -> usize {
        (bin.theta_h as usize * self.theta_d as usize + bin.theta_d as usize) * self.phi_d as usize
            + bin.phi_d as usize
    }

    /// The bin a flat within-channel offset stands for (inverse of [`bin_offset`](Self::bin_offset)).
    pub const fn bin_at(&self, offset: usize) -> BinIndex {
        let pd = self.phi_d as usize;
        let td = self.theta_d as usize;
        BinIndex {
            theta_h: (offset / (pd * td)) as u32,
            theta_d: ((offset / pd) % td) as u32,
            phi_d: (offset % pd) as u32,
        }
    }

    /// θh of sample `ith`: `(ith / nθh)² · π/2`.
    pub(crate) fn theta_h_angle(&self, ith: u32) -> f64 {
        let u = ith as f64 / self.theta_h as f64;
        u * u * FRAC_PI_2
    }

    /// θd of sample `itd`: `itd / nθd · π/2`.
    pub(crate) fn theta_d_angle(&self, itd: u32) -> f64 {
        itd as f64 / self.theta_d as f64 * FRAC_PI_2
    }

    /// φd of sample `ipd`: `ipd / nφd · π`.
    pub(crate) fn phi_d_angle(&self, ipd: u32) -> f64 {
        ipd as f64 / self.phi_d as f64 * PI
    }

    /// The half/difference angles a bin's sample stands for (φh = 0: the table is isotropic).
    pub fn bin_angles(&self, bin: BinIndex) -> HalfDiff {
        HalfDiff {
            theta_h: self.theta_h_angle(bin.theta_h),
            phi_h: 0.0,
            theta_d: self.theta_d_angle(bin.theta_d),
            phi_d: self.phi_d_angle(bin.phi_d),
        }
    }

    /// Continuous sample coordinates (u, v, w) of the angles: sample `i` sits at `i`.
    /// Non-finite angles map to 0.
    fn coordinates(&self, hd: &IsotropicAngles) -> [f64; 3] {
        let u = if hd.theta_h > 0.0 {
            libm::sqrt(hd.theta_h / FRAC_PI_2) * self.theta_h as f64
        } else {
            0.0
        };
        let v = hd.theta_d / FRAC_PI_2 * self.theta_d as f64;
        // φd and φd + π are the same configuration with ωi and ωo swapped (reciprocity).
        let phi = if hd.phi_d < 0.0 {
            hd.phi_d + PI
        } else {
            hd.phi_d
        };
        let w = phi / PI * self.phi_d as f64;
        [finite_or_zero(u), finite_or_zero(v), finite_or_zero(w)]
    }

    /// The bin the angles fall in, each index clamped to its range (the MERL reference rule).
    pub fn bin_of(&self, hd: &HalfDiff) -> BinIndex {
        self.bin_of_angles(&hd.isotropic())
    }

    /// The bin offset of an f32 pair (ωi, ωo), ωi first as in [`HalfDiff::from_directions`], via
    /// f32 arc tangents: what every nearest f32 lookup uses; `None` for pairs without a bin.
    #[inline]
    pub fn nearest_offset(&self, wi: [f32; 3], wo: [f32; 3]) -> Option<usize> {
        let angles = IsotropicAngles::from_directions(wi, wo).ok()?;
        Some(self.bin_offset(self.bin_of_angles(&angles)))
    }

    /// [`bin_of`](Self::bin_of) from the three angles alone.
    pub(crate) fn bin_of_angles(&self, angles: &IsotropicAngles) -> BinIndex {
        let [u, v, w] = self.coordinates(angles);
        BinIndex {
            theta_h: clamp_index(u, self.theta_h),
            theta_d: clamp_index(v, self.theta_d),
            phi_d: clamp_index(w, self.phi_d),
        }
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// floor(x) clamped to [0, n-1]; `x` is finite.
fn clamp_index(x: f64, n: u32) -> u32 {
    if x <= 0.0 {
        0
    } else if x >= (n - 1) as f64 {
        n - 1
    } else {
        x as u32
    }
}

/// A stored sample type: the file's `f64`, or `f32` for compact tables.
pub trait Sample: Copy + Send + Sync + private::Sealed {
    /// The value as `f64`.
    fn to_f64(self) -> f64;
}

impl Sample for f64 {
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
}

impl Sample for f32 {
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

mod private {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for f32 {}
}

/// A borrowed, validated MERL-layout table. Cheap to copy; `Sync`.
///
/// The data is channel-planar (all red, then all green, then all blue), and within a channel
/// `index = (ith · nθd + itd) · nφd + ipd` (φd fastest), exactly as in a MERL `.binary` file.
/// Stored values are multiplied by the channel scales to give physical BRDF values in sr⁻¹.
/// Negative stored values mean "not measured": lookups never return them (nearest gives 0,
/// trilinear leaves them out of the blend).
///
/// When to use which lookup:
/// - [`Interpolation::Nearest`] is what the MERL reference reader and every renderer built on it
///   do; use it to reproduce published images and for exactness tests.
/// - [`Interpolation::Trilinear`] removes the banding of nearest-bin lookup on smooth materials
///   (θ clamps at the table ends, φd wraps around since φd and φd + π are the same by reciprocity).
///
/// Sample `i` along an axis stands for the angle at the *lower edge* of bin `i`
/// ([`TableShape::bin_angles`]): the reference lookup floors, so a bin holds the
/// value measured at its lower edge, and tabulation writes the value of that angle.
///
/// Any dimensions are accepted (reduced-resolution tables for tests); [`MERL_SHAPE`] is the
/// standard 90 × 90 × 180.
#[derive(Clone, Copy, Debug)]
pub struct MerlTable<'a, S: Sample = f64> {
    shape: TableShape,
    scales: [f64; 3],
    data: &'a [S],
}

impl<'a, S: Sample> MerlTable<'a, S> {
    /// A view of `data` (stored values, channel-planar) with the given shape and channel scales.
    ///
    /// Errors: [`Error::LengthMismatch`] when `data` does not hold `shape.values()` values,
    /// [`Error::InvalidScale`] when a scale is not finite and positive.
    pub fn new(shape: TableShape, scales: [f64; 3], data: &'a [S]) -> Result<Self, Error> {
        let shape = TableShape::new(shape.theta_h, shape.theta_d, shape.phi_d, shape.channels)?;
        if data.len() != shape.values() {
            return Err(Error::LengthMismatch {
                expected: shape.values(),
                actual: data.len(),
            });
        }
        for (channel, s) in scales.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(Error::InvalidScale { channel });
            }
        }
        Ok(MerlTable {
            shape,
            scales,
            data,
        })
    }

    /// The table's dimensions.
    pub fn shape(&self) -> TableShape {
        self.shape
    }

    /// The channel scales.
    pub fn scales(&self) -> [f64; 3] {
        self.scales
    }

    /// The stored values, channel-planar.
    pub fn data(&self) -> &'a [S] {
        self.data
    }

    /// Physical RGB at a bin; missing channels (negative stored values) are 0.
    pub fn bin_value(&self, bin: BinIndex) -> [f64; 3] {
        self.offset_value(self.shape.bin_offset(bin))
    }

    /// [`bin_value`](Self::bin_value) at a flat within-channel offset (`< bins`).
    #[inline]
    pub(crate) fn offset_value(&self, off: usize) -> [f64; 3] {
        let mut rgb = [0.0; 3];
        for (c, out) in rgb.iter_mut().enumerate() {
            let plane = if self.shape.channels == 1 { 0 } else { c };
            let s = self.data[plane * self.shape.bins() + off].to_f64();
            *out = if s > 0.0 { s * self.scales[c] } else { 0.0 };
        }
        rgb
    }

    /// Nearest-bin physical RGB at the given angles (the MERL reference lookup, but missing → 0).
    pub fn nearest(&self, hd: &HalfDiff) -> [f64; 3] {
        self.bin_value(self.shape.bin_of(hd))
    }

    /// Trilinear physical RGB at the given angles. Missing samples are left out and the weights
    /// of the others renormalised; a channel with no valid sample is 0.
    pub fn trilinear(&self, hd: &HalfDiff) -> [f64; 3] {
        let s = self.shape;
        trilinear_blend(s, hd, |off| {
            let mut v = [None; 3];
            for (c, out) in v.iter_mut().enumerate() {
                let plane = if s.channels == 1 { 0 } else { c };
                let x = self.data[plane * s.bins() + off].to_f64();
                if x >= 0.0 {
                    *out = Some(x * self.scales[c]);
                }
            }
            v
        })
    }

    /// Physical RGB at the given angles with the chosen interpolation.
    pub(crate) fn lookup(&self, hd: &HalfDiff, interp: Interpolation) -> [f64; 3] {
        match interp {
            Interpolation::Nearest => self.nearest(hd),
            Interpolation::Trilinear => self.trilinear(hd),
        }
    }

    /// The BRDF at ωo (towards the viewer), ωi (towards the light), in that order, local frame;
    /// 0 below the horizon and for zero-length or non-finite directions.
    pub fn eval(&self, wo: Vec3, wi: Vec3, interp: Interpolation) -> [f64; 3] {
        match HalfDiff::from_directions(wi, wo) {
            Ok(hd) => self.lookup(&hd, interp),
            Err(_) => [0.0; 3],
        }
    }
}

/// Trilinear blend of the 8 samples around `hd`: `sample(offset)` gives a bin's RGB, `None` for
/// a missing channel, which is left out (the other weights are renormalised; a channel with no
/// valid sample is 0). Shared by every tabulated source (tables, materials).
pub fn trilinear_blend(
    shape: TableShape,
    hd: &HalfDiff,
    sample: impl Fn(usize) -> [Option<f64>; 3],
) -> [f64; 3] {
    let [u, v, w] = shape.coordinates(&hd.isotropic());
    let (h0, h1, fh) = clamped_pair(u, shape.theta_h);
    let (d0, d1, fd) = clamped_pair(v, shape.theta_d);
    let (p0, p1, fp) = wrapped_pair(w, shape.phi_d);
    let mut sum = [0.0f64; 3];
    let mut weight = [0.0f64; 3];
    for (ith, wh) in [(h0, 1.0 - fh), (h1, fh)] {
        for (itd, wd) in [(d0, 1.0 - fd), (d1, fd)] {
            for (ipd, wp) in [(p0, 1.0 - fp), (p1, fp)] {
                let wt = wh * wd * wp;
                if wt == 0.0 {
                    continue;
                }
                let off = shape.bin_offset(BinIndex {
                    theta_h: ith,
                    theta_d: itd,
                    phi_d: ipd,
                });
                for (c, x) in sample(off).into_iter().enumerate() {
                    if let Some(x) = x {
                        sum[c] += wt * x;
                        weight[c] += wt;
                    }
                }
            }
        }
    }
    let mut rgb = [0.0; 3];
    for c in 0..3 {
        if weight[c] > 0.0 {
            rgb[c] = sum[c] / weight[c];
        }
    }
    rgb
}

/// Lower and upper sample along a clamped axis, and the blend fraction towards the upper one.
fn clamped_pair(x: f64, n: u32) -> (u32, u32, f64) {
    let i0 = clamp_index(x, n);
    if i0 + 1 >= n || x <= 0.0 {
        return (i0, i0, 0.0);
    }
    (i0, i0 + 1, x - i0 as f64)
}

/// Lower and upper sample along the periodic φd axis (sample n wraps to 0).
fn wrapped_pair(x: f64, n: u32) -> (u32, u32, f64) {
    let i0 = clamp_index(x, n);
    let f = libm::fmin(libm::fmax(x - i0 as f64, 0.0), 1.0);
    (i0, (i0 + 1) % n, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_validation() {
        assert_eq!(
            TableShape::new(0, 90, 180, 3),
            Err(Error::InvalidShape {
                theta_h: 0,
                theta_d: 90,
                phi_d: 180
            })
        );
        assert_eq!(
            TableShape::new(90, 90, 180, 2),
            Err(Error::UnsupportedChannels { channels: 2 })
        );
        assert_eq!(
            TableShape::new(u32::MAX, u32::MAX, u32::MAX, 3),
            Err(Error::InvalidShape {
                theta_h: u32::MAX,
                theta_d: u32::MAX,
                phi_d: u32::MAX
            })
        );
        assert_eq!(TableShape::new(90, 90, 180, 3).unwrap().values(), 4_374_000);
    }

    #[test]
    fn offsets_follow_the_merl_layout() {
        let s = MERL_SHAPE;
        let b = BinIndex {
            theta_h: 2,
            theta_d: 3,
            phi_d: 5,
        };
        assert_eq!(s.bin_offset(b), (2 * 90 + 3) * 180 + 5);
        assert_eq!(s.bin_at(s.bin_offset(b)), b);
    }

    #[test]
    fn reference_index_rules() {
        let s = MERL_SHAPE;
        // θh = (k/90)² · π/2 is the lower edge of bin k; a hair above stays in k.
        for k in [0u32, 1, 7, 45, 89] {
            let mut hd = s.bin_angles(BinIndex {
                theta_h: k,
                theta_d: 0,
                phi_d: 0,
            });
            hd.theta_h *= 1.0 + 1e-9;
            hd.theta_h += 1e-15;
            assert_eq!(s.bin_of(&hd).theta_h, k);
        }
        // Negative φd folds by +π; out-of-range angles clamp.
        let hd = HalfDiff {
            theta_h: 10.0,
            phi_h: 0.0,
            theta_d: 10.0,
            phi_d: -PI / 2.0 + 1e-12,
        };
        let b = s.bin_of(&hd);
        assert_eq!((b.theta_h, b.theta_d, b.phi_d), (89, 89, 90));
        let nan = HalfDiff {
            theta_h: f64::NAN,
            phi_h: 0.0,
            theta_d: f64::NAN,
            phi_d: f64::NAN,
        };
        assert_eq!(
            s.bin_of(&nan),
            BinIndex {
                theta_h: 0,
                theta_d: 0,
                phi_d: 0
            }
        );
    }
}
