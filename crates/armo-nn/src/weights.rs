//! Inference weights as safetensors (burn's Linear layout `[in, out]`): to bytes, which the
//! caller writes with its atomic writer, and back from a file or from bytes.

use std::path::Path;

use burn::module::Module;
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::Device;

use crate::{ArAe, ArAeConfig, NetworkError};

/// The weights of `model` as a safetensors file's bytes.
pub fn weights_bytes<M: Module + ModuleSnapshot>(model: &M) -> Result<Vec<u8>, NetworkError> {
    let mut store = SafetensorsStore::from_bytes(None);
    model.save_into(&mut store).map_err(|e| NetworkError::Weights(e.to_string()))?;
    store.get_bytes().map_err(|e| NetworkError::Weights(e.to_string()))
}

/// Loads an ArAE saved by [`weights_bytes`] into a model built from `config` on `device`.
pub fn load_weights(config: &ArAeConfig, path: &Path, device: &Device) -> Result<ArAe, NetworkError> {
    load_module(ArAe::new(config, device), path)
}

/// `model` with the weights of the safetensors file at `path`, which must fit it exactly.
pub fn load_module<M: Module + ModuleSnapshot>(model: M, path: &Path) -> Result<M, NetworkError> {
    load_grown_module(model, path, |_| false, |_| false).map(|(model, _)| model)
}

/// As [`load_module`], from the file's bytes; `name` says where they came from in errors.
pub fn load_module_bytes<M: Module + ModuleSnapshot>(
    model: M,
    bytes: Vec<u8>,
    name: &str,
) -> Result<M, NetworkError> {
    load_module_bytes_dropping(model, bytes, name, |_| false)
}

/// As [`load_module_bytes`], except that the file's tensors whose paths `may_drop` accepts may
/// have no place in `model` and are left out: the training-only parts of a trained network.
pub fn load_module_bytes_dropping<M: Module + ModuleSnapshot>(
    model: M,
    bytes: Vec<u8>,
    name: &str,
    may_drop: impl Fn(&str) -> bool,
) -> Result<M, NetworkError> {
    load_module_lacking(model, bytes, name, |_| false, may_drop).map(|(model, _)| model)
}

/// As [`load_module`], except that the tensors whose paths `may_lack` accepts may be absent from
/// the file and keep the values `model` has (a network grown from a trained, smaller one), and
/// the file's tensors whose paths `may_drop` accepts may have no place in `model` (training-only
/// parts it does not carry on). Returns it with the paths of the tensors the file lacked (the
/// grown parts).
pub fn load_grown_module<M: Module + ModuleSnapshot>(
    model: M,
    path: &Path,
    may_lack: impl Fn(&str) -> bool,
    may_drop: impl Fn(&str) -> bool,
) -> Result<(M, Vec<String>), NetworkError> {
    let bytes = std::fs::read(path).map_err(|e| NetworkError::io(path, e))?;
    load_module_lacking(model, bytes, &path.display().to_string(), may_lack, may_drop)
}

fn load_module_lacking<M: Module + ModuleSnapshot>(
    mut model: M,
    bytes: Vec<u8>,
    name: &str,
    may_lack: impl Fn(&str) -> bool,
    may_drop: impl Fn(&str) -> bool,
) -> Result<(M, Vec<String>), NetworkError> {
    let mut store = SafetensorsStore::from_bytes(Some(bytes)).allow_partial(true);
    let result = model.load_from(&mut store).map_err(|e| NetworkError::Weights(format!("{name}: {e}")))?;
    let missing = result.missing.iter().filter(|(path, _)| !may_lack(path)).count();
    // A tensor the model has no place for means the file holds another network.
    let unused = result.unused.iter().filter(|path| !may_drop(path)).count();
    if !result.errors.is_empty() || missing > 0 || unused > 0 {
        return Err(NetworkError::Weights(format!(
            "{name}: does not fit this model ({missing} missing, {unused} unused, {} errors)",
            result.errors.len()
        )));
    }
    Ok((model, result.missing.into_iter().map(|(path, _)| path).collect()))
}
