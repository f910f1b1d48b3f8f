//! Hostile headers that pass the checksum. A mutation of a model's bytes almost never survives
//! the header checksum, so it never reaches the structural checks behind it (counts, offsets,
//! lengths, element types, dimensions). Here every mutation is re-signed: one header field at a
//! time is set to a hostile value (zero, one off, another array's offset, misaligned, past the
//! end, values that overflow when multiplied by N or by the bin count), or random header bytes
//! are overwritten; the header is re-encoded, its length and checksum rewritten, and the model
//! opened. A rejected model must name what is wrong and never panic; a model that opens must be
//! usable: materials at several latent points, eval, bake and sample, in-process and through the
//! C API, give finite, non-negative values.

mod common;

use gp_core::host::ModelExt;
use std::collections::BTreeMap;

use gp_core::host::format::{
    align_up, header_checksum, ArrayRef, DType, Header, Layout, Precision, MAX_HEADER_BYTES,
    PREAMBLE_BYTES,
};
use gp_core::{Brdf, Interpolation, Material, MaterialOptions, Model};
use gp_core::{Sampler, SamplerOptions};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::progress::Progress;
use gpbrdf::error::*;
use gpbrdf::material::*;
use gpbrdf::model::*;

use common::*;

/// `good` with its header replaced by `header` (re-encoded), the header length and the header
/// checksum rewritten: what a hostile writer who knows the format produces.
fn resigned(good: &[u8], header: &Header) -> Vec<u8> {
    let mut buf = [0u8; MAX_HEADER_BYTES];
    let encoded = postcard::to_slice(header, &mut buf).expect("a header fits");
    resigned_bytes(good, encoded)
}

/// `good` with header bytes `encoded`, re-signed (the gap up to the old payload zeroed).
fn resigned_bytes(good: &[u8], encoded: &[u8]) -> Vec<u8> {
    let old_len = u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
    let old_payload = align_up((PREAMBLE_BYTES + old_len) as u64) as usize;
    let mut bytes = good.to_vec();
    bytes[PREAMBLE_BYTES..old_payload].fill(0);
    let end = PREAMBLE_BYTES + encoded.len();
    if bytes.len() < end {
        bytes.resize(end, 0);
    }
    bytes[PREAMBLE_BYTES..end].copy_from_slice(encoded);
    bytes[12..16].copy_from_slice(&(encoded.len() as u32).to_le_bytes());
    let preamble: [u8; PREAMBLE_BYTES] = bytes[..PREAMBLE_BYTES].try_into().unwrap();
    let sum = header_checksum(&preamble, &bytes[PREAMBLE_BYTES..end]);
    bytes[16..24].copy_from_slice(&sum.to_le_bytes());
    bytes
}

/// Hostile values for a count, length or offset, given the good value and the file's length.
fn hostile_numbers(good: u64, file_len: u64, n: u64, bins: u64) -> Vec<u64> {
    let mut v = vec![
        0,
        1,
        good.wrapping_sub(1),
        good + 1,
        good + 64,
        good.wrapping_sub(64),
        file_len,
        file_len + 64,
        u32::MAX as u64,
        u32::MAX as u64 + 1,
        1 << 40,
        u64::MAX,
        u64::MAX / 2 + 1,
        // Overflow once multiplied by the element size, by 3, by N or by the bin count.
        u64::MAX / 8 + 1,
        u64::MAX / 3 + 1,
        u64::MAX / n.max(1) + 1,
        u64::MAX / bins.max(1) + 1,
        u64::MAX / (3 * bins).max(1) + 1,
    ];
    v.sort_unstable();
    v.dedup();
    v.retain(|&x| x != good);
    v
}

type Mutation = (String, Header);
/// A header field by name, and where it is in a header.
type Field<T> = (&'static str, fn(&mut Header) -> &mut T);

/// One header field at a time, each to every hostile value.
fn field_mutations(h: &Header, file_len: u64) -> Vec<Mutation> {
    let n = h.materials as u64;
    let bins = h.table.theta_h as u64 * h.table.theta_d as u64 * h.table.phi_d as u64;
    let mut out: Vec<Mutation> = Vec::new();
    let arrays: [Field<ArrayRef>; 22] = [
        ("names", |h| &mut h.names),
        ("name_offsets", |h| &mut h.name_offsets),
        ("latent", |h| &mut h.latent),
        ("factor", |h| &mut h.factor),
        ("valid", |h| &mut h.valid),
        ("mean", |h| &mut h.mean),
        ("rows", |h| &mut h.rows),
        ("deviation_norms", |h| &mut h.deviation_norms),
        ("deviation_max", |h| &mut h.deviation_max),
        ("row_scales", |h| &mut h.row_scales),
        ("space_scales", |h| &mut h.space_scales),
        ("attachment_names", |h| &mut h.attachment_names),
        ("attachment_lens", |h| &mut h.attachment_lens),
        ("attachment_values", |h| &mut h.attachment_values),
        ("attachment_deviation_max", |h| {
            &mut h.attachment_deviation_max
        }),
        ("basis", |h| &mut h.basis),
        ("basis_scales", |h| &mut h.basis_scales),
        ("basis_projection", |h| &mut h.basis_projection),
        ("singular_values", |h| &mut h.singular_values),
        ("component_max", |h| &mut h.component_max),
        // The mean and the rows swapped with others' places: overlapping arrays.
        ("rows", |h| &mut h.rows),
        ("mean", |h| &mut h.mean),
    ];
    let offsets: Vec<u64> = {
        let mut probe = *h;
        arrays.iter().map(|(_, f)| f(&mut probe).offset).collect()
    };
    for (name, field) in arrays {
        let mut probe = *h;
        let good = *field(&mut probe);
        for v in hostile_numbers(good.offset, file_len, n, bins)
            .into_iter()
            .chain(offsets.iter().copied())
        {
            let mut m = *h;
            field(&mut m).offset = v;
            out.push((format!("{name}.offset"), m));
        }
        for v in hostile_numbers(good.len, file_len, n, bins) {
            let mut m = *h;
            field(&mut m).len = v;
            out.push((format!("{name}.len"), m));
        }
        for dtype in [DType::U8, DType::U32, DType::F16, DType::F32, DType::F64] {
            if dtype != good.dtype {
                let mut m = *h;
                field(&mut m).dtype = dtype;
                out.push((format!("{name}.dtype"), m));
            }
        }
    }
    let u32_fields: [Field<u32>; 8] = [
        ("attachments", |h| &mut h.attachments),
        ("basis_len", |h| &mut h.basis_len),
        ("latent_dim", |h| &mut h.latent_dim),
        ("materials", |h| &mut h.materials),
        ("table.theta_h", |h| &mut h.table.theta_h),
        ("table.theta_d", |h| &mut h.table.theta_d),
        ("table.phi_d", |h| &mut h.table.phi_d),
        ("table.channels", |h| &mut h.table.channels),
    ];
    for (name, field) in u32_fields {
        let mut probe = *h;
        let good = *field(&mut probe) as u64;
        for v in hostile_numbers(good, file_len, n, bins)
            .into_iter()
            .filter(|v| *v <= u32::MAX as u64)
        {
            let mut m = *h;
            *field(&mut m) = v as u32;
            out.push((name.to_string(), m));
        }
    }
    for v in hostile_numbers(h.valid_bins, file_len, n, bins) {
        let mut m = *h;
        m.valid_bins = v;
        out.push(("valid_bins".into(), m));
    }
    let floats = [f64::NAN, f64::INFINITY, -1.0, 0.0, 1e300, 2.0];
    for v in floats {
        let mut m = *h;
        m.nugget = v;
        out.push(("nugget".into(), m));
        let mut m = *h;
        m.fit.jitter = v;
        out.push(("fit.jitter".into(), m));
        let mut m = *h;
        m.scales[1] = v;
        out.push(("scales".into(), m));
        let mut m = *h;
        if let gp_core::DataSpace::Softplus { fraction, .. } = &mut m.space {
            *fraction = v;
        }
        out.push(("space".into(), m));
    }
    for (precision, layout) in [
        (Precision::F16, Layout::BinMajor),
        (Precision::F32, Layout::RowMajor),
        (Precision::F16, Layout::RowMajor),
    ] {
        let mut m = *h;
        m.precision = precision;
        m.layout = layout;
        out.push(("precision/layout".into(), m));
    }
    for space in [
        gp_core::DataSpace::Linear,
        gp_core::DataSpace::Power { exponent: 0.5 },
    ] {
        let mut m = *h;
        m.space = space;
        out.push(("space (no scales)".into(), m));
    }
    out
}

/// Uses an opened model the way a renderer would; every value must be finite and ≥ 0.
fn exercise(model: &Model<'_>, bytes: &[u8], what: &str, c_api: bool) {
    let d = model.latent_dim();
    let mut points: Vec<Vec<f64>> = vec![vec![0.0; d]];
    for i in [0, model.material_count() - 1] {
        let x: Vec<f64> = (0..d).map(|k| model.latent(i, k)).collect();
        points.push(x.iter().map(|v| v + 0.3).collect());
        points.push(x);
    }
    let pairs = [
        ([0.0f32, 0.0, 1.0], [0.3f32, 0.1, 0.9]),
        ([0.5, -0.2, 0.6], [-0.4, 0.3, 0.7]),
        ([0.99, 0.0, 0.05], [-0.99, 0.0, 0.05]),
    ];
    let finite = |v: [f32; 3], how: &str| {
        assert!(
            v.iter().all(|x| x.is_finite() && *x >= 0.0),
            "{what}: {how} gave {v:?}"
        );
    };
    for latent in &points {
        for interpolation in [Interpolation::Nearest, Interpolation::Trilinear] {
            let options = MaterialOptions {
                interpolation,
                ..MaterialOptions::default()
            };
            let Ok(m) = Material::<16>::new(model, latent, options) else {
                continue;
            };
            for (wi, wo) in pairs {
                finite(m.eval(wo, wi), "eval");
            }
            // Bakes and samplers of a small model only: the test stays fast.
            if m.baked_len() <= 3 * 4096 {
                let mut table = vec![0.0f32; m.baked_len()];
                let baked = m.bake(&mut table).unwrap();
                finite(baked.eval(pairs[0].1, pairs[0].0), "baked eval");
                assert!(table.iter().all(|x| x.is_finite()), "{what}: bake");
            }
        }
        if let Ok(m) = Material::<16>::new(model, latent, MaterialOptions::default()) {
            for a in 0..model.attachment_count() {
                assert!(
                    model.attachment_name(a).is_some(),
                    "{what}: attachment name"
                );
                let mut out = vec![0.0f32; model.attachment_len(a).min(1 << 16)];
                if m.attachment(a, &mut out).is_ok() {
                    assert!(out.iter().all(|x| x.is_finite()), "{what}: attachment {a}");
                }
            }
        }
        let m = Material::<16>::new(model, latent, MaterialOptions::default());
        if let Ok(m) = m {
            let options = SamplerOptions {
                slices: 4,
                theta_cells: 8,
                phi_cells: 4,
                ..SamplerOptions::DEFAULT
            };
            let mut storage = vec![0.0f32; options.storage_len()];
            if let Ok(sampler) = Sampler::build(&m, options, &mut storage) {
                for u in [[0.1f32, 0.2], [0.9, 0.7]] {
                    let s = sampler.sample(&m, pairs[1].1, u);
                    assert!(s.pdf.is_finite() && s.pdf >= 0.0, "{what}: pdf {}", s.pdf);
                    finite(s.weight, "sample weight");
                }
            }
        }
    }
    if c_api {
        through_the_c_api(bytes, &points, what);
    }
}

/// The same through the C API: from_bytes, materials (none, full and lazy bakes), eval, sample.
fn through_the_c_api(bytes: &[u8], points: &[Vec<f64>], what: &str) {
    let mut model: *mut GpbModel = std::ptr::null_mut();
    // SAFETY: `bytes` outlives the model (freed below), `model` is a valid out-pointer.
    let status = unsafe { gpb_model_from_bytes(bytes.as_ptr(), bytes.len(), &mut model) };
    assert_eq!(
        status, GPB_OK,
        "{what}: the C API refuses what gp-core opens"
    );
    for (p, latent) in points.iter().enumerate() {
        for bake in [GPB_BAKE_NONE, GPB_BAKE_FULL, GPB_BAKE_LAZY] {
            // Sampling builds the default table (262,144 lookups) on first use: once a model.
            let sampled = p == 1 && bake == GPB_BAKE_LAZY;
            let mut options = gpb_material_options_default();
            options.bake = bake;
            let Ok(m) = material_with(model, latent, &options) else {
                continue;
            };
            let (wi, wo, u) = ([0.2f32, 0.1, 0.97], [-0.3f32, 0.2, 0.93], [0.4f32, 0.6]);
            let (mut rgb, mut dir, mut pdf, mut weight) = ([0.0f32; 3], [0.0f32; 3], 0.0, [0.0; 3]);
            // SAFETY: live material; every array has the length the API documents.
            let sample = unsafe {
                gpb_material_eval(m, wo.as_ptr(), wi.as_ptr(), rgb.as_mut_ptr());
                if sampled {
                    gpb_material_sample(
                        m,
                        wo.as_ptr(),
                        u.as_ptr(),
                        dir.as_mut_ptr(),
                        &mut pdf,
                        weight.as_mut_ptr(),
                    )
                } else {
                    GPB_OK
                }
            };
            assert_eq!(sample, GPB_OK, "{what}: bake {bake}");
            assert!(
                rgb.iter()
                    .chain(&weight)
                    .all(|x| x.is_finite() && *x >= 0.0)
                    && pdf.is_finite()
                    && pdf >= 0.0,
                "{what}: bake {bake}: {rgb:?} {weight:?} {pdf}"
            );
            // SAFETY: made above, freed once.
            unsafe { gpb_material_free(m) };
        }
    }
    // SAFETY: made above, freed once, after its materials.
    unsafe { gpb_model_free(model) };
}

/// The error's kind, for the tally: its Debug name up to the first brace or parenthesis.
fn kind(e: &gp_core::Error) -> String {
    let s = format!("{e:?}");
    s.split([' ', '{', '(']).next().unwrap_or("").to_string()
}

#[test]
fn resigned_hostile_headers_are_rejected_by_name_or_stay_usable() {
    let dir = scratch("hostile-header");
    // Three models: the paper's (linear), the default (softplus, with per-value scales) and a
    // basis model.
    let (paper, _) = small_model(&dir, 4, 2);
    let default = dir.join("default.gpb");
    let opts = FitOptions {
        dim: 2,
        max_evals: 200,
        ..FitOptions::default()
    };
    fit_to_file(&[dir.join("db")], &default, &opts, &Progress::hidden()).unwrap();
    // And a basis model without its rows: the basis arrays present, the rows empty.
    let basis = dir.join("basis.gpb");
    let b = FitOptions {
        basis: Some(2),
        ..opts
    };
    fit_to_file(&[dir.join("db")], &basis, &b, &Progress::hidden()).unwrap();
    // The basis arrays are empty in the first two models (their offsets unused): they are
    // mutated in the basis model, with the fields a basis model reads differently.
    let basis_array = |field: &str| {
        [
            "basis.",
            "basis_scales",
            "basis_projection",
            "singular_values",
            "component_max",
        ]
        .iter()
        .any(|f| field.starts_with(f))
    };
    for path in [paper, default] {
        check_model(&std::fs::read(&path).unwrap(), |f| !basis_array(f), 2000);
    }
    let basis_fields = |field: &str| {
        basis_array(field)
            || ["basis_len", "rows", "materials", "fit.jitter"]
                .iter()
                .any(|f| field.starts_with(f))
    };
    check_model(&std::fs::read(&basis).unwrap(), basis_fields, 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every mutation of a field `fields` accepts, then `random_count` random header mutations.
fn check_model(good: &[u8], fields: impl Fn(&str) -> bool, random_count: usize) {
    let good = good.to_vec();
    let header = *Model::from_bytes(&good).unwrap().header();
    let mutations: Vec<Mutation> = field_mutations(&header, good.len() as u64)
        .into_iter()
        .filter(|(field, _)| fields(field))
        .collect();
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    let (mut rejected, mut opened) = (0usize, 0usize);
    for (field, h) in &mutations {
        let bytes = resigned(&good, h);
        match Model::from_bytes(&bytes) {
            Err(e) => {
                rejected += 1;
                *reasons.entry(kind(&e)).or_default() += 1;
                let message = e.to_string();
                assert!(!message.is_empty(), "{field}");
                // A field the checks name must be named: the array, or the header field.
                let array = field.split('.').next().unwrap();
                let of_an_array = [".offset", ".len", ".dtype"]
                    .iter()
                    .any(|s| field.ends_with(s));
                if let (gp_core::Error::BadArray { array: named }, true) = (e, of_an_array) {
                    assert_eq!(named, array, "{field}: {message}");
                }
            }
            Ok(model) => {
                opened += 1;
                exercise(&model, &bytes, field, true);
            }
        }
    }
    // Random bytes inside the re-signed header: most no longer decode, the rest are checked.
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let header_len = u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
    let original = good[PREAMBLE_BYTES..PREAMBLE_BYTES + header_len].to_vec();
    let mut random = 0usize;
    for _ in 0..random_count {
        let mut encoded = original.clone();
        for _ in 0..1 + state % 3 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let at = (state >> 8) as usize % encoded.len();
            encoded[at] = (state >> 40) as u8;
        }
        let bytes = resigned_bytes(&good, &encoded);
        random += 1;
        match Model::from_bytes(&bytes) {
            Err(e) => {
                rejected += 1;
                *reasons.entry(kind(&e)).or_default() += 1;
            }
            Ok(model) => {
                opened += 1;
                // Most of these changed an unchecked report value (a likelihood, a count of
                // evaluations): in-process use suffices, and keeps the test fast.
                exercise(&model, &bytes, "random header bytes", false);
            }
        }
    }
    eprintln!(
        "{} field mutations and {random} random header mutations, re-signed: {rejected} \
         rejected, {opened} opened and used; rejections by kind: {reasons:?}",
        mutations.len()
    );
    // Every rejection comes from behind the checksum.
    assert_eq!(reasons.get("HeaderChecksum"), None, "{reasons:?}");
    for reached in ["InvalidHeader", "BadArray", "Truncated", "InvalidValue"] {
        assert!(
            reasons.get(reached).copied().unwrap_or(0) > 0,
            "no mutation was rejected as {reached}: {reasons:?}"
        );
    }
    assert!(opened > 0, "some mutations (layout, precision) still open");
}
