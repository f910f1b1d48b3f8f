//! BRDFs as functions, and tables made from them: [`tabulate`] evaluates a BRDF at every bin of
//! a table shape (and parses resolutions), [`albedo`] integrates its directional albedo, and
//! [`nbrdf`] evaluates the NBRDF networks (Sztrajman et al. 2021) and imports them as tables.

pub mod albedo;
pub mod nbrdf;
pub mod tabulate;
