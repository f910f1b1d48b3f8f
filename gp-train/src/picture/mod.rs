//! Pictures: [`render`] draws spheres of any BRDF under point and environment light
//! ([`environments`] has the built-in ones, [`camera`] an orbiting camera),
//! [`latent_map`] lays a model's latent space out as a grid of spheres, [`plot`] draws charts,
//! [`attached_images`] renders training materials to attach and compares an interpolated image
//! with a direct render, and [`canvas`] composes images and labels and writes PNG files.

pub mod attached_images;
pub mod camera;
pub mod canvas;
pub mod environments;
pub mod latent_map;
pub mod plot;
pub mod render;
