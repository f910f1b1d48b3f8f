//! Renderers share these across shading threads: they must be `Send + Sync` (checked at compile
//! time; this test fails to build otherwise).

use gp_core::{BakedMaterial, Material, MerlTable, Model};

fn shareable<T: Send + Sync>() {}

#[test]
fn lookup_types_are_send_and_sync() {
    shareable::<Model<'static>>();
    shareable::<Material<'static, 32>>();
    shareable::<BakedMaterial<'static>>();
    shareable::<MerlTable<'static, f32>>();
    shareable::<MerlTable<'static, f64>>();
}
