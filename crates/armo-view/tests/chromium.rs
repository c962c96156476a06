//! The viewer page for real: headless Chromium loads it from the server, and the page reports the
//! bone count, that the canvas is not blank, and that selecting a joint paints its weights. A
//! screenshot is saved in target/armo-view-test/ to look at.

use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> PathBuf {
    let path = PathBuf::from(std::env::var("ARMO_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into()));
    assert!(
        path.exists(),
        "{} not found: install Debian's chromium (CI does) or set ARMO_CHROMIUM",
        path.display()
    );
    path
}

fn run_chromium(url: &str, extra: &[&str]) -> String {
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--virtual-time-budget=15000",
            "--window-size=1024,768",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs");
    assert!(out.status.success(), "chromium failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The value of `data-NAME` on the page's #status element.
fn status_attr(dom: &str, name: &str) -> String {
    let start = dom.find("id=\"status\"").expect("status element");
    let tag = &dom[start..start + dom[start..].find('>').unwrap()];
    let key = format!("data-{name}=\"");
    let at = tag.find(&key).unwrap_or_else(|| panic!("no {key} in {tag}")) + key.len();
    tag[at..at + tag[at..].find('"').unwrap()].to_string()
}

#[test]
fn page_loads_the_rig_in_chromium() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/dino_gt.glb");
    let model = armo_io::read_model(&path).unwrap();
    let joints = model.skeleton().unwrap().len();
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let page = armo_view::Page::from_glb_file(&path).unwrap();
    let (addr, server) = runtime.block_on(armo_view::bind(page, 0)).unwrap();
    assert!(addr.ip().is_loopback());
    runtime.spawn(server);
    let url = format!("http://{addr}/");

    let dom = run_chromium(&url, &["--dump-dom"]);
    assert_eq!(status_attr(&dom, "ready"), "1", "{dom}");
    assert_eq!(status_attr(&dom, "bones"), joints.to_string());
    let nonblank: f64 = status_attr(&dom, "nonblank").parse().unwrap();
    assert!(nonblank > 0.01, "canvas looks blank: {nonblank}");
    // The file's own materials may hold a little red; selecting a joint must add a lot more.
    let red_before: f64 = status_attr(&dom, "red").parse().unwrap();

    // Select the joint that carries the most weight and bend it: its weights show in red.
    // (three.js strips `.[]:/` from node names and turns spaces into `_`.)
    let skin = &model.rig.as_ref().unwrap().skin;
    let heaviest = (0..joints)
        .max_by(|&a, &b| {
            let total =
                |j: usize| (0..model.mesh.vertex_count()).map(|v| skin.weight(v, j as u32)).sum::<f32>();
            total(a).total_cmp(&total(b))
        })
        .unwrap();
    let name: String = model.skeleton().unwrap().names[heaviest]
        .chars()
        .filter(|c| !".[]:/".contains(*c))
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect();
    let dom = run_chromium(&format!("{url}?select={heaviest}&rx=40"), &["--dump-dom"]);
    assert_eq!(status_attr(&dom, "selected"), name);
    let red_after: f64 = status_attr(&dom, "red").parse().unwrap();
    assert!(red_after > red_before + 0.005, "weights not shown: red {red_before} → {red_after}");

    let shots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/armo-view-test");
    std::fs::create_dir_all(&shots).unwrap();
    let shot = shots.join("viewer.png");
    run_chromium(&url, &[&format!("--screenshot={}", shot.display())]);
    assert!(std::fs::metadata(&shot).unwrap().len() > 10_000, "screenshot too small");
}
