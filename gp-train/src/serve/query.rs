//! Query strings of the API, parsed strictly: every parameter named, every value checked, and
//! each error a sentence that names the parameter (the 400 body).

use std::collections::BTreeMap;

/// The largest latent coordinate accepted: far beyond any training point (the kernel is 0 there
/// already) and small enough that squared distances stay finite.
pub const MAX_COORDINATE: f64 = 1e6;

/// A query string's parameters, each given once.
#[derive(Debug, Default)]
pub struct Query {
    params: BTreeMap<String, String>,
}

impl Query {
    /// Parses `raw` (without the `?`), accepting only the parameters in `allowed`.
    pub fn parse(raw: Option<&str>, allowed: &[&str]) -> Result<Self, String> {
        let mut params = BTreeMap::new();
        for pair in raw.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
            let (key, value) = pair.split_once('=').unwrap_or((pair, ""));
            let key = decode(key).map_err(|e| format!("query: {e}"))?;
            let value = decode(value).map_err(|e| format!("{key}: {e}"))?;
            if !allowed.contains(&key.as_str()) {
                return Err(if allowed.is_empty() {
                    format!("{key}: this call takes no parameters")
                } else {
                    format!(
                        "{key}: unknown parameter (this call takes {})",
                        allowed.join(", ")
                    )
                });
            }
            if params.insert(key.clone(), value).is_some() {
                return Err(format!("{key}: given more than once"));
            }
        }
        Ok(Query { params })
    }

    /// The raw text of `key`, if given.
    pub fn text(&self, key: &str) -> Option<&str> {
        self.params.get(key).map(String::as_str)
    }

    /// `key` as a latent point of `dim` coordinates, each finite and within
    /// ±[`MAX_COORDINATE`].
    pub fn latent(&self, key: &str, dim: usize) -> Result<Vec<f64>, String> {
        let text = self.text(key).ok_or_else(|| format!("{key}: missing"))?;
        let latent = numbers(key, text)?;
        if latent.len() != dim {
            return Err(format!(
                "{key}: {} coordinate{} given, the model's latent space has {dim}",
                latent.len(),
                if latent.len() == 1 { "" } else { "s" }
            ));
        }
        Ok(latent)
    }

    /// `key` as a number in `range` (`default` when absent).
    pub fn number(
        &self,
        key: &str,
        range: std::ops::RangeInclusive<f64>,
        default: Option<f64>,
    ) -> Result<f64, String> {
        let Some(text) = self.text(key) else {
            return default.ok_or_else(|| format!("{key}: missing"));
        };
        let v = number(key, text)?;
        if !range.contains(&v) {
            return Err(format!(
                "{key}: {text} is out of range ({} to {})",
                range.start(),
                range.end()
            ));
        }
        Ok(v)
    }

    /// `key` as a whole number in `range` (`default` when absent).
    pub fn count(
        &self,
        key: &str,
        range: std::ops::RangeInclusive<usize>,
        default: usize,
    ) -> Result<usize, String> {
        let Some(text) = self.text(key) else {
            return Ok(default);
        };
        let v: usize = text
            .trim()
            .parse()
            .map_err(|_| format!("{key}: {text:?} is not a whole number"))?;
        if !range.contains(&v) {
            return Err(format!(
                "{key}: {v} is out of range ({} to {})",
                range.start(),
                range.end()
            ));
        }
        Ok(v)
    }

    /// `key` as comma-separated numbers, exactly `len` of them.
    pub fn numbers(&self, key: &str, len: usize) -> Result<Vec<f64>, String> {
        let text = self.text(key).ok_or_else(|| format!("{key}: missing"))?;
        let v = numbers(key, text)?;
        if v.len() != len {
            return Err(format!("{key}: expected {len} numbers, got {}", v.len()));
        }
        Ok(v)
    }
}

/// Comma-separated finite numbers within ±[`MAX_COORDINATE`].
fn numbers(key: &str, text: &str) -> Result<Vec<f64>, String> {
    if text.trim().is_empty() {
        return Err(format!("{key}: empty"));
    }
    text.split(',')
        .enumerate()
        .map(|(k, part)| number(key, part).map_err(|e| format!("{e} (coordinate {})", k + 1)))
        .collect()
}

/// One finite number within ±[`MAX_COORDINATE`].
fn number(key: &str, text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{key}: {text:?} is not a number"))?;
    if !v.is_finite() {
        return Err(format!("{key}: {text:?} is not a finite number"));
    }
    if v.abs() > MAX_COORDINATE {
        return Err(format!(
            "{key}: {text} is beyond ±{MAX_COORDINATE:e}, the largest accepted"
        ));
    }
    Ok(v)
}

/// Percent-decodes a query component (`+` is a space), which must be UTF-8.
fn decode(text: &str) -> Result<String, String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        match bytes[k] {
            b'+' => out.push(b' '),
            b'%' => {
                let hex = bytes
                    .get(k + 1..k + 3)
                    .and_then(|h| std::str::from_utf8(h).ok())
                    .and_then(|h| u8::from_str_radix(h, 16).ok())
                    .ok_or_else(|| format!("bad percent-encoding at byte {k}"))?;
                out.push(hex);
                k += 2;
            }
            b => out.push(b),
        }
        k += 1;
    }
    String::from_utf8(out).map_err(|_| "not UTF-8 once decoded".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latent_points_are_checked_for_dimension_and_finiteness() {
        let q = Query::parse(Some("latent=0.5,-1e-3"), &["latent"]).unwrap();
        assert_eq!(q.latent("latent", 2).unwrap(), vec![0.5, -1e-3]);
        assert!(q.latent("latent", 3).unwrap_err().contains("2 coordinates"));
        for bad in [
            "latent=nan,1",
            "latent=1,inf",
            "latent=1,,2",
            "latent=1e400,0",
        ] {
            let q = Query::parse(Some(bad), &["latent"]).unwrap();
            let e = q.latent("latent", 2).unwrap_err();
            assert!(e.starts_with("latent:"), "{bad}: {e}");
        }
        let q = Query::parse(Some("latent=2e6,0"), &["latent"]).unwrap();
        assert!(q.latent("latent", 2).unwrap_err().contains("beyond"));
    }

    #[test]
    fn unknown_repeated_and_badly_encoded_parameters_are_named() {
        let e = Query::parse(Some("size=2&colour=red"), &["size"]).unwrap_err();
        assert!(e.starts_with("colour: unknown parameter"), "{e}");
        let e = Query::parse(Some("size=2&size=3"), &["size"]).unwrap_err();
        assert!(e.starts_with("size: given more than once"), "{e}");
        let e = Query::parse(Some("size=%zz"), &["size"]).unwrap_err();
        assert!(e.starts_with("size: bad percent-encoding"), "{e}");
        let e = Query::parse(Some("size=%ff"), &["size"]).unwrap_err();
        assert!(e.contains("UTF-8"), "{e}");
        let q = Query::parse(Some("latent=0.5%2C1"), &["latent"]).unwrap();
        assert_eq!(q.latent("latent", 2).unwrap(), vec![0.5, 1.0]);
    }

    #[test]
    fn counts_and_numbers_respect_their_ranges() {
        let q = Query::parse(Some("size=2000&theta_i=45"), &["size", "theta_i"]).unwrap();
        assert!(q
            .count("size", 8..=1024, 256)
            .unwrap_err()
            .contains("out of range"));
        assert_eq!(q.number("theta_i", 0.0..=89.0, None).unwrap(), 45.0);
        let q = Query::parse(None, &["size"]).unwrap();
        assert_eq!(q.count("size", 8..=1024, 256).unwrap(), 256);
        let q = Query::parse(Some("size=-1"), &["size"]).unwrap();
        assert!(q
            .count("size", 8..=1024, 256)
            .unwrap_err()
            .contains("whole number"));
    }
}
