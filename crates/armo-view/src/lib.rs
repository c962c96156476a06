//! armo-view owns `armo view`: an HTTP server bound to 127.0.0.1 that serves one model as GLB
//! (a `.glb` as it is, keeping its animations; anything else written by armo-io) and a page built on a vendored three.js
//! (`vendor/three`, no CDN) where the user orbits the model, clicks a joint to see its weights
//! as a heat map, rotates joints to try the deformation and plays the file's animations.
//!
//! The page reports what it loaded in `#status` (`data-bones`, `data-nonblank`), which the
//! headless-Chromium test reads.
//!
//! Binding 127.0.0.1 keeps other machines out, but not other web pages in the user's browser: a
//! page whose domain resolves to 127.0.0.1 (DNS rebinding) could read the model. So a request
//! is answered only when its `Host` names the loopback (`localhost`, `127.0.0.1`, `[::1]`). A
//! connection that sends no request head within [`HEADER_TIMEOUT`] is closed, and at most
//! [`MAX_CONNECTIONS`] are served at once, so idle sockets cannot exhaust the server.

use std::net::SocketAddr;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use armo_core::Model;
use axum::Router;
use axum::extract::Request;
use axum::http::{StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::net::TcpListener;
use tokio::sync::Semaphore;

/// A connection that has not sent its request head in this time is closed.
pub const HEADER_TIMEOUT: Duration = Duration::from_secs(10);
/// Connections served at once; more wait for a free slot.
pub const MAX_CONNECTIONS: usize = 64;

/// Static files of the page: (URL path, content type, bytes).
const ASSETS: &[(&str, &str, &[u8])] = &[
    ("/", "text/html; charset=utf-8", include_bytes!("../assets/index.html")),
    ("/three/build/three.module.js", JS, include_bytes!("../vendor/three/build/three.module.js")),
    ("/three/build/three.core.js", JS, include_bytes!("../vendor/three/build/three.core.js")),
    (
        "/three/examples/jsm/loaders/GLTFLoader.js",
        JS,
        include_bytes!("../vendor/three/examples/jsm/loaders/GLTFLoader.js"),
    ),
    (
        "/three/examples/jsm/utils/BufferGeometryUtils.js",
        JS,
        include_bytes!("../vendor/three/examples/jsm/utils/BufferGeometryUtils.js"),
    ),
    (
        "/three/examples/jsm/utils/SkeletonUtils.js",
        JS,
        include_bytes!("../vendor/three/examples/jsm/utils/SkeletonUtils.js"),
    ),
    (
        "/three/examples/jsm/controls/OrbitControls.js",
        JS,
        include_bytes!("../vendor/three/examples/jsm/controls/OrbitControls.js"),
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
    /// (after checking that armo reads it: the bytes checked are the bytes served).
    pub fn from_glb_file(path: &Path) -> Result<Self, armo_io::IoError> {
        let glb = armo_io::read_bytes(path)?;
        let parse = |m: String| armo_io::IoError::Parse { path: path.to_owned(), format: "glTF", message: m };
        let model =
            armo_io::gltf_from_bytes(&glb, Some(armo_io::folder_of(path)), &armo_io::Limits::current())
                .map_err(parse)?
                .model;
        model.validate().map_err(|source| armo_io::IoError::Invalid { path: path.to_owned(), source })?;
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
    router
        .fallback(|| async { (StatusCode::NOT_FOUND, "not found") })
        .layer(axum::middleware::from_fn(loopback_host_only))
}

/// Answers only requests addressed to a loopback name (see the crate doc).
async fn loopback_host_only(request: Request, next: Next) -> Response {
    let host = request.headers().get(header::HOST).and_then(|h| h.to_str().ok());
    if host.is_some_and(is_loopback_host) {
        next.run(request).await
    } else {
        (StatusCode::MISDIRECTED_REQUEST, "armo view answers only to localhost, 127.0.0.1 or [::1]\n")
            .into_response()
    }
}

/// Whether a `Host` header value (`name` or `name:port`) names the loopback.
pub fn is_loopback_host(host: &str) -> bool {
    let name = match host.rsplit_once(':') {
        Some((name, port)) if !port.is_empty() && port.bytes().all(|b| b.is_ascii_digit()) => name,
        _ => host,
    };
    ["localhost", "127.0.0.1", "[::1]"].iter().any(|n| name.eq_ignore_ascii_case(n))
}

/// Binds 127.0.0.1:`port` (0: any free port) and returns the address and the server future.
pub async fn bind(
    page: Page,
    port: u16,
) -> std::io::Result<(SocketAddr, impl std::future::Future<Output = std::io::Result<()>> + use<>)> {
    let listener = TcpListener::bind(("127.0.0.1", port)).await?;
    let addr = listener.local_addr()?;
    Ok((addr, serve(listener, router(page))))
}

/// Serves HTTP/1.1 on `listener` with the limits of the crate doc (axum's own `serve` sets no
/// header timeout and no connection cap).
async fn serve(listener: TcpListener, router: Router) -> std::io::Result<()> {
    let slots = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    loop {
        let slot = Arc::clone(&slots).acquire_owned().await.expect("the semaphore is never closed");
        let stream = match listener.accept().await {
            Ok((stream, _)) => stream,
            // Out of file descriptors and the like: wait, then go on serving.
            Err(_) => {
                tokio::time::sleep(Duration::from_millis(100)).await;
                continue;
            }
        };
        let service = TowerToHyperService::new(router.clone());
        tokio::spawn(async move {
            let _ = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(HEADER_TIMEOUT)
                .serve_connection(TokioIo::new(stream), service)
                .await;
            drop(slot);
        });
    }
}
