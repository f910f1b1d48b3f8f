//! Measurements of a model: [`bench`](mod@bench) (lookup time against error for every setting) and
//! [`evaluate`] (exactness, leave-one-out against PCA, plausibility), with the latent points
//! between materials and the direction pairs they share ([`sampling`]) and their statistics
//! ([`statistics`]).

pub mod bench;
pub mod evaluate;
pub mod plausibility;
pub mod sampling;
pub mod statistics;
