//! An orbiting camera for sphere renders. The renderer's camera is fixed (orthographic, looking
//! down −z); for a sphere, moving the camera around it is the same as turning the world — the
//! lights and the environment — the other way, so an [`Orbit`] is applied as a rotation of the
//! world into the camera's frame.

use gp_core::Vec3;

use crate::error::{Error, Result};
use crate::picture::render::{Environment, Light};

/// The largest |elevation| accepted, degrees (at ±90° the camera's up vector is undefined).
pub const MAX_ELEVATION: f64 = 89.0;

/// Where the camera sits, in degrees: the direction from the sphere's centre to the camera is
/// `(sin a · cos e, sin e, cos a · cos e)` in the world frame (+y up, +z the default camera), for
/// azimuth a (positive: towards +x, the camera circles to the right around +y) and elevation e
/// (positive: above). (0, 0) is the default view.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Orbit {
    /// Azimuth around +y, degrees.
    pub azimuth: f64,
    /// Elevation above the xz plane, degrees, within ±[`MAX_ELEVATION`].
    pub elevation: f64,
}

impl Orbit {
    /// A checked orbit: finite angles, |elevation| ≤ [`MAX_ELEVATION`].
    pub fn new(azimuth: f64, elevation: f64) -> Result<Self> {
        if !azimuth.is_finite() {
            return Err(Error::InvalidArgument(format!(
                "--camera-azimuth {azimuth} is not a finite number"
            )));
        }
        if !(elevation.is_finite() && elevation.abs() <= MAX_ELEVATION) {
            return Err(Error::InvalidArgument(format!(
                "--camera-elevation {elevation} is not within ±{MAX_ELEVATION}"
            )));
        }
        Ok(Orbit { azimuth, elevation })
    }

    /// Whether this is the default view (no rotation).
    pub fn is_identity(&self) -> bool {
        self.azimuth == 0.0 && self.elevation == 0.0
    }

    /// World to camera: the rows are the camera's right, up and backward (towards the camera)
    /// axes in world coordinates, so that `R · w` is world direction w in the camera frame.
    pub fn world_to_camera(&self) -> [Vec3; 3] {
        let (sa, ca) = self.azimuth.to_radians().sin_cos();
        let (se, ce) = self.elevation.to_radians().sin_cos();
        let back = [sa * ce, se, ca * ce];
        let right = [ca, 0.0, -sa];
        // up = back × right
        let up = [
            back[1] * right[2] - back[2] * right[1],
            back[2] * right[0] - back[0] * right[2],
            back[0] * right[1] - back[1] * right[0],
        ];
        [right, up, back]
    }

    /// A world-frame direction in the camera frame.
    pub fn to_camera(&self, w: Vec3) -> Vec3 {
        self.world_to_camera()
            .map(|r| r[0] * w[0] + r[1] * w[1] + r[2] * w[2])
    }

    /// `lights` (world frame) in the camera frame.
    pub fn lights(&self, lights: &[Light]) -> Vec<Light> {
        lights
            .iter()
            .map(|l| Light {
                direction: self.to_camera(l.direction),
                irradiance: l.irradiance,
            })
            .collect()
    }

    /// `environment` (world frame) seen from the camera; unchanged for the default view.
    pub fn environment(&self, environment: Environment) -> Environment {
        if self.is_identity() {
            environment
        } else {
            environment.rotated(self.world_to_camera())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() < 1e-12)
    }

    #[test]
    fn the_camera_direction_becomes_plus_z() {
        for (a, e) in [(0.0, 0.0), (30.0, 20.0), (-120.0, -45.0), (200.0, 89.0)] {
            let o = Orbit::new(a, e).unwrap();
            let (sa, ca) = f64::to_radians(a).sin_cos();
            let (se, ce) = f64::to_radians(e).sin_cos();
            assert!(close(o.to_camera([sa * ce, se, ca * ce]), [0.0, 0.0, 1.0]));
            // Orthonormal rows.
            let r = o.world_to_camera();
            for i in 0..3 {
                for j in 0..3 {
                    let d: f64 = (0..3).map(|k| r[i][k] * r[j][k]).sum();
                    assert!((d - f64::from(u8::from(i == j))).abs() < 1e-12);
                }
            }
        }
        // A camera moved to +x sees the world's +x light head-on.
        let o = Orbit::new(90.0, 0.0).unwrap();
        assert!(close(o.to_camera([1.0, 0.0, 0.0]), [0.0, 0.0, 1.0]));
        assert!(close(o.to_camera([0.0, 1.0, 0.0]), [0.0, 1.0, 0.0]));
        assert!(Orbit::new(0.0, 90.0).is_err());
        assert!(Orbit::new(f64::NAN, 0.0).is_err());
    }

    #[test]
    fn a_rotated_environment_reads_the_world_direction() {
        let env = Environment::from_fn(8, 4, |e, a| [e, a, 0.0]).unwrap();
        let o = Orbit::new(40.0, 25.0).unwrap();
        let turned = o.environment(env.clone());
        let w = [0.3f64, 0.5, -0.8];
        let l = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        let w = w.map(|v| v / l);
        assert_eq!(turned.radiance(o.to_camera(w)), env.radiance(w));
    }
}
