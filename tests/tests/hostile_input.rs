//! Hostile input: thousands of mutations (bit flips, random bytes, overwritten words,
//! truncations) of a valid model and a valid MERL file. Parsing must return errors, never panic;
//! a mutated model that still validates (a corrupted payload value) must still give finite
//! lookups. The full run (`--ignored`) does 20× more mutations.

use gp_core::{Material, MaterialOptions, Model};
use gp_train::fit::FitOptions;
use gp_train::merl::MerlFile;
use gpbrdf_tests::fitted;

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
        ..FitOptions::default()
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
        match Model::from_bytes(&bytes) {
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
                        let v = mat.eval(wi, wo);
                        assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0), "{v:?}");
                    }
                }
            }
        }
        let bytes = m.mutate(&good_merl, 12);
        if let Ok(table) = MerlFile::parse(&bytes, std::path::Path::new("mutated.binary")) {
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
