//! Built-in environments, by name: what `gp-train render --environment NAME`, the leave-one-out
//! image errors and the explorer's `/api/environment` light with. Each is a small linear
//! latitude–longitude [`Environment`] made in code, so it can hold radiance far above the 1.0
//! an 8-bit PNG can (the sky's sun is 40).

use crate::picture::render::Environment;

/// The names [`by_name`] knows, in the order the documentation lists them.
pub const NAMES: [&str; 2] = ["sky", "dome"];

/// Texels per row of every built-in environment.
pub const WIDTH: usize = 64;
/// Rows of every built-in environment.
pub const HEIGHT: usize = 32;

/// The built-in environment called `name`, if there is one.
pub fn by_name(name: &str) -> Option<Environment> {
    match name {
        "sky" => Some(sky()),
        "dome" => Some(dome()),
        _ => None,
    }
}

/// A small sky: a warm sun (radiance 40, 36, 30) 35° above the horizon behind the viewer's left
/// shoulder, a blue gradient above the horizon and a dim ground, as a 64 × 32
/// latitude–longitude image.
pub fn sky() -> Environment {
    let sky = |elevation: f64, azimuth: f64| {
        if elevation < 0.0 {
            return [0.05, 0.045, 0.04];
        }
        if (elevation - 35.0).abs() < 6.0 && (azimuth - 110.0).abs() < 6.0 {
            return [40.0, 36.0, 30.0];
        }
        let t = elevation / 90.0;
        [0.35 + 0.15 * t, 0.45 + 0.2 * t, 0.6 + 0.35 * t]
    };
    // Cannot fail: the size is not zero.
    Environment::from_fn(WIDTH, HEIGHT, sky).unwrap_or_else(|_| Environment::uniform([0.5; 3]))
}

/// A soft overcast dome: the CIE overcast sky's gradient, `L(e) = (1 + 2 sin e) / 3` of its
/// zenith radiance (1.2) at elevation e, slightly cool, over a dim neutral ground (0.08), as a
/// 64 × 32 latitude–longitude image. No sun: it shows a material's shape without a highlight.
pub fn dome() -> Environment {
    let dome = |elevation: f64, _azimuth: f64| {
        if elevation < 0.0 {
            return [0.08, 0.08, 0.08];
        }
        let l = 1.2 * (1.0 + 2.0 * elevation.to_radians().sin()) / 3.0;
        [0.97 * l, 0.99 * l, 1.03 * l]
    };
    Environment::from_fn(WIDTH, HEIGHT, dome).unwrap_or_else(|_| Environment::uniform([0.5; 3]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_is_known_and_others_are_not() {
        for name in NAMES {
            let e = by_name(name).unwrap();
            assert_eq!((e.width(), e.height()), (WIDTH, HEIGHT));
        }
        assert!(by_name("Sky").is_none());
        assert!(by_name("sky.png").is_none());
    }

    #[test]
    fn the_sun_is_where_the_documentation_says() {
        let s = sky();
        let max = s.texels().iter().map(|t| t[0]).fold(0.0, f64::max);
        assert_eq!(max, 40.0);
        // Up is blue sky, down the ground.
        assert!(s.radiance([0.0, 1.0, 0.0])[2] > 0.9);
        assert_eq!(s.radiance([0.0, -1.0, 0.0]), [0.05, 0.045, 0.04]);
        let d = dome();
        assert!(d.radiance([0.0, 1.0, 0.0])[1] > 1.1);
        assert_eq!(d.radiance([0.0, -1.0, 0.0]), [0.08; 3]);
    }
}
