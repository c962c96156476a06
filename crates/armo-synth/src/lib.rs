//! armo-synth owns the procedural generator of rigged shapes (the stand-in for the paper's
//! unpublished OmniRig data). A [`Category`] builder lays out a skeleton with random proportions
//! and rest pose and dresses each bone in primitives (tapered capsules, ellipsoids, rounded
//! boxes); the primitives are blended into one smooth implicit surface (a soft minimum of their
//! signed distances) and meshed by surface nets. Skin weights come from the same blend: a
//! vertex's weight for a joint is that joint's share of the soft minimum, so they are smooth
//! across joints, exact for the shape, and deform it the way it was built.
//!
//! Three styles dress the same blueprint ([`Style`]): smooth (above), low-poly box-built (one
//! flat-shaded prism per part, skinned rigidly) and faceted (the smooth surface simplified to a
//! few hundred triangles, flat-shaded). [`RigDensity::Sparse`] thins the builders' rigs to the
//! joint counts real rigs have, now and then with a helper joint that moves nothing.
//!
//! [`generate`] makes one sample from (category, seed); [`SampleStream`] streams samples with
//! categories balanced, for training without touching disk.

mod blueprint;
mod categories;
mod faceted;
mod lowpoly;
mod mesher;
mod sparse;

use armo_core::{LabelledModel, Model, Rig};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

pub use blueprint::{Blueprint, Part, Shape};

/// The paper's eight categories (docs/protocol §6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Category {
    ComplexCharacter,
    SimpleCharacter,
    Animal,
    Marine,
    Bird,
    Insect,
    Plant,
    Other,
}

impl Category {
    pub const ALL: [Category; 8] = [
        Category::ComplexCharacter,
        Category::SimpleCharacter,
        Category::Animal,
        Category::Marine,
        Category::Bird,
        Category::Insect,
        Category::Plant,
        Category::Other,
    ];

    /// The manifest name (`complex_character`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Category::ComplexCharacter => "complex_character",
            Category::SimpleCharacter => "simple_character",
            Category::Animal => "animal",
            Category::Marine => "marine",
            Category::Bird => "bird",
            Category::Insect => "insect",
            Category::Plant => "plant",
            Category::Other => "other",
        }
    }

    pub fn parse(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.as_str() == name)
    }
}

/// How a blueprint is turned into a mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Style {
    /// One smooth, welded organic surface blended from the parts, with blended weights.
    Smooth,
    /// Game-style box-built parts: one flat-shaded prism per part, unwelded, skinned rigidly.
    Lowpoly,
    /// The smooth surface simplified to [`SynthConfig::faceted_triangles`], flat-shaded with
    /// split vertices, its blended weights carried over.
    Faceted,
    /// Each sample one of the three, drawn by [`SynthConfig::mix`].
    Mix,
}

impl Style {
    pub const ALL: [Style; 4] = [Style::Smooth, Style::Lowpoly, Style::Faceted, Style::Mix];

    pub fn as_str(self) -> &'static str {
        match self {
            Style::Smooth => "smooth",
            Style::Lowpoly => "lowpoly",
            Style::Faceted => "faceted",
            Style::Mix => "mix",
        }
    }

    pub fn parse(name: &str) -> Option<Style> {
        Style::ALL.into_iter().find(|s| s.as_str() == name)
    }
}

/// How likely each concrete style is in a [`Style::Mix`] (need not sum to 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StyleWeights {
    pub smooth: f64,
    pub lowpoly: f64,
    pub faceted: f64,
}

impl StyleWeights {
    /// Low-poly with probability `share`, else smooth: the mix of runs before faceted existed.
    pub fn two_way(lowpoly_share: f64) -> Self {
        Self { smooth: 1.0 - lowpoly_share, lowpoly: lowpoly_share, faceted: 0.0 }
    }

    /// The default mix of `category`, chosen so that each category's median triangle count is
    /// near the real rigged models' (docs/RESULTS.md, "Generator styles"): real complex characters
    /// are mid-poly meshes, most other real models box-built game assets of a few hundred.
    pub fn default_for(category: Category) -> Self {
        let (smooth, lowpoly, faceted) = match category {
            Category::ComplexCharacter => (0.6, 0.1, 0.3),
            Category::Other | Category::Plant => (0.15, 0.45, 0.4),
            _ => (0.1, 0.6, 0.3),
        };
        Self { smooth, lowpoly, faceted }
    }

    /// Whether these weights can draw a style: finite, non-negative, not all zero.
    pub fn is_valid(&self) -> bool {
        let w = [self.smooth, self.lowpoly, self.faceted];
        w.iter().all(|w| w.is_finite() && *w >= 0.0) && w.iter().sum::<f64>() > 0.0
    }

    fn draw(&self, rng: &mut StdRng) -> Style {
        let total = self.smooth + self.lowpoly + self.faceted;
        let x = rng.random_range(0.0..total);
        if x < self.smooth {
            Style::Smooth
        } else if x < self.smooth + self.lowpoly {
            Style::Lowpoly
        } else {
            Style::Faceted
        }
    }
}

/// Which weights a [`Style::Mix`] draws by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StyleMix {
    /// [`StyleWeights::default_for`] the sample's category.
    PerCategory,
    /// The same weights for every category.
    Same(StyleWeights),
}

/// How many joints a generated rig has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RigDensity {
    /// The builders' full rigs (fingers, multi-joint legs and tails), a random 0–30% of minor
    /// joints dropped: the rigs of every run before sparse rigs existed.
    Dense,
    /// Thinned to a joint count drawn around the real rigs' median of the category, the joints
    /// that move the least volume dropped first (so legs keep their hip, tails shorten, fingers
    /// go), and one rig in ten gets a helper joint that moves nothing, as real rigs have.
    Sparse,
}

impl RigDensity {
    pub const ALL: [RigDensity; 2] = [RigDensity::Dense, RigDensity::Sparse];

    pub fn as_str(self) -> &'static str {
        match self {
            RigDensity::Dense => "dense",
            RigDensity::Sparse => "sparse",
        }
    }

    pub fn parse(name: &str) -> Option<RigDensity> {
        RigDensity::ALL.into_iter().find(|d| d.as_str() == name)
    }
}

/// Generator settings.
#[derive(Clone, Debug)]
pub struct SynthConfig {
    /// Surface-nets cells along the longest side are drawn from this range (sets the triangle
    /// count of smooth shapes: about 1k to 40k).
    pub resolution: (usize, usize),
    /// Joints are capped here (docs/protocol §4: at most 100).
    pub max_joints: usize,
    pub style: Style,
    /// With [`Style::Mix`], how the style is drawn.
    pub mix: StyleMix,
    pub rigs: RigDensity,
    /// Faceted shapes have a triangle count drawn log-uniformly from this range.
    pub faceted_triangles: (usize, usize),
}

impl Default for SynthConfig {
    /// The data that looks most like real rigged models: every style mixed per category, sparse
    /// rigs. Runs made before these existed name the old settings in their configs
    /// ([`SynthConfig::dense_smooth`]).
    fn default() -> Self {
        Self {
            resolution: (44, 100),
            max_joints: 100,
            style: Style::Mix,
            mix: StyleMix::PerCategory,
            rigs: RigDensity::Sparse,
            faceted_triangles: (200, 3000),
        }
    }
}

impl SynthConfig {
    /// Smooth shapes with the builders' dense rigs: the generator before issue #14.
    pub fn dense_smooth() -> Self {
        Self { style: Style::Smooth, rigs: RigDensity::Dense, ..Self::default() }
    }
}

/// One generated model.
#[derive(Clone, Debug)]
pub struct Sample {
    pub id: String,
    pub category: Category,
    /// What the builder made (e.g. "octopus", "tree").
    pub kind: &'static str,
    /// How it was meshed: never [`Style::Mix`].
    pub style: Style,
    pub model: Model,
}

impl Sample {
    /// The sample as a labelled model (category by name, source "armo-synth KIND").
    pub fn labelled(self) -> LabelledModel {
        LabelledModel {
            id: self.id,
            category: self.category.as_str().to_string(),
            source: format!("armo-synth {} ({})", self.kind, self.style.as_str()),
            model: self.model,
        }
    }
}

/// The sample of `category` for `seed`: the same inputs always give the same sample.
pub fn generate(category: Category, seed: u64, config: &SynthConfig) -> Sample {
    let mut rng = sample_rng(category, seed);
    let (kind, blueprint) = categories::build(category, &mut rng, config);
    // Drawn after the builder, so a sample's skeleton does not depend on its style.
    let style = match (config.style, config.mix) {
        (Style::Mix, StyleMix::PerCategory) => StyleWeights::default_for(category).draw(&mut rng),
        (Style::Mix, StyleMix::Same(weights)) => weights.draw(&mut rng),
        (style, _) => style,
    };
    let (mesh, skin) = match style {
        Style::Lowpoly => lowpoly::mesh(&blueprint, &mut rng, config.rigs == RigDensity::Sparse),
        Style::Faceted => {
            let (smooth, skin) = mesher::mesh(&blueprint, &mut rng, config);
            faceted::simplify(&smooth, &skin, config.faceted_triangles, &mut rng)
        }
        Style::Smooth | Style::Mix => mesher::mesh(&blueprint, &mut rng, config),
    };
    let skeleton = blueprint.skeleton();
    Sample {
        id: format!("{}_{seed:06}", category.as_str()),
        category,
        kind,
        style,
        model: Model { mesh, rig: Some(Rig::new(skeleton, skin)) },
    }
}

/// A generated skeleton without its mesh.
#[derive(Clone, Debug)]
pub struct SkeletonSample {
    pub category: Category,
    pub kind: &'static str,
    pub skeleton: armo_core::Skeleton,
    /// Bounds of the shape's primitives: the mesh's bounding box up to surface-net cell size.
    pub bounds: (glam::Vec3, glam::Vec3),
}

/// The skeleton [`generate`] makes for the same inputs (the builder draws first, the mesher
/// after), without meshing: thousands a second, for training the skeleton auto-encoder.
pub fn generate_skeleton(category: Category, seed: u64, config: &SynthConfig) -> SkeletonSample {
    let mut rng = sample_rng(category, seed);
    let (kind, blueprint) = categories::build(category, &mut rng, config);
    let bounds = mesher::union_bounds(&blueprint.parts.iter().collect::<Vec<_>>());
    SkeletonSample { category, kind, skeleton: blueprint.skeleton(), bounds }
}

fn sample_rng(category: Category, seed: u64) -> StdRng {
    // Mix the category in, so seed 0 of two categories are unrelated draws.
    StdRng::seed_from_u64(seed ^ (category as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// An endless stream of samples, cycling through `categories` (class-balanced), seeds counting
/// up from `first_seed`.
/// The category and seed of sample `index` of a class-balanced stream over `categories`: they
/// take turns, and each category's seeds count 0, 1, 2, … The one convention of [`SampleStream`]
/// and `armo synth`, so the same first index gives the same samples in both.
pub fn stream_position(categories: &[Category], index: u64) -> (Category, u64) {
    let n = categories.len() as u64;
    (categories[(index % n) as usize], index / n)
}

pub struct SampleStream {
    categories: Vec<Category>,
    next: u64,
    config: SynthConfig,
}

impl SampleStream {
    pub fn new(categories: Vec<Category>, first_seed: u64, config: SynthConfig) -> Self {
        assert!(!categories.is_empty(), "at least one category");
        Self { categories, next: first_seed, config }
    }
}

impl Iterator for SampleStream {
    type Item = Sample;

    fn next(&mut self) -> Option<Sample> {
        let (category, seed) = stream_position(&self.categories, self.next);
        self.next += 1;
        Some(generate(category, seed, &self.config))
    }
}
