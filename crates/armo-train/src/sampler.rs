//! Drawing real training models class-balanced by category (the labels of the data set they came
//! from: a manifest's `category` column, or the `category` of `armo dataset build`'s shards). One
//! convention for every network armo trains; the generator's stream balances its categories the
//! same way as [`Balance::Categories`].

use armo_core::LabelledModel;
use rand::RngExt;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

/// How often real models of each category are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Balance {
    /// Every category equally often, whatever its size: a category is drawn uniformly, then a
    /// model of it (armo's default; the shared real set has 3 to 70 models per category).
    #[default]
    Categories,
    /// The paper's (§5.1): every model equally often, but the character categories only at 20%
    /// of their size, as if each epoch took a random fifth of the characters.
    Paper,
}

/// Share of the character categories an epoch takes under [`Balance::Paper`].
const PAPER_CHARACTER_SHARE: f64 = 0.2;

/// Real training models grouped by category, drawn by a [`Balance`].
pub struct RealSampler {
    names: Vec<String>,
    groups: Vec<Vec<LabelledModel>>,
    /// Each category's share of draws.
    shares: Vec<f64>,
    balance: Balance,
}

impl RealSampler {
    /// The rigged models of `real` (others are left out), grouped by category.
    pub fn new(real: Vec<LabelledModel>, balance: Balance) -> Self {
        let mut names: Vec<String> = Vec::new();
        let mut groups: Vec<Vec<LabelledModel>> = Vec::new();
        for model in real.into_iter().filter(|m| m.model.rig.is_some()) {
            match names.iter().position(|n| *n == model.category) {
                Some(i) => groups[i].push(model),
                None => {
                    names.push(model.category.clone());
                    groups.push(vec![model]);
                }
            }
        }
        let weights: Vec<f64> = names
            .iter()
            .zip(&groups)
            .map(|(name, group)| match balance {
                Balance::Categories => 1.0,
                Balance::Paper if name.ends_with("character") => PAPER_CHARACTER_SHARE * group.len() as f64,
                Balance::Paper => group.len() as f64,
            })
            .collect();
        let total: f64 = weights.iter().sum();
        let shares = weights.iter().map(|w| w / total).collect();
        Self { names, groups, shares, balance }
    }

    pub fn is_empty(&self) -> bool {
        self.groups.is_empty()
    }

    /// How many models there are.
    pub fn len(&self) -> usize {
        self.groups.iter().map(Vec::len).sum()
    }

    /// A model: its category by the balance, then one of that category uniformly.
    ///
    /// # Panics
    /// When there are no models ([`Self::is_empty`]).
    pub fn draw(&self, rng: &mut StdRng) -> &LabelledModel {
        let group = match self.balance {
            // Two uniform draws: the runs before `Balance` existed drew exactly these.
            Balance::Categories => &self.groups[rng.random_range(0..self.groups.len())],
            Balance::Paper => {
                let mut u: f64 = rng.random();
                let mut pick = self.groups.len() - 1;
                for (i, share) in self.shares.iter().enumerate() {
                    if u < *share {
                        pick = i;
                        break;
                    }
                    u -= share;
                }
                &self.groups[pick]
            }
        };
        &group[rng.random_range(0..group.len())]
    }

    /// Each category, its model count and its share of draws, for the training log.
    pub fn summary(&self) -> String {
        let parts: Vec<String> = self
            .names
            .iter()
            .zip(&self.groups)
            .zip(&self.shares)
            .map(|((name, group), share)| format!("{name} {} ({:.0}%)", group.len(), 100.0 * share))
            .collect();
        parts.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn models(counts: &[(&str, usize)]) -> Vec<LabelledModel> {
        let mut out = Vec::new();
        for &(category, n) in counts {
            for k in 0..n {
                out.push(LabelledModel {
                    id: format!("{category}{k}"),
                    category: category.into(),
                    source: String::new(),
                    model: armo_testkit::rigged_tube(1.0, 4, 2),
                });
            }
        }
        out
    }

    fn draw_shares(sampler: &RealSampler, draws: usize) -> std::collections::HashMap<String, f64> {
        let mut rng = StdRng::seed_from_u64(1);
        let mut counts = std::collections::HashMap::new();
        for _ in 0..draws {
            *counts.entry(sampler.draw(&mut rng).category.clone()).or_insert(0.0) += 1.0 / draws as f64;
        }
        counts
    }

    #[test]
    fn categories_are_drawn_equally_or_as_the_paper_does() {
        let real = models(&[("complex_character", 80), ("animal", 10), ("plant", 10)]);
        let even = draw_shares(&RealSampler::new(real.clone(), Balance::Categories), 30_000);
        for c in ["complex_character", "animal", "plant"] {
            assert!((even[c] - 1.0 / 3.0).abs() < 0.02, "{c}: {even:?}");
        }
        // Paper: characters weigh 0.2 · 80 = 16 against 10 and 10.
        let paper = RealSampler::new(real, Balance::Paper);
        let shares = draw_shares(&paper, 30_000);
        assert!((shares["complex_character"] - 16.0 / 36.0).abs() < 0.02, "{shares:?}");
        assert!((shares["animal"] - 10.0 / 36.0).abs() < 0.02, "{shares:?}");
        assert_eq!(paper.len(), 100);
        assert!(paper.summary().starts_with("complex_character 80 (44%)"), "{}", paper.summary());
    }

    #[test]
    fn models_without_a_rig_are_left_out() {
        let mut real = models(&[("animal", 2)]);
        real[0].model.rig = None;
        let sampler = RealSampler::new(real, Balance::Categories);
        assert_eq!(sampler.len(), 1);
        assert!(RealSampler::new(Vec::new(), Balance::Paper).is_empty());
    }
}
