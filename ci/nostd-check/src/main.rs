//! A `#![no_std]`, `#![no_main]` program that calls gp-core's lookups (see Cargo.toml).
#![no_std]
#![no_main]

use core::hint::black_box;
use core::panic::PanicInfo;

use core::sync::atomic::{AtomicU32, AtomicU8};

use gp_core::LazyBake;
use gp_core::{
    FnBrdf, HalfDiff, Interpolation, Material, MaterialOptions, MerlTable, Model, Sampler, SamplerOptions, TableShape,
    MERL_SCALES,
};

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// The prebuilt `core` is compiled with unwinding and references this symbol even though this
/// binary aborts on panic; it is never called.
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}

/// The entry point (no C runtime: linked with -nostartfiles). Never meant to run to completion;
/// the point is that it links.
#[no_mangle]
pub extern "C" fn _start() -> ! {
    let data = black_box([750.0f64; 2 * 2 * 4 * 3]);
    if let Ok(shape) = TableShape::new(2, 2, 4, 3) {
        if let Ok(table) = MerlTable::new(shape, MERL_SCALES, &data) {
            let wi = black_box([0.1, 0.2, 0.9]);
            let wo = black_box([-0.3, 0.1, 0.8]);
            black_box(table.eval(wo, wi, Interpolation::Nearest));
            black_box(table.eval(wo, wi, Interpolation::Trilinear));
            black_box(HalfDiff::from_directions(wi, wo).map(|hd| hd.to_directions()).ok());
        }
    }
    // Model parsing, kriging weights and material lookups: the renderer's whole path.
    static BYTES: [u8; 64] = [0; 64];
    if let Ok(model) = Model::from_bytes(black_box(&BYTES[..])) {
        if let Ok(m) = Material::<16>::new(&model, black_box(&[0.0, 0.0]), MaterialOptions::default()) {
            black_box(m.eval([0.1, 0.0, 0.9], [0.0, 0.0, 1.0]));
            // Lazy baking over caller atomics (a tiny model's worth).
            static VALUES: [AtomicU32; 12] = [const { AtomicU32::new(0) }; 12];
            static BLOCKS: [AtomicU8; 1] = [const { AtomicU8::new(0) }; 1];
            if let Ok(lazy) = LazyBake::new(&m, &VALUES, &BLOCKS) {
                black_box(lazy.eval([0.1, 0.0, 0.9], [0.0, 0.0, 1.0]));
            }
        }
    }
    // Importance sampling over caller storage.
    static mut STORAGE: [f32; 4 * (4 * 5 + 1)] = [0.0; 4 * (4 * 5 + 1)];
    let options = SamplerOptions { slices: 4, theta_cells: 4, phi_cells: 4, cosine_fraction: 0.1 };
    let lambert = FnBrdf::new(|_wo, _wi| [0.1; 3]);
    // SAFETY: the only reference to STORAGE, on the one thread this program has.
    let storage = unsafe { &mut *core::ptr::addr_of_mut!(STORAGE) };
    if let Ok(sampler) = Sampler::build(&lambert, options, storage) {
        let s = sampler.sample(&lambert, black_box([0.1, 0.0, 0.9]), black_box([0.3, 0.7]));
        black_box(sampler.pdf([0.1, 0.0, 0.9], s.wi));
    }
    loop {}
}
