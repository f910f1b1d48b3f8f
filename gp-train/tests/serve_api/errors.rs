//! Every call's errors: status and a message naming what is wrong.

use crate::*;

#[test]
fn every_call_names_what_is_wrong_with_its_request() {
    let f = fixture("serve-api-errors", 2, "softplus");
    let p = text(&latents(&f.summary)[0]);
    let cases: Vec<(String, u16, &str)> = vec![
        (
            "/api/model?x=1".into(),
            400,
            "x: this call takes no parameters",
        ),
        ("/api/material".into(), 400, "latent: missing"),
        (
            "/api/material?latent=1".into(),
            400,
            "latent: 1 coordinate given, the model's latent space has 2",
        ),
        (
            "/api/material?latent=nan,0".into(),
            400,
            "latent: \"nan\" is not a finite number",
        ),
        (
            "/api/material?latent=1e400,0".into(),
            400,
            "latent: \"1e400\" is not a finite number",
        ),
        (
            "/api/material?latent=2e6,0".into(),
            400,
            "latent: 2e6 is beyond",
        ),
        (
            "/api/material?latent=a,b".into(),
            400,
            "latent: \"a\" is not a number",
        ),
        (
            format!("/api/material?latent={p}&latent={p}"),
            400,
            "latent: given more than once",
        ),
        (
            format!("/api/material?latent={p}&size=3"),
            400,
            "size: unknown parameter",
        ),
        (
            format!("/api/render.png?latent={p}&size=1025"),
            400,
            "size: 1025 is out of range (8 to 1024)",
        ),
        (
            format!("/api/render.png?latent={p}&size=7"),
            400,
            "size: 7 is out of range",
        ),
        (
            format!("/api/render.png?latent={p}&size=big"),
            400,
            "size: \"big\" is not a whole number",
        ),
        (
            format!("/api/bake?latent={p}&capacity=0"),
            400,
            "capacity: 0 is out of range",
        ),
        (format!("/api/lobe?latent={p}"), 400, "theta_i: missing"),
        (
            format!("/api/lobe?latent={p}&theta_i=90"),
            400,
            "theta_i: 90 is out of range (0 to 89)",
        ),
        (format!("/api/field?latent={p}"), 400, "extent: missing"),
        (
            format!("/api/field?latent={p}&extent=1,0,0,1"),
            400,
            "extent: 1,0,0,1 needs U0 < U1",
        ),
        (
            format!("/api/field?latent={p}&extent=0,1,0,1&n=65"),
            400,
            "n: 65 is out of range (2 to 64)",
        ),
        (
            format!("/api/field?latent={p}&extent=0,1,0,1&layer=albedo"),
            400,
            "layer: \"albedo\" is not sigma",
        ),
        (
            format!("/api/field?latent={p}&extent=0,1,0,1&axes=pc1,x2"),
            400,
            "axes: \"pc1,x2\" mixes",
        ),
        (
            format!("/api/field?latent={p}&extent=0,1,0,1&axes=pc1,pc3"),
            400,
            "axes: \"pc3\": the model has axes 1 to 2",
        ),
        (
            format!("/api/field?latent={p}&extent=0,1,0,1&axes=x1,x1"),
            400,
            "axes: \"x1,x1\" names one axis twice",
        ),
        ("/api/nope".into(), 404, "no such page: /api/nope"),
        ("/explorer.js.map".into(), 404, "no such page"),
        ("/api/project".into(), 405, "GET /api/project: use POST"),
    ];
    for (path, status, message) in &cases {
        let r = get(f.server.addr, path);
        assert_eq!(r.status, *status, "{path}: {}", r.text());
        let error = r.json()["error"].as_str().unwrap_or_default().to_string();
        assert!(
            error.starts_with(message),
            "{path}: {error:?} does not start with {message:?}"
        );
    }
    // Wrong methods on GET calls.
    let r = post(&f.server, &format!("/api/material?latent={p}"), b"");
    assert_eq!(r.status, 405, "{}", r.text());
    assert_eq!(r.header("allow"), Some("GET"));
    // Bodies: not a MERL file, too large, a table of another shape, no length.
    let r = post(&f.server, "/api/project", b"not a table");
    assert_eq!(r.status, 400, "{}", r.text());
    assert!(
        r.json()["error"].as_str().unwrap().starts_with("body: "),
        "{}",
        r.text()
    );
    let limit = f.summary["limits"]["max_body_bytes"].as_u64().unwrap();
    assert_eq!(limit, MerlFile::file_size(tables_shape(&f.tables)));
    let raw = format!(
        "POST /api/project HTTP/1.1\r\nHost: {}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        f.server.addr,
        limit + 1
    );
    let r = request(f.server.addr, raw.as_bytes(), GET_TIMEOUT).unwrap();
    assert_eq!(r.status, 413, "{}", r.text());
    let other = f.dir.join("other");
    common::ok(&[
        "--quiet",
        "synth",
        "--out",
        other.to_str().unwrap(),
        "--count",
        "1",
        "--resolution",
        "8x8x16",
    ]);
    let small = std::fs::read(
        std::fs::read_dir(&other)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .find(|p| p.extension().is_some_and(|x| x == "binary"))
            .unwrap(),
    )
    .unwrap();
    let r = post(&f.server, "/api/project", &small);
    assert_eq!(r.status, 400, "{}", r.text());
    assert!(
        r.text()
            .contains("table is 8x8x16 but the model's is 16x16x32"),
        "{}",
        r.text()
    );
    let raw = format!("POST /api/project HTTP/1.1\r\nHost: {}\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\n0\r\n\r\n", f.server.addr);
    let r = request(f.server.addr, raw.as_bytes(), GET_TIMEOUT).unwrap();
    assert_eq!(r.status, 411, "{}", r.text());
    // The page and its files.
    for (path, kind) in [
        ("/", "text/html"),
        ("/explorer.js", "text/javascript"),
        ("/explorer.css", "text/css"),
    ] {
        let r = ok(get(f.server.addr, path));
        assert!(
            r.header("content-type").unwrap().starts_with(kind),
            "{path}"
        );
    }
}

fn tables_shape(tables: &Path) -> gp_core::TableShape {
    let first = std::fs::read_dir(tables)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "binary"))
        .unwrap();
    MerlFile::read_shape(&first).unwrap()
}
