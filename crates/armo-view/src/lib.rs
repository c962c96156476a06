//! armo-view owns `armo view`: an HTTP server bound to 127.0.0.1 that serves one model as GLB
//! (a `.glb` as it is, keeping its animations; anything else written by armo-io) and a page built on a vendored three.js
//! (`assets/three`, no CDN) where the user orbits the model, clicks a joint to see its weights
//! as a heat map, rotates joints to try the deformation and plays the file's animations.
//!
//! The page reports what it loaded in `#status` (`data-bones`, `data-nonblank`), which the
//! headless-Chromium test reads.

use std::net::SocketAddr;
use std::path::Path;

use armo_core::Model;
use axum::Router;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

/// Static files of the page: (URL path, content type, bytes).
const ASSETS: &[(&str, &str, &[u8])] = &[
    ("/", "text/html; charset=utf-8", include_bytes!("../assets/index.html")),
    ("/three/build/three.module.js", JS, include_bytes!("../assets/three/build/three.module.js")),
    ("/three/build/three.core.js", JS, include_bytes!("../assets/three/build/three.core.js")),
    (
        "/three/examples/jsm/loaders/GLTFLoader.js",
        JS,
        include_bytes!("../assets/three/examples/jsm/loaders/GLTFLoader.js"),
    ),
    (
        "/three/examples/jsm/utils/BufferGeometryUtils.js",
        JS,
        include_bytes!("../assets/three/examples/jsm/utils/BufferGeometryUtils.js"),
    ),
    (
        "/three/examples/jsm/utils/SkeletonUtils.js",
        JS,
        include_bytes!("../assets/three/examples/jsm/utils/SkeletonUtils.js"),
    ),
    (
        "/three/examples/jsm/controls/OrbitControls.js",
        JS,
        include_bytes!("../assets/three/examples/jsm/controls/OrbitControls.js"),
    ),
];
const JS: &str = "text/javascript; charset=utf-8";

fn respond(content_type: &'static str, body: Vec<u8>) -> Response {
    ([(header::CONTENT_TYPE, content_type), (header::CACHE_CONTROL, "no-store")], body).into_response()
}

/// What the page shows: a GLB and a few facts about it.
#[derive(Clone, Debug)]
pub struct Page {
    pub glb: Vec<u8>,
    pub title: String,
    pub joints: usize,
    pub vertices: usize,
}

impl Page {
    /// A page for `model`, encoded as armo's GLB.
    pub fn from_model(model: &Model, title: &str) -> Result<Self, String> {
        Ok(Self {
            glb: armo_io::glb_bytes(model, &armo_io::GlbOptions::default())?,
            title: title.to_string(),
            joints: model.skeleton().map_or(0, |s| s.len()),
            vertices: model.mesh.vertex_count(),
        })
    }

    /// A page for a `.glb` file, served as it is so its animations and materials come along
    /// (after checking that armo reads it).
    pub fn from_glb_file(path: &Path) -> Result<Self, armo_io::IoError> {
        let model = armo_io::read_model(path)?;
        let glb =
            std::fs::read(path).map_err(|e| armo_io::IoError::Io { path: path.to_owned(), source: e })?;
        let title = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
        Ok(Self {
            glb,
            title,
            joints: model.skeleton().map_or(0, |s| s.len()),
            vertices: model.mesh.vertex_count(),
        })
    }
}

/// The page's routes.
pub fn router(page: Page) -> Router {
    let info = serde_json::json!({ "title": page.title, "joints": page.joints, "vertices": page.vertices })
        .to_string();
    let glb = page.glb;
    let mut router = Router::new()
        .route("/model.glb", get(move || async move { respond("model/gltf-binary", glb.clone()) }))
        .route(
            "/info.json",
            get(move || async move { respond("application/json", info.clone().into_bytes()) }),
        );
    for &(path, content_type, bytes) in ASSETS {
        router = router.route(path, get(move || async move { respond(content_type, bytes.to_vec()) }));
    }
    router.fallback(|| async { (StatusCode::NOT_FOUND, "not found") })
}

/// Binds 127.0.0.1:`port` (0: any free port) and returns the address and the server future.
pub async fn bind(
    page: Page,
    port: u16,
) -> std::io::Result<(SocketAddr, impl std::future::Future<Output = std::io::Result<()>> + use<>)> {
    let listener = tokio::net::TcpListener::bind(("127.0.0.1", port)).await?;
    let addr = listener.local_addr()?;
    let router = router(page);
    Ok((addr, async move { axum::serve(listener, router).await }))
}
