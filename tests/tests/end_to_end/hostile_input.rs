//! Hostile input: thousands of mutations (bit flips, random bytes, overwritten words,
//! truncations) of a valid model and a valid MERL file. Parsing must return errors, never panic;
//! a mutated model that still validates (a corrupted payload value) must still give finite
//! lookups. The full run (`--ignored`) does 20× more mutations.
//!
//! A counting allocator bounds what parsing allocates: `Model::from_bytes` allocates nothing,
//! and `MerlFile::parse` never more than the input's length plus a small allowance for its
//! error message, whatever the (mutated) header claims.

// The counting allocator is an `unsafe impl GlobalAlloc`; it only forwards to `System`.
#![allow(unsafe_code)]

use gp_core::host::ModelExt;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use gp_core::{Interpolation, Material, MaterialOptions, Model};
use gp_train::fit::FitOptions;
use gp_train::io::merl::MerlFile;
use gpbrdf_tests::{fitted, latent_of};

/// The system allocator, recording per thread the total bytes requested and the count (a
/// reallocation counts its whole new size, as if it were a fresh allocation).
struct Counting;

thread_local! {
    static TOTAL: Cell<usize> = const { Cell::new(0) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn record(size: usize) {
    // try_with: thread-local storage may already be gone while a thread shuts down.
    let _ = TOTAL.try_with(|t| t.set(t.get().saturating_add(size)));
    let _ = COUNT.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call forwards to `System` with the caller's layout and pointer unchanged; the
// bookkeeping touches only const-initialised thread-locals, which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Runs `f`, returning its result, the total bytes it allocated and the number of allocations.
fn measured<T>(f: impl FnOnce() -> T) -> (T, usize, usize) {
    TOTAL.with(|t| t.set(0));
    COUNT.with(|c| c.set(0));
    let out = f();
    (out, TOTAL.with(Cell::get), COUNT.with(Cell::get))
}

struct Mutator(u64);

impl Mutator {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    /// A mutated copy of `good`, concentrating on its first `hot` bytes (headers) half the time.
    fn mutate(&mut self, good: &[u8], hot: usize) -> Vec<u8> {
        let mut b = good.to_vec();
        let at = |m: &mut Mutator, len: usize| {
            if m.next() % 2 == 0 {
                m.below(hot.min(len))
            } else {
                m.below(len)
            }
        };
        match self.below(5) {
            0 => {
                let i = at(self, b.len());
                b[i] ^= 1 << self.below(8);
            }
            1 => {
                for _ in 0..1 + self.below(8) {
                    let i = at(self, b.len());
                    b[i] = self.next() as u8;
                }
            }
            2 => {
                // A huge or extreme word, as a hostile count or offset would be.
                let i = at(self, b.len().saturating_sub(8));
                let w = [
                    u64::MAX,
                    0,
                    1 << 40,
                    u32::MAX as u64,
                    f64::NAN.to_bits(),
                    f64::INFINITY.to_bits(),
                ][self.below(6)];
                let end = (i + 8).min(b.len());
                b[i..end].copy_from_slice(&w.to_le_bytes()[..end - i]);
            }
            3 => {
                let len = self.below(b.len());
                b.truncate(len);
            }
            _ => b.extend((0..1 + self.below(64)).map(|_| self.next() as u8)),
        }
        b
    }
}

fn run(mutations: usize) {
    let opts = FitOptions {
        max_evals: 100,
        ..FitOptions::paper()
    };
    let (dir, paths, good_model) = fitted("hostile", 5, "8x8x16", opts);
    let good_merl = std::fs::read(&paths[0]).unwrap();
    let hot = Model::from_bytes(&good_model)
        .unwrap()
        .header()
        .names
        .offset as usize;
    let mut m = Mutator(0x9E37_79B9_7F4A_7C15);
    let (mut rejected, mut accepted) = (0usize, 0usize);
    for _ in 0..mutations {
        let bytes = m.mutate(&good_model, hot);
        let (parsed, _, allocations) = measured(|| Model::from_bytes(&bytes));
        assert_eq!(allocations, 0, "Model::from_bytes allocated");
        match parsed {
            Err(e) => {
                assert!(!e.to_string().is_empty());
                rejected += 1;
            }
            Ok(model) => {
                accepted += 1;
                let latent: Vec<f64> = (0..model.latent_dim())
                    .map(|k| model.latent(0, k) + 0.3)
                    .collect();
                if let Ok(mat) = Material::<8>::new(&model, &latent, MaterialOptions::default()) {
                    for (wi, wo) in [
                        ([0.0, 0.0, 1.0], [0.3, 0.1, 0.9]),
                        ([0.5, -0.2, 0.6], [-0.4, 0.3, 0.7]),
                    ] {
                        let v = mat.eval(wo, wi);
                        assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0), "{v:?}");
                    }
                }
            }
        }
        let bytes = m.mutate(&good_merl, 12);
        let (parsed, total, _) =
            measured(|| MerlFile::parse(&bytes, std::path::Path::new("mutated.binary")));
        assert!(
            total <= bytes.len() + 4096,
            "MerlFile::parse allocated {total} bytes in all for a {}-byte input",
            bytes.len()
        );
        if let Ok(table) = parsed {
            assert_eq!(table.values.len(), table.shape.values());
        }
    }
    eprintln!(
        "{mutations} model mutations: {rejected} rejected, {accepted} still valid (payload bytes)"
    );
    assert!(
        rejected > mutations / 4,
        "most header mutations must be caught"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn mutated_files_give_errors_never_panics() {
    run(20_000);
}

#[test]
#[ignore = "full hostile-input run: 400,000 mutations"]
fn mutated_files_full() {
    run(400_000);
}

/// A payload corrupted after writing (the header checksum does not cover it, so the model still
/// opens) with NaN, ∞ and huge values: lookups and bakes stay finite and non-negative, and
/// `verify_payload` reports the corruption. Found by the `model_from_bytes` fuzz target.
#[test]
fn a_corrupted_payload_never_yields_non_finite_values() {
    // The paper's construction, with corrupted rows; the default softplus space, with corrupted
    // rows and, separately, corrupted scales.
    for (tag, opts, array) in [
        ("hostile-payload", FitOptions::paper(), "rows"),
        ("hostile-payload-soft", FitOptions::default(), "rows"),
        (
            "hostile-payload-scales",
            FitOptions::default(),
            "space_scales",
        ),
    ] {
        let opts = FitOptions {
            max_evals: 100,
            ..opts
        };
        corrupt_and_look_up(tag, opts, array);
    }
}

fn corrupt_and_look_up(tag: &str, opts: FitOptions, array: &str) {
    let (dir, _, good) = fitted(tag, 4, "8x8x16", opts);
    let header = *Model::from_bytes(&good).unwrap().header();
    let target = if array == "rows" {
        header.rows
    } else {
        header.space_scales
    };
    assert!(target.len > 0, "{tag}: no {array}");
    let start = target.offset as usize;
    let n = header.materials as usize;
    let bads = [
        f32::NAN,
        f32::INFINITY,
        -f32::INFINITY,
        f32::MAX,
        -f32::MAX,
        0.0,
        -1.0,
    ];
    for bad in bads {
        let mut bytes = good.clone();
        // Rows: every value of material 0 (bin-major: value (b·N + 0)·3 + c), whose weight is
        // large next to its latent point. Scales: every one.
        for (k, v) in bytes[start..start + 4 * target.len as usize]
            .chunks_exact_mut(4)
            .enumerate()
        {
            if array != "rows" || (k / 3) % n == 0 {
                v.copy_from_slice(&bad.to_le_bytes());
            }
        }
        let model = Model::from_bytes(&bytes).expect("structure is intact");
        assert!(
            model.verify_payload().is_err(),
            "{bad}: corruption must be detected"
        );
        let latent: Vec<f64> = latent_of(&model, 0).iter().map(|x| x + 0.3).collect();
        for interpolation in [Interpolation::Nearest, Interpolation::Trilinear] {
            let options = MaterialOptions {
                interpolation,
                ..MaterialOptions::default()
            };
            let m = Material::<8>::new(&model, &latent, options).unwrap();
            for hd in gpbrdf_tests::spread_half_diffs(500, 1.5) {
                let (wi, wo) = hd.to_directions();
                let v = m.eval(wo.map(|x| x as f32), wi.map(|x| x as f32));
                assert!(
                    v.iter().all(|x| x.is_finite() && *x >= 0.0),
                    "{tag} {bad}: {v:?}"
                );
            }
            let mut table = vec![0.0f32; m.baked_len()];
            m.bake(&mut table).unwrap();
            assert!(table.iter().all(|x| x.is_finite()), "{tag} {bad}: bake");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
