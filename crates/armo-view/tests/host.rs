//! The server answers only requests addressed to the loopback (a DNS-rebinding page sends its
//! own domain as Host) and closes connections that never send a request.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

fn serve() -> (tokio::runtime::Runtime, SocketAddr) {
    let model = armo_testkit::rigged_tube(1.0, 4, 3);
    let page = armo_view::Page::from_model(&model, "tube").unwrap();
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let (addr, server) = runtime.block_on(armo_view::bind(page, 0)).unwrap();
    runtime.spawn(server);
    (runtime, addr)
}

/// The status line of a GET of `path` with the given Host header (none: no header).
fn status(addr: SocketAddr, path: &str, host: Option<&str>) -> String {
    let mut stream = TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let host = host.map(|h| format!("Host: {h}\r\n")).unwrap_or_default();
    write!(stream, "GET {path} HTTP/1.1\r\n{host}Connection: close\r\n\r\n").unwrap();
    let mut response = Vec::new();
    let _ = stream.read_to_end(&mut response);
    String::from_utf8_lossy(&response).lines().next().unwrap_or("").to_string()
}

#[test]
fn only_loopback_hosts_are_answered() {
    let (_runtime, addr) = serve();
    let port = addr.port();
    for host in
        [format!("127.0.0.1:{port}"), format!("localhost:{port}"), "LOCALHOST".into(), "[::1]:80".into()]
    {
        assert!(status(addr, "/model.glb", Some(&host)).contains("200"), "{host}");
    }
    for host in [Some(format!("evil.example:{port}")), Some("127.0.0.1.evil.example".into()), None] {
        let line = status(addr, "/model.glb", host.as_deref());
        assert!(line.contains("421") || line.contains("400"), "{host:?}: {line}");
    }
    assert!(armo_view::is_loopback_host("[::1]") && !armo_view::is_loopback_host("localhost.evil"));
}

#[test]
fn a_connection_that_sends_nothing_is_closed() {
    let (_runtime, addr) = serve();
    let started = Instant::now();
    let mut idle = TcpStream::connect(addr).unwrap();
    idle.set_read_timeout(Some(armo_view::HEADER_TIMEOUT * 3)).unwrap();
    let mut buffer = [0u8; 64];
    // The server closes it (EOF or reset); a read timeout would mean it is held open.
    match idle.read(&mut buffer) {
        Ok(_) => {}
        Err(e) => assert!(e.kind() == std::io::ErrorKind::ConnectionReset, "held open: {e}"),
    }
    assert!(started.elapsed() < armo_view::HEADER_TIMEOUT * 3);
    // Meanwhile the server still answers.
    assert!(status(addr, "/info.json", Some("localhost")).contains("200"));
}
