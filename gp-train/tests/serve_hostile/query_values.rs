//! Bad values of the explorer's query parameters: each must be refused with a 400 naming its
//! parameter.

use crate::rng::Rng;

/// Bad values for a latent point of dimension `d` (each must be rejected naming `latent`).
pub(crate) fn bad_latents(d: usize, rng: &mut Rng) -> Vec<String> {
    let ok_coord = "0.25";
    let with = |bad: &str, at: usize| -> String {
        (0..d)
            .map(|k| {
                if k == at {
                    bad.to_string()
                } else {
                    ok_coord.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut v = Vec::new();
    for bad in [
        "nan",
        "NaN",
        "-nan",
        "inf",
        "-inf",
        "+inf",
        "infinity",
        "-Infinity",
        "1e309",
        "1e400",
        "-1e400",
        "2e6",
        "-1000001",
        "1e308",
        "abc",
        "0x10",
        "1..2",
        "--1",
        "1e",
        "e5",
        ".",
        "-",
        "1_0",
        "%6e%61%6e",
        "%69nf",
        "%",
        "%z",
        "%zz",
        "%g0",
        "%ff",
        "%c3%28",
        "%00",
        "%20",
        "1%2C",
        "",
    ] {
        v.push(with(bad, rng.below(d)));
    }
    v.push(format!("1{}", "0".repeat(400)));
    // Wrong dimension.
    v.push(String::new());
    v.push(vec![ok_coord; d + 1].join(","));
    v.push(vec![ok_coord; d + 7].join(","));
    if d > 1 {
        v.push(vec![ok_coord; d - 1].join(","));
    }
    v.push("0,".repeat(9_999) + "0"); // 10,000 coordinates
    v.push("0.5,".repeat(9_999) + "0.5");
    v.push(format!("{},", vec![ok_coord; d].join(","))); // trailing comma
    v.push(format!(",{}", vec![ok_coord; d].join(",")));
    v.push(vec![ok_coord; d].join(",,"));
    v.push(vec![ok_coord; d].join(";"));
    v.push(vec![ok_coord; d].join("+"));
    // Random soup that cannot be a valid point (it always holds a 'q').
    for _ in 0..40 {
        let n = 1 + rng.below(30);
        let mut t = rng.text(b"0123456789.,-+eE%q", n);
        let at = rng.below(t.len() + 1);
        t.insert(at, 'q');
        v.push(t);
    }
    v
}

/// Bad values of the other parameters, with the parameter they must name.
pub(crate) fn bad_others(path: &str) -> Vec<(&'static str, String)> {
    let mut v: Vec<(&'static str, String)> = Vec::new();
    let list = |key: &'static str, values: &[&str], v: &mut Vec<(&'static str, String)>| {
        for x in values {
            v.push((key, (*x).to_string()));
        }
    };
    match path {
        "/api/render.png" => list(
            "size",
            &[
                "0",
                "1",
                "7",
                "1025",
                "4096",
                "-1",
                "abc",
                "",
                "1e3",
                "64.0",
                "0x40",
                "99999999999999999999999",
                "%zz",
                "%ff",
                "nan",
                "inf",
            ],
            &mut v,
        ),
        "/api/bake" => list(
            "capacity",
            &["0", "257", "-4", "abc", "", "1.5", "%", "1e400"],
            &mut v,
        ),
        "/api/lobe" => list(
            "theta_i",
            &[
                "-1", "90", "89.0001", "-0.5", "180", "nan", "inf", "-inf", "1e400", "1e309",
                "abc", "", "%zz", "30,40",
            ],
            &mut v,
        ),
        "/api/field" => {
            list(
                "extent",
                &[
                    "1,0,-1,1",
                    "0,0,-1,1",
                    "-1,1,1,-1",
                    "-1,1,0,0",
                    "-1,1,-1",
                    "-1,1,-1,1,0",
                    "nan,1,-1,1",
                    "-1,inf,-1,1",
                    "1e400,1,-1,1",
                    "",
                    "a,b,c,d",
                    "-1;1;-1;1",
                ],
                &mut v,
            );
            list(
                "n",
                &["0", "1", "65", "-2", "abc", "", "2.5", "1e9"],
                &mut v,
            );
            list(
                "layer",
                &["foo", "", "SIGMA", "negative-energy", "%zz"],
                &mut v,
            );
            list(
                "axes",
                &[
                    "pc1",
                    "pc1,pc2,pc3",
                    "pc1,x2",
                    "pc0,pc1",
                    "pc1,pc1",
                    "pc1,pc9",
                    "x1,x3",
                    "y1,y2",
                    "pc,pc1",
                    "",
                    "%zz",
                ],
                &mut v,
            );
        }
        _ => {}
    }
    v
}
