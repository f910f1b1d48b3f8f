//! The latent map: every training material as a small sphere at its latent position, over a grid
//! of spheres interpolated between them, labelled (the picture of "a 2-D map where each point is
//! a full tabulated BRDF").
//!
//! The map plane is spanned by [`MapPlane`]: the latent axes themselves when d ≤ 2, otherwise
//! the two principal axes of the training points (a PCA of the latent points), so the grid shows
//! the plane the materials spread over most. Grid spheres sit at `plane.latent_at(u, v)`;
//! training spheres at their own latent points, ringed and numbered, with a legend of names.

use gp_core::Model;
use nalgebra::{DMatrix, SymmetricEigen};

use crate::picture::canvas::{Canvas, CHAR_WIDTH, LINE_HEIGHT};
use crate::picture::render::{render_latent, tone_map, View};

/// A 2-D affine plane in latent space: `latent_at(u, v) = origin + u·axes[0] + v·axes[1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct MapPlane {
    /// The plane's origin (the mean of the points for a PCA plane, else 0).
    pub origin: Vec<f64>,
    /// Two orthonormal directions (the second is 0 when d = 1).
    pub axes: [Vec<f64>; 2],
    /// True when the axes are principal axes rather than latent coordinates.
    pub principal: bool,
}

impl MapPlane {
    /// The plane for `points` (each of length d ≥ 1).
    pub fn fit(points: &[Vec<f64>]) -> MapPlane {
        let d = points.first().map_or(1, Vec::len).max(1);
        let unit = |k: usize| {
            (0..d)
                .map(|j| f64::from(u8::from(j == k)))
                .collect::<Vec<_>>()
        };
        if d <= 2 {
            let second = if d == 2 { unit(1) } else { vec![0.0; d] };
            return MapPlane {
                origin: vec![0.0; d],
                axes: [unit(0), second],
                principal: false,
            };
        }
        let PrincipalAxes { center, mut axes } = principal_axes(points);
        axes.truncate(2);
        let second = axes.pop().unwrap_or_else(|| vec![0.0; d]);
        let first = axes.pop().unwrap_or_else(|| unit(0));
        MapPlane {
            origin: center,
            axes: [first, second],
            principal: true,
        }
    }

    /// The plane coordinates of a latent point (its orthogonal projection).
    pub fn coordinates(&self, latent: &[f64]) -> [f64; 2] {
        let along = |a: &[f64]| {
            latent
                .iter()
                .zip(&self.origin)
                .zip(a)
                .map(|((x, o), a)| (x - o) * a)
                .sum::<f64>()
        };
        [along(&self.axes[0]), along(&self.axes[1])]
    }

    /// The latent point at plane coordinates (u, v).
    pub fn latent_at(&self, u: f64, v: f64) -> Vec<f64> {
        (0..self.origin.len())
            .map(|k| self.origin[k] + u * self.axes[0][k] + v * self.axes[1][k])
            .collect()
    }
}

/// The principal axes of a set of latent points: their mean and the eigenvectors of their
/// covariance, largest variance first, each signed so that its largest component is positive
/// (eigenvectors have no sign; this makes the axes the same on every machine).
#[derive(Clone, Debug, PartialEq)]
pub struct PrincipalAxes {
    /// The mean point.
    pub center: Vec<f64>,
    /// d orthonormal directions, largest variance first.
    pub axes: Vec<Vec<f64>>,
}

/// The [`PrincipalAxes`] of `points` (each of length d ≥ 1).
pub fn principal_axes(points: &[Vec<f64>]) -> PrincipalAxes {
    let d = points.first().map_or(1, Vec::len).max(1);
    let n = points.len().max(1) as f64;
    let center: Vec<f64> = (0..d)
        .map(|k| points.iter().map(|p| p[k]).sum::<f64>() / n)
        .collect();
    let covariance = DMatrix::from_fn(d, d, |a, b| {
        points
            .iter()
            .map(|p| (p[a] - center[a]) * (p[b] - center[b]))
            .sum::<f64>()
            / n
    });
    let eigen = SymmetricEigen::new(covariance);
    let mut order: Vec<usize> = (0..d).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let axes = order
        .iter()
        .map(|&k| {
            let v: Vec<f64> = eigen.eigenvectors.column(k).iter().copied().collect();
            let big = v
                .iter()
                .copied()
                .fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
            v.iter().map(|x| if big < 0.0 { -x } else { *x }).collect()
        })
        .collect();
    PrincipalAxes { center, axes }
}

/// How the map is drawn.
#[derive(Clone, Copy, Debug)]
pub struct MapOptions {
    /// Grid spheres per axis.
    pub grid: usize,
    /// Pixel size of a grid cell (and of each sphere render).
    pub cell: usize,
}

impl Default for MapOptions {
    fn default() -> Self {
        MapOptions { grid: 7, cell: 56 }
    }
}

/// What the map shows, for reports and tests.
#[derive(Clone, Debug)]
pub struct LatentMap {
    /// The image.
    pub canvas: Canvas,
    /// The map plane.
    pub plane: MapPlane,
    /// Plane coordinates of each training material.
    pub coordinates: Vec<[f64; 2]>,
    /// Pixel centre of each training material's sphere.
    pub centres: Vec<[f64; 2]>,
    /// Pixel size of the training spheres.
    pub sphere: usize,
    /// The latent points of the grid spheres, row by row from the top.
    pub grid_latents: Vec<Vec<f64>>,
}

const BACKGROUND: [u8; 3] = [28, 28, 32];
const RING: [u8; 3] = [255, 200, 40];
const TEXT: [u8; 3] = [230, 230, 230];
const MARGIN: usize = 24;

/// Where the map sits on the canvas: its latent window and its grid of cells.
struct Frame {
    /// The window's u range and v range, in plane coordinates.
    ux: (f64, f64),
    vx: (f64, f64),
    /// Cells per row, rows, and a cell's size in pixels.
    grid: usize,
    rows: usize,
    cell: usize,
    /// The map's top edge, in pixels (its left edge is at `MARGIN`).
    top: usize,
}

impl Frame {
    /// The window around `coordinates`: their bounding box, padded by half a cell on each side so
    /// the outermost spheres are whole. A flat axis (d = 1, or all points on a line) gets width 1.
    fn around(coordinates: &[[f64; 2]], plane: &MapPlane, options: MapOptions) -> Frame {
        let extent = |k: usize| {
            let lo = coordinates
                .iter()
                .map(|c| c[k])
                .fold(f64::INFINITY, f64::min);
            let hi = coordinates
                .iter()
                .map(|c| c[k])
                .fold(f64::NEG_INFINITY, f64::max);
            if hi - lo > 1e-9 {
                (lo, hi)
            } else {
                (lo - 0.5, lo + 0.5)
            }
        };
        let (grid, cell) = (options.grid.max(1), options.cell.max(8));
        let rows = if plane.axes[1].iter().all(|a| *a == 0.0) {
            1
        } else {
            grid
        };
        let (ux, vx) = (extent(0), extent(1));
        let pad = |(lo, hi): (f64, f64), cells: usize| {
            let half = 0.5 * (hi - lo) / (cells.max(2) - 1) as f64;
            (lo - half, hi + half)
        };
        Frame {
            ux: pad(ux, grid),
            vx: pad(vx, rows),
            grid,
            rows,
            cell,
            top: MARGIN + LINE_HEIGHT * 2,
        }
    }

    fn map_w(&self) -> usize {
        self.grid * self.cell
    }

    fn map_h(&self) -> usize {
        self.rows * self.cell
    }

    /// The pixel of plane coordinates `c`.
    fn to_pixel(&self, c: [f64; 2]) -> [f64; 2] {
        let (ux, vx) = (self.ux, self.vx);
        [
            MARGIN as f64 + (c[0] - ux.0) / (ux.1 - ux.0) * self.map_w() as f64,
            self.top as f64 + (vx.1 - c[1]) / (vx.1 - vx.0) * self.map_h() as f64,
        ]
    }
}

fn view(size: usize) -> View {
    View {
        size,
        ..Default::default()
    }
}

/// Draws the latent map of `model`.
pub fn draw(model: &Model<'_>, options: MapOptions) -> Result<LatentMap, gp_core::Error> {
    let n = model.material_count();
    let points: Vec<Vec<f64>> = (0..n)
        .map(|i| model.latent_point(i).unwrap_or_default().to_vec())
        .collect();
    let plane = MapPlane::fit(&points);
    let coordinates: Vec<[f64; 2]> = points.iter().map(|p| plane.coordinates(p)).collect();
    let frame = Frame::around(&coordinates, &plane, options);
    let (map_w, map_h) = (frame.map_w(), frame.map_h());
    // Legend: "index name" lines in as many columns as the map height needs.
    let names: Vec<String> = (0..n)
        .map(|i| {
            let c = plane.coordinates(&points[i]);
            let name = model.material_name(i).unwrap_or("?");
            format!("{i:>3} {name} ({:+.2}, {:+.2})", c[0], c[1])
        })
        .collect();
    let per_column = (map_h / LINE_HEIGHT).max(1);
    let columns = n.div_ceil(per_column).max(1);
    let column_w = (names.iter().map(String::len).max().unwrap_or(4) + 2) * CHAR_WIDTH;
    let width = MARGIN + map_w + MARGIN + columns * column_w + MARGIN;
    let height = frame.top + map_h + MARGIN + LINE_HEIGHT;
    let mut canvas = Canvas::new(width, height, BACKGROUND);

    let mut scratch = vec![0.0; n];
    let grid_latents = draw_grid(&mut canvas, model, &plane, &frame, &mut scratch)?;
    // Training spheres on top, a little smaller than a cell, ringed and numbered.
    let sphere = (frame.cell * 3 / 4).max(8);
    let centres: Vec<[f64; 2]> = coordinates.iter().map(|c| frame.to_pixel(*c)).collect();
    for (i, (p, c)) in points.iter().zip(&centres).enumerate() {
        let rgb = tone_map(&render_latent(&view(sphere), model, p, &mut scratch)?);
        let corner = |x: f64| (x - sphere as f64 / 2.0).round() as i64;
        canvas.blit_disc(corner(c[0]), corner(c[1]), sphere, &rgb);
        canvas.ring(c[0], c[1], sphere as f64 / 2.0 + 1.0, RING);
        let label = i.to_string();
        canvas.text(
            (c[0] + sphere as f64 / 2.0 - 4.0) as i64,
            (c[1] + sphere as f64 / 2.0 - 4.0) as i64,
            &label,
            1,
            RING,
        );
    }
    draw_captions(&mut canvas, model, &plane, &frame);
    for (i, name) in names.iter().enumerate() {
        let (col, line) = (i / per_column, i % per_column);
        canvas.text(
            (MARGIN + map_w + MARGIN + col * column_w) as i64,
            (frame.top + line * LINE_HEIGHT) as i64,
            name,
            1,
            TEXT,
        );
    }
    Ok(LatentMap {
        canvas,
        plane,
        coordinates,
        centres,
        sphere,
        grid_latents,
    })
}

/// The grid of interpolated spheres, row by row from the top; returns their latent points.
fn draw_grid(
    canvas: &mut Canvas,
    model: &Model<'_>,
    plane: &MapPlane,
    frame: &Frame,
    scratch: &mut [f64],
) -> Result<Vec<Vec<f64>>, gp_core::Error> {
    let Frame {
        ux,
        vx,
        grid,
        rows,
        cell,
        top,
    } = *frame;
    let mut grid_latents = Vec::with_capacity(grid * rows);
    for r in 0..rows {
        for g in 0..grid {
            let u = ux.0 + (g as f64 + 0.5) / grid as f64 * (ux.1 - ux.0);
            let v = vx.1 - (r as f64 + 0.5) / rows as f64 * (vx.1 - vx.0);
            let latent = plane.latent_at(u, v);
            let rgb = tone_map(&render_latent(&view(cell), model, &latent, scratch)?);
            canvas.blit_disc(
                (MARGIN + g * cell) as i64,
                (top + r * cell) as i64,
                cell,
                &rgb,
            );
            grid_latents.push(latent);
        }
    }
    Ok(grid_latents)
}

/// The title above the map and the window's ranges below it.
fn draw_captions(canvas: &mut Canvas, model: &Model<'_>, plane: &MapPlane, frame: &Frame) {
    let (ux, vx) = (frame.ux, frame.vx);
    let axes = if plane.principal {
        "principal axes 1, 2 of the latent points"
    } else {
        "latent axes 1, 2"
    };
    canvas.text(
        MARGIN as i64,
        MARGIN as i64 / 2,
        &format!(
            "latent map: {} materials, d = {}, {axes}",
            model.material_count(),
            model.latent_dim()
        ),
        1,
        TEXT,
    );
    let scale = format!(
        "u {:+.2} to {:+.2}, v {:+.2} to {:+.2}",
        ux.0, ux.1, vx.0, vx.1
    );
    canvas.text(
        MARGIN as i64,
        (frame.top + frame.map_h() + MARGIN / 2) as i64,
        &scale,
        1,
        TEXT,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pca_plane_keeps_points_that_lie_in_a_plane() {
        // Points in a tilted plane of R^4: projection must be an isometry and invertible.
        let a = [0.5, 0.5, 0.5, 0.5];
        let b = [0.5, -0.5, 0.5, -0.5];
        let points: Vec<Vec<f64>> = [(0.0, 0.0), (2.0, 0.1), (-1.0, 0.7), (0.3, -0.4)]
            .iter()
            .map(|&(s, t)| (0..4).map(|k| 1.0 + s * a[k] + t * b[k]).collect())
            .collect();
        let plane = MapPlane::fit(&points);
        assert!(plane.principal);
        for p in &points {
            let c = plane.coordinates(p);
            let back = plane.latent_at(c[0], c[1]);
            for (x, y) in back.iter().zip(p) {
                assert!((x - y).abs() < 1e-12, "{back:?} vs {p:?}");
            }
        }
        let dist = |p: &[f64], q: &[f64]| {
            p.iter()
                .zip(q)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let (c0, c1) = (plane.coordinates(&points[0]), plane.coordinates(&points[1]));
        assert!((dist(&c0, &c1) - dist(&points[0], &points[1])).abs() < 1e-12);
    }

    #[test]
    fn low_dimensions_use_the_latent_axes() {
        let plane = MapPlane::fit(&[vec![1.0, 2.0], vec![3.0, -1.0]]);
        assert!(!plane.principal);
        assert_eq!(plane.coordinates(&[3.0, -1.0]), [3.0, -1.0]);
        let line = MapPlane::fit(&[vec![1.5], vec![-2.0]]);
        assert_eq!(line.coordinates(&[1.5]), [1.5, 0.0]);
        assert_eq!(line.latent_at(0.25, 9.0), vec![0.25]);
    }
}
