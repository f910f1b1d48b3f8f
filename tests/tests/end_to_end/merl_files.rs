//! MERL `.binary` files on disk: bit-exact round trips, the documented size and header, and a
//! clear error naming the file for every kind of corruption.

use std::path::Path;

use gp_core::TableShape;
use gp_train::brdf::nbrdf::NbrdfNetwork;
use gp_train::io::merl::MerlFile;
use gp_train::io::npy::encode_npy_f32;
use gpbrdf_tests::scratch_dir;

/// Values with every interesting bit pattern: negatives (missing), subnormals, huge, -0.0.
fn awkward_values(n: usize) -> Vec<f64> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    (0..n)
        .map(|i| match i % 7 {
            0 => -1.0,
            1 => f64::from_bits(1 + i as u64), // subnormal
            2 => -0.0,
            3 => 1e300,
            _ => {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                f64::from_bits(state >> 2) // finite, positive, any exponent below the top
            }
        })
        .collect()
}

#[test]
fn round_trip_is_bit_identical_with_documented_size() {
    let dir = scratch_dir("merl-round-trip");
    for shape in [gp_core::MERL_SHAPE, TableShape::new(5, 3, 7, 3).unwrap()] {
        let values = awkward_values(shape.values());
        let m = MerlFile::new(shape, values).unwrap();
        let path = dir.join("t.binary");
        m.write(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes.len(), 12 + 3 * shape.bins() * 8);
        let header: Vec<i32> = bytes[..12]
            .chunks(4)
            .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(
            header,
            vec![
                shape.theta_h as i32,
                shape.theta_d as i32,
                shape.phi_d as i32
            ]
        );
        // Independent decode of a value: green channel, bin 1 → value index bins + 1.
        let at = 12 + 8 * (shape.bins() + 1);
        let v = f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
        assert_eq!(v.to_bits(), m.values[shape.bins() + 1].to_bits());
        let back = MerlFile::read(&path).unwrap();
        assert_eq!(back.shape, shape);
        assert!(back
            .values
            .iter()
            .zip(&m.values)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(back.is_standard(), shape == gp_core::MERL_SHAPE);
        // Writing what was read gives the same bytes.
        back.write(&path).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn expect_error(path: &Path, needle: &str) {
    let err = MerlFile::read(path).expect_err("corrupt file must be an error");
    let msg = err.to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "message does not name the file: {msg}"
    );
    assert!(msg.contains(needle), "{msg:?} does not mention {needle:?}");
}

#[test]
fn corrupt_merl_files_are_errors_naming_the_file() {
    let dir = scratch_dir("merl-corrupt");
    let shape = TableShape::new(4, 4, 8, 3).unwrap();
    let good = MerlFile::new(shape, vec![2.5; shape.values()])
        .unwrap()
        .encode();
    let case = |name: &str, bytes: &[u8], needle: &str| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        expect_error(&p, needle);
    };
    case("truncated.binary", &good[..good.len() - 1], "needs 3084");
    case("padded.binary", &[&good[..], &[0u8]].concat(), "needs 3084");
    case("empty.binary", &[], "shorter than the 12-byte");
    case("header-only.binary", &good[..7], "shorter than the 12-byte");
    let mut wrong = good.clone();
    wrong[0..4].copy_from_slice(&5i32.to_le_bytes());
    case("wrong-header.binary", &wrong, "needs 3852");
    let mut zero = good.clone();
    zero[8..12].copy_from_slice(&0i32.to_le_bytes());
    case("zero-dim.binary", &zero, "phi_d = 0 is not positive");
    let mut huge = good.clone();
    for i in 0..3 {
        huge[4 * i..4 * i + 4].copy_from_slice(&i32::MAX.to_le_bytes());
    }
    case("huge-header.binary", &huge, "needs");
    for (name, bad) in [("nan.binary", f64::NAN), ("inf.binary", f64::NEG_INFINITY)] {
        let mut b = good.clone();
        // Blue channel, bin 5: value index 2·128 + 5, byte offset 12 + 8·261 = 2100.
        let at = 12 + 8 * (2 * shape.bins() + 5);
        b[at..at + 8].copy_from_slice(&bad.to_le_bytes());
        case(name, &b, "offset 2100");
        let msg = MerlFile::read(&dir.join(name)).unwrap_err().to_string();
        assert!(msg.contains("blue") && msg.contains("φd 5"), "{msg}");
    }
    let missing = dir.join("does-not-exist.binary");
    expect_error(&missing, "No such file");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_npy_weights_are_errors_naming_the_file() {
    let dir = scratch_dir("npy-corrupt");
    let write = |part: &str, shape: &[usize]| {
        let n: usize = shape.iter().product();
        let data: Vec<f32> = (0..n).map(|i| (i as f32) * 1e-3).collect();
        std::fs::write(
            dir.join(format!("m_{part}.npy")),
            encode_npy_f32(shape, &data),
        )
        .unwrap();
    };
    for (part, shape) in [
        ("fc1", &[6usize, 21][..]),
        ("b1", &[21]),
        ("fc2", &[21, 21]),
        ("b2", &[21]),
        ("fc3", &[21, 3]),
        ("b3", &[3]),
    ] {
        write(part, shape);
    }
    assert!(NbrdfNetwork::load(&dir, "m").is_ok());
    write("fc2", &[21, 20]);
    let msg = NbrdfNetwork::load(&dir, "m").unwrap_err().to_string();
    assert!(
        msg.contains("m_fc2.npy") && msg.contains("[21, 21]"),
        "{msg}"
    );
    write("fc2", &[21, 21]);
    write("fc1", &[5, 21]);
    let msg = NbrdfNetwork::load(&dir, "m").unwrap_err().to_string();
    assert!(
        msg.contains("m_fc1.npy") && msg.contains("expected [6, H]"),
        "{msg}"
    );
    write("fc1", &[6, 21]);
    let b3 = dir.join("m_b3.npy");
    let bytes = std::fs::read(&b3).unwrap();
    std::fs::write(&b3, &bytes[..bytes.len() - 2]).unwrap();
    let msg = NbrdfNetwork::load(&dir, "m").unwrap_err().to_string();
    assert!(
        msg.contains("m_b3.npy") && msg.contains("data bytes"),
        "{msg}"
    );
    std::fs::write(&b3, b"not numpy at all").unwrap();
    let msg = NbrdfNetwork::load(&dir, "m").unwrap_err().to_string();
    assert!(msg.contains("m_b3.npy") && msg.contains("magic"), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
}
