//! Resources a glTF file names by URI (buffers; images later). A model may only read what sits
//! in its own folder: a `..` step, an absolute path, a scheme (`file:`, `http:`, a drive letter),
//! a symbolic link that leads out of the folder, and anything but a regular file (devices,
//! pipes, `/proc` entries) are refused, and every read is capped by [`Limits::max_file_bytes`]
//! before it starts. Embedded `data:` URIs are decoded here too, also under the cap.

use std::path::{Component, Path, PathBuf};

use base64::Engine as _;

use crate::limits::{Limits, read_regular_file};

/// The bytes `uri` names, for a model whose folder is `base` (`None`: only `data:` URIs).
pub(crate) fn read_uri(uri: &str, base: Option<&Path>, limits: &Limits) -> Result<Vec<u8>, String> {
    if let Some(data) = uri.strip_prefix("data:") {
        return decode_data_uri(data, limits.max_file_bytes);
    }
    let Some(base) = base else {
        return Err(format!("uri {:?} names an external file, which needs the model's folder", short(uri)));
    };
    let path = resolve(uri, base)?;
    read_regular_file(&path, limits.max_file_bytes).map_err(|e| match e {
        crate::IoError::Io { source, .. } => format!("uri {:?}: {source}", short(uri)),
        other => other.to_string(),
    })
}

/// The file a relative `uri` names inside `base`, or why it may not be read.
fn resolve(uri: &str, base: &Path) -> Result<PathBuf, String> {
    let refuse =
        |why: &str| Err(format!("uri {:?} {why}; armo reads only files in the model's folder", short(uri)));
    if has_scheme(uri) {
        return refuse("has a scheme");
    }
    let decoded: Vec<u8> = percent_encoding::percent_decode_str(uri).collect();
    let Ok(relative) = String::from_utf8(decoded) else {
        return refuse("is not UTF-8 once percent-decoded");
    };
    if relative.is_empty() || relative.contains('\0') {
        return refuse("is empty or holds a NUL byte");
    }
    // Checked again after decoding: `%2e%2e/` and `%2Fetc` must not slip through.
    if relative.starts_with('/') || relative.contains('\\') || has_scheme(&relative) {
        return refuse("is an absolute or Windows path");
    }
    let relative = Path::new(&relative);
    if !relative.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir)) {
        return refuse("leaves the model's folder");
    }
    let joined = base.join(relative);
    // Symbolic links inside the folder may still point out of it; compare real paths.
    let real_base = base.canonicalize().map_err(|e| format!("{}: {e}", base.display()))?;
    let real = joined.canonicalize().map_err(|e| format!("uri {:?}: {e}", short(uri)))?;
    if !real.starts_with(&real_base) {
        return refuse("leads out of the model's folder through a link");
    }
    Ok(real)
}

/// `scheme:` as RFC 3986 spells it (a letter, then letters, digits, `+`, `-`, `.`), which also
/// catches Windows drive letters (`C:`).
fn has_scheme(uri: &str) -> bool {
    let Some((scheme, _)) = uri.split_once(':') else { return false };
    let mut chars = scheme.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
}

/// `data:[<media type>][;base64],<data>` after the `data:`.
fn decode_data_uri(data: &str, max_bytes: u64) -> Result<Vec<u8>, String> {
    let (header, payload) = data.split_once(',').ok_or("data uri without a comma")?;
    // Decoded data is at most as long as its text (base64: three quarters of it).
    let bound = if header.ends_with(";base64") { payload.len() / 4 * 3 + 3 } else { payload.len() };
    if bound as u64 > max_bytes {
        return Err(format!("data uri holds up to {bound} bytes, more than the limit of {max_bytes}"));
    }
    if header.ends_with(";base64") {
        base64::engine::general_purpose::STANDARD
            .decode(payload.trim_end())
            .map_err(|e| format!("data uri: bad base64: {e}"))
    } else {
        Ok(percent_encoding::percent_decode_str(payload).collect())
    }
}

/// A URI as quoted in messages: never more than 80 characters of it.
fn short(uri: &str) -> String {
    match uri.char_indices().nth(80) {
        Some((cut, _)) => format!("{}…", &uri[..cut]),
        None => uri.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scheme_detection() {
        for uri in ["file:///etc/passwd", "http://x/y.bin", "C:/x.bin", "c:\\x.bin", "data:,"] {
            assert!(has_scheme(uri), "{uri}");
        }
        for uri in ["buffer.bin", "sub/dir/a.bin", "a%3Ab.bin", "./x:y.bin", "1abc:x"] {
            assert!(!has_scheme(uri), "{uri}");
        }
    }

    #[test]
    fn data_uris_decode_under_the_cap() {
        assert_eq!(decode_data_uri("application/octet-stream;base64,AAEC", 16).unwrap(), vec![0, 1, 2]);
        assert_eq!(decode_data_uri(",a%20b", 16).unwrap(), b"a b".to_vec());
        assert!(decode_data_uri(";base64,AAECAAECAAECAAEC", 4).unwrap_err().contains("limit"));
        assert!(decode_data_uri(";base64,***", 16).unwrap_err().contains("base64"));
    }
}
