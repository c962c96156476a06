//! glTF 2.0: reading `.gltf` (external or embedded buffers) and `.glb` ([`read`]) and writing
//! rigged GLB ([`write`]), as `docs/protocol` §5 says.

pub(crate) mod animation;
pub(crate) mod read;
pub(crate) mod write;
