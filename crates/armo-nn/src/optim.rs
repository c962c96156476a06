//! AdamW (decoupled weight decay) with global-norm gradient clipping. The moments are keyed by
//! parameter path, not by burn's random `ParamId`s, so they save to safetensors and load into a
//! freshly built model: resuming continues bit-identically. Parameters may learn at a multiple of
//! the rate (a grown part, new among trained ones); the multiples are saved with the moments.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use safetensors::tensor::{Dtype, TensorView};

use crate::NetworkError;

#[derive(Clone, Copy, Debug)]
pub struct AdamWSettings {
    pub beta1: f64,
    pub beta2: f64,
    pub epsilon: f64,
    /// Applied to matrices (rank ≥ 2) only: not to biases or LayerNorm gains.
    pub weight_decay: f64,
}

struct Moments {
    first: Tensor<1>,
    second: Tensor<1>,
}

pub struct AdamW {
    settings: AdamWSettings,
    /// Updates taken so far (bias correction uses it).
    steps: u64,
    moments: BTreeMap<String, Moments>,
    /// Learning-rate multiples by parameter path (absent: 1).
    rate_scales: BTreeMap<String, f64>,
}

/// Metadata key prefix of a learning-rate multiple in the saved state.
const SCALE_KEY: &str = "rate_scale.";

impl AdamW {
    pub fn new(settings: AdamWSettings) -> Self {
        Self { settings, steps: 0, moments: BTreeMap::new(), rate_scales: BTreeMap::new() }
    }

    /// Makes the parameters of `model` at `paths` learn at `scale` times the step's rate (weight
    /// decay too, as AdamW ties it to the rate). A path that names no parameter of `model` is
    /// refused, so a misspelt part cannot silently learn at the common rate.
    pub fn scale_learning_rate<M: Module>(
        &mut self,
        model: &M,
        paths: &[String],
        scale: f64,
    ) -> Result<(), NetworkError> {
        let known = parameter_paths(model);
        if let Some(unknown) = paths.iter().find(|p| !known.contains(*p)) {
            return Err(NetworkError::Weights(format!(
                "no parameter at {unknown} to scale the learning rate of"
            )));
        }
        self.rate_scales.extend(paths.iter().map(|p| (p.clone(), scale)));
        Ok(())
    }

    /// The learning-rate multiples set by [`scale_learning_rate`](Self::scale_learning_rate).
    pub fn rate_scales(&self) -> &BTreeMap<String, f64> {
        &self.rate_scales
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// One update of `model` by `grads` with learning rate `lr`, gradients first scaled so
    /// their global L2 norm is at most `clip_norm`. Returns the model and the norm before
    /// clipping.
    pub fn step<M: Module>(&mut self, model: M, grads: GradientsParams, lr: f64, clip_norm: f64) -> (M, f64) {
        let mut norm = GradientNorm { grads: &grads, total: None };
        model.visit(&mut norm);
        let norm = norm.total.map_or(0.0, |t| t.into_scalar::<f32>() as f64).sqrt();
        let scale = if norm > clip_norm && norm > 0.0 { clip_norm / norm } else { 1.0 };
        self.steps += 1;
        let mut update = Update { optimizer: self, grads, lr, scale, path: Vec::new() };
        let model = model.map(&mut update);
        (model, norm)
    }

    /// The moments as safetensors bytes (`first.<path>`, `second.<path>`; the step count in
    /// the metadata).
    pub fn to_safetensors(&self) -> Result<Vec<u8>, NetworkError> {
        let mut buffers: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
        for (path, m) in &self.moments {
            for (kind, t) in [("first", &m.first), ("second", &m.second)] {
                let values: Vec<f32> =
                    t.to_data().try_to_vec::<f32>().map_err(|e| NetworkError::Tensor(format!("{e:?}")))?;
                buffers.push((format!("{kind}.{path}"), vec![values.len()], f32_le_bytes(&values)));
            }
        }
        let views = buffers
            .iter()
            .map(|(name, shape, bytes)| {
                TensorView::new(Dtype::F32, shape.clone(), bytes)
                    .map(|v| (name.clone(), v))
                    .map_err(|e| NetworkError::Tensor(e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut metadata = HashMap::from([("steps".to_string(), self.steps.to_string())]);
        metadata
            .extend(self.rate_scales.iter().map(|(path, s)| (format!("{SCALE_KEY}{path}"), s.to_string())));
        safetensors::serialize(views, Some(metadata)).map_err(|e| NetworkError::Tensor(e.to_string()))
    }

    /// Restores what [`to_safetensors`](Self::to_safetensors) wrote.
    pub fn from_safetensors(
        settings: AdamWSettings,
        bytes: &[u8],
        device: &Device,
    ) -> Result<Self, NetworkError> {
        let bad = |e: String| NetworkError::Weights(format!("optimizer state: {e}"));
        let (_, metadata) = safetensors::SafeTensors::read_metadata(bytes).map_err(|e| bad(e.to_string()))?;
        let metadata = metadata.metadata().clone().unwrap_or_default();
        let steps =
            metadata.get("steps").and_then(|s| s.parse().ok()).ok_or_else(|| bad("no step count".into()))?;
        let mut rate_scales = BTreeMap::new();
        for (key, value) in &metadata {
            if let Some(path) = key.strip_prefix(SCALE_KEY) {
                let scale =
                    value.parse().map_err(|_| bad(format!("learning-rate scale of {path}: {value}")))?;
                rate_scales.insert(path.to_string(), scale);
            }
        }
        let tensors = safetensors::SafeTensors::deserialize(bytes).map_err(|e| bad(e.to_string()))?;
        let load = |name: &str| -> Result<Tensor<1>, NetworkError> {
            let view = tensors.tensor(name).map_err(|e| bad(e.to_string()))?;
            let values: Vec<f32> =
                view.data().chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
            let n = values.len();
            Ok(Tensor::from_data(TensorData::new(values, [n]), device))
        };
        let mut moments = BTreeMap::new();
        for name in tensors.names() {
            if let Some(path) = name.strip_prefix("first.") {
                let first = load(name)?;
                let second = load(&format!("second.{path}"))?;
                moments.insert(path.to_string(), Moments { first, second });
            }
        }
        Ok(Self { settings, steps, moments, rate_scales })
    }
}

/// Calls `f` with each float parameter of `model`: its path, as the optimizer and the weights
/// files name it (`arae.decoder.0.attention.query.weight`), and its values flattened.
pub fn visit_parameters<M: Module>(model: &M, f: impl FnMut(&str, Tensor<1>)) {
    struct Paths<F> {
        path: Vec<String>,
        f: F,
    }
    impl<F: FnMut(&str, Tensor<1>)> ModuleVisitor for Paths<F> {
        fn enter_module(&mut self, name: &str, _container_type: &str) {
            self.path.push(name.to_string());
        }
        fn exit_module(&mut self, _name: &str, _container_type: &str) {
            self.path.pop();
        }
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let values = param.val();
            let n = values.shape().num_elements();
            (self.f)(&self.path.join("."), values.reshape([n]));
        }
    }
    model.visit(&mut Paths { path: Vec::new(), f });
}

/// The paths of `model`'s float parameters (see [`visit_parameters`]).
pub fn parameter_paths<M: Module>(model: &M) -> BTreeSet<String> {
    let mut paths = BTreeSet::new();
    visit_parameters(model, |path, _| {
        paths.insert(path.to_string());
    });
    paths
}

fn f32_le_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

struct GradientNorm<'a> {
    grads: &'a GradientsParams,
    total: Option<Tensor<1>>,
}

impl ModuleVisitor for GradientNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(param.id) {
            let squares = (g.clone() * g).sum();
            self.total = Some(match self.total.take() {
                Some(t) => t + squares,
                None => squares,
            });
        }
    }
}

struct Update<'a> {
    optimizer: &'a mut AdamW,
    grads: GradientsParams,
    lr: f64,
    scale: f64,
    path: Vec<String>,
}

impl ModuleMapper for Update<'_> {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let Some(grad) = self.grads.remove::<D>(id) else {
            return Param::from_mapped_value(id, tensor, mapper);
        };
        let updated = self.update(tensor.inner(), grad);
        Param::from_mapped_value(id, Tensor::from_inner(updated).require_grad(), mapper)
    }
}

impl Update<'_> {
    fn update<const D: usize>(&mut self, value: Tensor<D>, grad: Tensor<D>) -> Tensor<D> {
        let s = self.optimizer.settings;
        let t = self.optimizer.steps as i32;
        let shape = value.shape();
        let n = shape.num_elements();
        let g = grad.reshape([n]).mul_scalar(self.scale);
        let path = self.path.join(".");
        let lr = self.lr * self.optimizer.rate_scales.get(&path).copied().unwrap_or(1.0);
        let (first, second) = match self.optimizer.moments.remove(&path) {
            Some(m) => (m.first, m.second),
            None => (g.zeros_like(), g.zeros_like()),
        };
        let first = first.mul_scalar(s.beta1) + g.clone().mul_scalar(1.0 - s.beta1);
        let second = second.mul_scalar(s.beta2) + (g.clone() * g).mul_scalar(1.0 - s.beta2);
        let first_hat = first.clone().div_scalar(1.0 - s.beta1.powi(t));
        let second_hat = second.clone().div_scalar(1.0 - s.beta2.powi(t));
        let step = first_hat / (second_hat.sqrt().add_scalar(s.epsilon));
        self.optimizer.moments.insert(path, Moments { first, second });
        let decay = if D >= 2 { 1.0 - lr * s.weight_decay } else { 1.0 };
        let flat = value.reshape([n]);
        (flat.mul_scalar(decay) - step.mul_scalar(lr)).reshape(shape)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};

    #[derive(Module, Debug)]
    struct Pair {
        trained: Linear,
        grown: Linear,
    }

    /// `pair` after one step on the loss sum(trained(x)) + sum(grown(x)).
    fn stepped(pair: Pair, optimizer: &mut AdamW, device: &Device) -> Pair {
        let x = Tensor::<2>::ones([3, 4], device);
        let loss = pair.trained.forward(x.clone()).sum() + pair.grown.forward(x).sum();
        let grads = GradientsParams::from_grads(loss.backward(), &pair);
        optimizer.step(pair, grads, 1e-2, f64::INFINITY).0
    }

    fn weights(linear: &Linear) -> Vec<f32> {
        linear.weight.val().into_data().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn a_scaled_part_moves_by_its_multiple_of_the_step_and_keeps_it_across_a_save() {
        let device = Device::flex().autodiff();
        device.seed(1);
        let pair = Pair {
            trained: LinearConfig::new(4, 2).init(&device),
            grown: LinearConfig::new(4, 2).init(&device),
        };
        let settings = AdamWSettings { beta1: 0.9, beta2: 0.99, epsilon: 1e-8, weight_decay: 0.0 };
        let mut optimizer = AdamW::new(settings);
        let unknown = ["grown.wieght".to_string()];
        assert!(optimizer.scale_learning_rate(&pair, &unknown, 3.0).is_err(), "a misspelt path is refused");
        let grown = ["grown.weight".to_string(), "grown.bias".to_string()];
        optimizer.scale_learning_rate(&pair, &grown, 3.0).unwrap();
        let before = (weights(&pair.trained), weights(&pair.grown));
        let pair = stepped(pair, &mut optimizer, &device);
        let moved = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| x - y).collect::<Vec<f32>>();
        let trained_step = moved(&weights(&pair.trained), &before.0);
        let grown_step = moved(&weights(&pair.grown), &before.1);
        // The first Adam step moves every weight by about the rate (same gradients: x is all ones).
        for (t, g) in trained_step.iter().zip(&grown_step) {
            assert!((t.abs() - 1e-2).abs() < 1e-4, "{t}");
            assert!((g - 3.0 * t).abs() < 1e-5, "{g} vs 3 × {t}");
        }
        // A resumed optimizer scales the same parameters.
        let restored =
            AdamW::from_safetensors(settings, &optimizer.to_safetensors().unwrap(), &device).unwrap();
        assert_eq!(restored.rate_scales(), optimizer.rate_scales());
        assert_eq!(restored.rate_scales().len(), 2);
    }
}
