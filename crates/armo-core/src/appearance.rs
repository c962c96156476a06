//! What a mesh looks like: its materials, textures and images, carried from the file armo read
//! to the file it writes, so a rigged model is not returned grey.
//!
//! Materials keep glTF 2.0's form (its JSON objects, PBR metallic-roughness, with extensions
//! and extras): the material model glTF viewers, Blender's importer and game engines share, so
//! nothing of a glTF source is lost, and other formats' materials are translated into it once, at
//! the reader.

/// The materials a mesh's groups name and the textures and images they use. Texture indices
/// in a material point into `textures`, a texture's image into `images`, as in glTF.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Appearance {
    /// glTF `materials[]` objects, as the file had them.
    pub materials: Vec<serde_json::Value>,
    /// glTF `textures[]` objects with their sampler inlined (`"sampler"` holds the sampler
    /// object, not an index), so each texture stands alone.
    pub textures: Vec<serde_json::Value>,
    pub images: Vec<Image>,
}

/// An encoded image (PNG, JPEG, …) as the file held it.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub name: Option<String>,
    /// `image/png`, `image/jpeg`, … (guessed from the bytes when the file did not say).
    pub mime_type: String,
    pub bytes: Vec<u8>,
}

impl Image {
    /// The MIME type a file's bytes announce, for images whose file gives none.
    pub fn sniff_mime_type(bytes: &[u8]) -> Option<&'static str> {
        if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            Some("image/png")
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            Some("image/jpeg")
        } else if bytes.len() >= 12 && &bytes[0..4] == b"RIFF" && &bytes[8..12] == b"WEBP" {
            Some("image/webp")
        } else if bytes.starts_with(b"\xABKTX 20\xBB") {
            Some("image/ktx2")
        } else {
            None
        }
    }
}
