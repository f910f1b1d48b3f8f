//! Measurements of a model: [`bench`](mod@bench) (lookup time against error for every setting) and
//! [`evaluate`] (exactness, leave-one-out against PCA, plausibility), [`render_cost`] (sampling,
//! pdf, full and lazy bakes against the memory bandwidth), with the latent points
//! between materials and the direction pairs they share ([`probes`]) and their statistics
//! ([`statistics`]).

pub mod bench;
pub mod evaluate;
pub mod gallery;
pub mod perceptual;
pub mod plausibility;
pub mod probes;
pub mod render_cost;
pub mod statistics;
