//! Broken query strings: one faulty parameter per request, the others valid, in a random order
//! (the fault is then the only one to name); parameters where a route takes none.

use std::net::SocketAddr;

use crate::cases::{Case, Expect, Send};
use crate::query_values::{bad_latents, bad_others};
use crate::rng::Rng;
use crate::{latent_text, raw, TestModel};

/// One faulty parameter of a route, the rest valid.
struct Route {
    path: &'static str,
    /// Valid parameters other than `latent` (`latent` is added unless it is the fault).
    base: &'static [(&'static str, &'static str)],
}

const ROUTES: &[Route] = &[
    Route {
        path: "/api/material",
        base: &[],
    },
    Route {
        path: "/api/render.png",
        base: &[("size", "8")],
    },
    Route {
        path: "/api/bake",
        base: &[("capacity", "4")],
    },
    Route {
        path: "/api/lobe",
        base: &[("theta_i", "30")],
    },
    Route {
        path: "/api/field",
        base: &[
            ("axes", "pc1,pc2"),
            ("extent", "-1,1,-1,1"),
            ("n", "2"),
            ("layer", "sigma"),
        ],
    },
];

/// The query `params` in order, `key=value` each.
fn query(params: &[(String, String)]) -> String {
    params
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join("&")
}

fn api_case(kind: &'static str, addr: SocketAddr, target: String, key: &str) -> Case {
    Case {
        kind,
        bytes: raw("GET", &target, addr, "", None),
        send: Send::Whole,
        expect: Expect::Api(400, format!("{key}:")),
    }
}

/// Pushes the query-string cases onto `cases`.
pub(crate) fn push(addr: SocketAddr, m: &TestModel, rng: &mut Rng, cases: &mut Vec<Case>) {
    let good_latent = latent_text(&m.latent[0]);
    for route in ROUTES {
        let base = |rng: &mut Rng, latent: Option<String>| -> Vec<(String, String)> {
            let mut p: Vec<(String, String)> = route
                .base
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            if let Some(l) = latent {
                p.push(("latent".into(), l));
            }
            // A deterministic shuffle.
            for i in (1..p.len()).rev() {
                let j = rng.below(i + 1);
                p.swap(i, j);
            }
            p
        };
        for bad in bad_latents(m.dim, rng) {
            let p = base(rng, Some(bad));
            cases.push(api_case(
                "query: bad latent",
                addr,
                format!("{}?{}", route.path, query(&p)),
                "latent",
            ));
        }
        // latent missing; latent without '='; latent twice.
        let p = base(rng, None);
        cases.push(api_case(
            "query: latent missing",
            addr,
            format!("{}?{}", route.path, query(&p)),
            "latent",
        ));
        let mut q = query(&base(rng, None));
        q.push_str(if q.is_empty() { "latent" } else { "&latent" });
        cases.push(api_case(
            "query: missing '='",
            addr,
            format!("{}?{q}", route.path),
            "latent",
        ));
        let p = base(rng, Some(good_latent.clone()));
        cases.push(api_case(
            "query: duplicated",
            addr,
            format!("{}?{}&latent={good_latent}", route.path, query(&p)),
            "latent",
        ));
        // Bad values of the route's other parameters.
        for (key, bad) in bad_others(route.path) {
            let mut p = base(rng, Some(good_latent.clone()));
            if let Some(slot) = p.iter_mut().find(|(k, _)| k == key) {
                slot.1 = bad;
            } else {
                p.push((key.to_string(), bad));
            }
            cases.push(api_case(
                "query: bad value",
                addr,
                format!("{}?{}", route.path, query(&p)),
                key,
            ));
        }
        // The other parameters without '=' and twice.
        for (key, value) in route.base {
            let p: Vec<(String, String)> = base(rng, Some(good_latent.clone()))
                .into_iter()
                .filter(|(k, _)| k != key)
                .collect();
            let mut q = query(&p);
            q.push('&');
            q.push_str(key);
            // Without '=' the value is empty: not a valid value of any of these.
            cases.push(api_case(
                "query: missing '='",
                addr,
                format!("{}?{q}", route.path),
                key,
            ));
            let p = base(rng, Some(good_latent.clone()));
            cases.push(api_case(
                "query: duplicated",
                addr,
                format!("{}?{}&{key}={value}", route.path, query(&p)),
                key,
            ));
        }
        // Unknown parameters (wherever they stand, they are the only fault).
        for (key, unknown) in [
            ("colour", "colour"),
            ("latent2", "latent2"),
            ("Latent", "Latent"),
            ("size%20", "size "),
            ("x", "x"),
            ("_", "_"),
            ("latent%5B%5D", "latent[]"),
            ("cb", "cb"),
            ("%6Eame", "name"),
        ] {
            let key = key.to_string();
            let mut p = base(rng, Some(good_latent.clone()));
            let at = rng.below(p.len() + 1);
            p.insert(at, (key, "1".into()));
            cases.push(api_case(
                "query: unknown parameter",
                addr,
                format!("{}?{}", route.path, query(&p)),
                unknown,
            ));
        }
        // A key that does not decode.
        for key in ["%zz", "%", "%ff", "%c3%28"] {
            let mut p = base(rng, Some(good_latent.clone()));
            p.insert(0, (key.to_string(), "1".into()));
            cases.push(api_case(
                "query: undecodable key",
                addr,
                format!("{}?{}", route.path, query(&p)),
                "query",
            ));
        }
    }
    // /api/model takes no parameters.
    for key in ["latent", "size", "x", "callback"] {
        cases.push(api_case(
            "query: /api/model param",
            addr,
            format!("/api/model?{key}=1"),
            key,
        ));
    }
    // /api/project's name, and unknown parameters there.
    for (q, key) in [
        ("name=%zz", "name"),
        ("name=%ff", "name"),
        ("latent=0,0", "latent"),
        ("name=a&name=b", "name"),
    ] {
        let body = vec![0u8; 12];
        cases.push(Case {
            kind: "query: /api/project",
            bytes: raw("POST", &format!("/api/project?{q}"), addr, "", Some(&body)),
            send: Send::Whole,
            expect: Expect::Api(400, format!("{key}:")),
        });
    }
}
