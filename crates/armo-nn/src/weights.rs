//! Inference weights as safetensors (burn's Linear layout `[in, out]`): to bytes, which the
//! caller writes with its atomic writer, and back from a file.

use std::path::Path;

use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::Device;

use crate::{ArAe, ArAeConfig, NetworkError};

/// The weights of `model` as a safetensors file's bytes.
pub fn weights_bytes(model: &ArAe) -> Result<Vec<u8>, NetworkError> {
    let mut store = SafetensorsStore::from_bytes(None);
    model.save_into(&mut store).map_err(|e| NetworkError::Weights(e.to_string()))?;
    store.get_bytes().map_err(|e| NetworkError::Weights(e.to_string()))
}

/// Loads weights saved from [`weights_bytes`] into a model built from `config` on `device`.
pub fn load_weights(config: &ArAeConfig, path: &Path, device: &Device) -> Result<ArAe, NetworkError> {
    if !path.exists() {
        return Err(NetworkError::io(
            path,
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        ));
    }
    let mut model = ArAe::new(config, device);
    let mut store = SafetensorsStore::from_file(path);
    let result =
        model.load_from(&mut store).map_err(|e| NetworkError::Weights(format!("{}: {e}", path.display())))?;
    if !result.errors.is_empty() || !result.missing.is_empty() {
        return Err(NetworkError::Weights(format!(
            "{}: does not fit this model ({} missing, {} errors)",
            path.display(),
            result.missing.len(),
            result.errors.len()
        )));
    }
    Ok(model)
}
