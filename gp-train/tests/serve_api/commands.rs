//! Render, bake and project: the API's answers against the files the command line writes.

use crate::*;

#[test]
fn render_bake_and_project_answer_what_the_command_line_writes() {
    let f = fixture("serve-api-cli", 3, "softplus");
    let points = latents(&f.summary);
    let interior = midpoint(&points[0], &points[3], 0.4);
    let m = f.model.to_str().unwrap();
    for (k, latent) in [points[1].clone(), interior.clone()].iter().enumerate() {
        let latent_arg = format!("--latent={}", text(latent));
        // Render.
        let png_path = f.dir.join(format!("cli-{k}.png"));
        common::ok(&[
            "render",
            "--model",
            m,
            &latent_arg,
            "--size",
            "40",
            "--out",
            png_path.to_str().unwrap(),
        ]);
        let served = ok(get(
            f.server.addr,
            &format!("/api/render.png?latent={}&size=40", text(latent)),
        ));
        assert_eq!(served.header("content-type"), Some("image/png"));
        let (w, cli_pixels) = pixels(&std::fs::read(&png_path).unwrap());
        assert_eq!(w, 40);
        let served_pixels = pixels(&served.body).1;
        let differing = served_pixels
            .iter()
            .zip(&cli_pixels)
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            served_pixels.len() == cli_pixels.len() && differing == 0,
            "render at point {k}: {differing} of {} values differ from gp-train render's",
            cli_pixels.len()
        );
        // Bake.
        let baked = f.dir.join(format!("cli-{k}.binary"));
        common::ok(&["bake", m, &latent_arg, "--out", baked.to_str().unwrap()]);
        let served = ok(get(
            f.server.addr,
            &format!("/api/bake?latent={}", text(latent)),
        ));
        assert_eq!(
            served.body,
            std::fs::read(&baked).unwrap(),
            "bake at point {k}"
        );
        // Project the baked file.
        let json = f.dir.join(format!("cli-{k}.json"));
        common::ok(&[
            "--quiet",
            "project",
            m,
            baked.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ]);
        let mut expected: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        let mut expected = expected.as_array_mut().unwrap().remove(0);
        expected["input"] = Value::from("baked.binary");
        let body = std::fs::read(&baked).unwrap();
        let served = post(&f.server, "/api/project?name=baked.binary", &body);
        assert_eq!(ok(served).json(), expected, "project at point {k}");
    }
}
