//! armo-view owns `armo view`: an HTTP server bound to 127.0.0.1 that serves one model as GLB
//! (written by armo-io, so any input format works) and a page built on a vendored three.js
//! (`assets/three`, no CDN) where the user orbits the model, clicks a joint to see its weights
//! as a heat map, rotates joints to try the deformation and plays the file's animations.
//!
//! The page reports what it loaded in `#status` (`data-bones`, `data-nonblank`), which the
//! headless-Chromium test reads.

use std::net::SocketAddr;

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

/// The page's routes for `model` (its GLB is encoded once, up front).
pub fn router(model: &Model, title: &str) -> Result<Router, String> {
    let glb = armo_io::glb_bytes(model, &armo_io::GlbOptions::default())?;
    let info = serde_json::json!({
        "title": title,
        "joints": model.skeleton().map_or(0, |s| s.len()),
        "vertices": model.mesh.vertex_count(),
    })
    .to_string();
    let mut router = Router::new()
        .route("/model.glb", get(move || async move { respond("model/gltf-binary", glb.clone()) }))
        .route(
            "/info.json",
            get(move || async move { respond("application/json", info.clone().into_bytes()) }),
        );
    for &(path, content_type, bytes) in ASSETS {
        router = router.route(path, get(move || async move { respond(content_type, bytes.to_vec()) }));
    }
    Ok(router.fallback(|| async { (StatusCode::NOT_FOUND, "not found") }))
}

/// Binds 127.0.0.1:`port` (0: any free port) and returns the address and the server future.
pub async fn bind(
    model: &Model,
    title: &str,
    port: u16,
) -> std::io::Result<(SocketAddr, impl std::future::Future<Output = std::io::Result<()>> + use<>)> {
    let router = router(model, title).map_err(std::io::Error::other)?;
    let listener = tokio::net::TcpListener::bind(("127.0.0.1", port)).await?;
    let addr = listener.local_addr()?;
    Ok((addr, async move { axum::serve(listener, router).await }))
}
