//! Paired comparison of two evaluations of the same models: is B better than A, or is the gap
//! within what the choice of models and seeds moves? Each model's figure is first averaged over
//! its rows (seeds, poses: those are not independent draws), then the per-model differences give
//! a mean and its standard error.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::{Row, SkeletonMetrics};

/// The id of the row of `model` in pose `pose` (0: the rest pose).
pub fn posed_id(model: &str, pose: usize) -> String {
    if pose == 0 { model.to_string() } else { format!("{model} pose {pose}") }
}

/// The id of `row_id` evaluated with seed `seed` (an evaluation over several seeds).
pub fn seeded_id(row_id: &str, seed: u64) -> String {
    format!("{row_id} seed {seed}")
}

/// The model a row measured: its id without what [`seeded_id`] and [`posed_id`] add.
pub fn model_id(row_id: &str) -> &str {
    let strip = |id: &'static str, s: &str| -> Option<usize> {
        let (head, tail) = s.rsplit_once(id)?;
        tail.parse::<u64>().ok().map(|_| head.len())
    };
    let mut id = row_id;
    if let Some(end) = strip(" seed ", id) {
        id = &id[..end];
    }
    if let Some(end) = strip(" pose ", id) {
        id = &id[..end];
    }
    id
}

/// A figure a comparison reports: its name, how to read it (in %) from the metrics, and which
/// way is better.
pub struct Figure {
    pub name: &'static str,
    pub read: fn(&SkeletonMetrics) -> f64,
    pub lower_is_better: bool,
}

const fn figure(name: &'static str, read: fn(&SkeletonMetrics) -> f64, lower_is_better: bool) -> Figure {
    Figure { name, read, lower_is_better }
}

/// The headline figures of the paper's Table 1.
pub const COMPARED: [Figure; 6] = [
    figure("IoU", |m| 100.0 * m.iou, false),
    figure("Prec.", |m| 100.0 * m.precision, false),
    figure("Rec.", |m| 100.0 * m.recall, false),
    figure("CD-J2J", |m| 100.0 * m.cd_j2j, true),
    figure("CD-J2B", |m| 100.0 * m.cd_j2b, true),
    figure("CD-B2B", |m| 100.0 * m.cd_b2b, true),
];

/// One figure of a [`Comparison`].
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    pub name: &'static str,
    /// Means over the paired models.
    pub a: f64,
    pub b: f64,
    /// Standard error of the mean of the per-model differences `b − a` (0 with one model).
    pub standard_error: f64,
    /// Models on which B is better (higher, or lower where lower is better); ties count for neither.
    pub b_better: usize,
    pub lower_is_better: bool,
}

impl Difference {
    pub fn mean(&self) -> f64 {
        self.b - self.a
    }

    /// Whether the gap is more than twice its standard error.
    pub fn is_clear(&self) -> bool {
        self.mean().abs() > 2.0 * self.standard_error && self.standard_error > 0.0
    }
}

/// Two evaluations compared model by model.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Models with skeleton figures on both sides.
    pub models: usize,
    /// Models only one side measured (absent from the other, or every row of theirs failed).
    pub unpaired: Vec<String>,
    /// Rows without skeleton figures (failures) in A and in B: left out of the means, so a
    /// comparison never hides them.
    pub failed_rows: (usize, usize),
    pub figures: Vec<Difference>,
}

/// Each model's skeleton figures, one per measured row (none where every row failed).
fn per_model(rows: &[Row]) -> BTreeMap<&str, Vec<SkeletonMetrics>> {
    let mut models: BTreeMap<&str, Vec<SkeletonMetrics>> = BTreeMap::new();
    for row in rows {
        let entry = models.entry(model_id(&row.id)).or_default();
        entry.extend(row.skeleton);
    }
    models
}

/// Compares B with A on the models both measured.
pub fn compare(a: &[Row], b: &[Row]) -> Comparison {
    let failed = |rows: &[Row]| rows.iter().filter(|r| r.skeleton.is_none()).count();
    let failed_rows = (failed(a), failed(b));
    let (a, b) = (per_model(a), per_model(b));
    let measured =
        |side: &BTreeMap<&str, Vec<SkeletonMetrics>>, id: &str| side.get(id).is_some_and(|r| !r.is_empty());
    let mut paired = Vec::new();
    let mut unpaired = Vec::new();
    for id in a.keys().chain(b.keys().filter(|id| !a.contains_key(*id))) {
        if measured(&a, id) && measured(&b, id) {
            paired.push(*id);
        } else {
            unpaired.push(id.to_string());
        }
    }
    let mean = |rows: &[SkeletonMetrics], read: fn(&SkeletonMetrics) -> f64| {
        rows.iter().map(read).sum::<f64>() / rows.len() as f64
    };
    let n = paired.len();
    let figures = COMPARED
        .iter()
        .map(|&Figure { name, read, lower_is_better }| {
            let pairs: Vec<(f64, f64)> =
                paired.iter().map(|id| (mean(&a[id], read), mean(&b[id], read))).collect();
            let mean_of = |f: &dyn Fn(&(f64, f64)) -> f64| pairs.iter().map(f).sum::<f64>() / n.max(1) as f64;
            let gap = mean_of(&|p| p.1 - p.0);
            let variance = if n > 1 {
                pairs.iter().map(|p| (p.1 - p.0 - gap).powi(2)).sum::<f64>() / (n - 1) as f64
            } else {
                0.0
            };
            let b_better =
                pairs.iter().filter(|p| if lower_is_better { p.1 < p.0 } else { p.1 > p.0 }).count();
            Difference {
                name,
                a: mean_of(&|p| p.0),
                b: mean_of(&|p| p.1),
                standard_error: (variance / n.max(1) as f64).sqrt(),
                b_better,
                lower_is_better,
            }
        })
        .collect();
    Comparison { models: n, unpaired, failed_rows, figures }
}

impl Comparison {
    /// The comparison as a Markdown table.
    pub fn markdown(&self) -> String {
        let mut s = String::from(
            "| figure | A | B | B − A | s.e. | B better on | clear (> 2 s.e.) |\n|---|---|---|---|---|---|---|\n",
        );
        for f in &self.figures {
            let verdict = match (f.is_clear(), (f.mean() < 0.0) == f.lower_is_better) {
                (false, _) => "no",
                (true, true) => "yes, B better",
                (true, false) => "yes, A better",
            };
            let _ = writeln!(
                s,
                "| {} | {:.2} | {:.2} | {:+.2} | {:.2} | {}/{} | {verdict} |",
                f.name,
                f.a,
                f.b,
                f.mean(),
                f.standard_error,
                f.b_better,
                self.models
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(id: &str, iou: f64) -> Row {
        Row {
            id: id.into(),
            category: "animal".into(),
            skeleton: Some(SkeletonMetrics { iou, cd_j2j: 1.0 - iou, ..SkeletonMetrics::default() }),
            skin: None,
            error: None,
        }
    }

    #[test]
    fn model_ids_lose_the_seed_and_pose_an_evaluation_adds() {
        assert_eq!(model_id(&seeded_id(&posed_id("a/horse", 3), 11)), "a/horse");
        assert_eq!(model_id(&seeded_id("a/horse", 0)), "a/horse");
        assert_eq!(model_id(&posed_id("a/horse", 0)), "a/horse");
        assert_eq!(model_id("a/horse pose x"), "a/horse pose x", "only a number is a pose");
    }

    #[test]
    fn rows_of_a_model_are_averaged_before_the_models_are_paired() {
        // Model x: A 0.2 (two seeds 0.1, 0.3), B 0.4. Model y: A 0.5, B 0.5. Model z: only in A.
        let a = [row("x seed 0", 0.1), row("x seed 1", 0.3), row("y", 0.5), row("z", 0.9)];
        let b = [row("x seed 0", 0.4), row("y", 0.5)];
        let mut b = b.to_vec();
        b.push(Row { skeleton: None, error: Some("no skeleton".into()), ..row("y seed 1", 0.0) });
        let c = compare(&a, &b);
        assert_eq!(c.models, 2);
        assert_eq!(c.unpaired, vec!["z".to_string()]);
        assert_eq!(c.failed_rows, (0, 1), "a failure is counted, not averaged in");
        let iou = &c.figures[0];
        assert!((iou.a - 35.0).abs() < 1e-9 && (iou.b - 45.0).abs() < 1e-9);
        // Differences 20 and 0: mean 10, sample sd √200, s.e. √200 / √2 = 10.
        assert!((iou.mean() - 10.0).abs() < 1e-9);
        assert!((iou.standard_error - 10.0).abs() < 1e-9);
        assert_eq!(iou.b_better, 1);
        assert!(!iou.is_clear());
        // CD-J2J fell where IoU rose: lower is better, so B is better on the same model.
        assert_eq!(c.figures[3].b_better, 1);
        assert!(
            c.markdown().contains("| IoU | 35.00 | 45.00 | +10.00 | 10.00 | 1/2 | no |"),
            "{}",
            c.markdown()
        );
    }

    #[test]
    fn a_consistent_gap_is_clear() {
        let a: Vec<Row> = (0..5).map(|k| row(&format!("m{k}"), 0.1 * k as f64)).collect();
        let b: Vec<Row> =
            (0..5).map(|k| row(&format!("m{k}"), 0.1 * k as f64 + 0.05 + 0.001 * k as f64)).collect();
        let c = compare(&a, &b);
        assert!(c.figures[0].is_clear());
        assert!(c.markdown().contains("yes, B better"));
        let c = compare(&b, &a);
        assert!(c.markdown().contains("yes, A better"));
    }
}
