use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::{SkeletonMetrics, SkinMetrics};

/// One model's outcome: metrics, or `None` when the method produced nothing for it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    pub id: String,
    pub category: String,
    pub skeleton: Option<SkeletonMetrics>,
    pub skin: Option<SkinMetrics>,
    /// Why the model failed, when it did.
    pub error: Option<String>,
}

/// Per-category and overall means (docs/protocol §2.6: a plain mean over models; failures are counted in
/// their own column, never averaged in or dropped silently).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Table {
    pub rows: Vec<Row>,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct CategoryMetrics {
    pub category: String,
    pub models: usize,
    pub failed: usize,
    pub skeleton: Option<SkeletonMetrics>,
    pub skin: Option<SkinMetrics>,
}

fn mean<T: Copy>(items: &[T], fields: impl Fn(&T) -> Vec<f64>, build: impl Fn(&[f64]) -> T) -> Option<T> {
    let first = items.first()?;
    let mut sums = vec![0.0; fields(first).len()];
    for item in items {
        for (s, v) in sums.iter_mut().zip(fields(item)) {
            *s += v;
        }
    }
    let means: Vec<f64> = sums.iter().map(|s| s / items.len() as f64).collect();
    Some(build(&means))
}

fn skeleton_fields(m: &SkeletonMetrics) -> Vec<f64> {
    vec![
        m.iou,
        m.precision,
        m.recall,
        m.iou_fixed,
        m.precision_fixed,
        m.recall_fixed,
        m.cd_j2j,
        m.cd_j2b,
        m.cd_b2b,
        m.joints,
        m.gt_joints,
    ]
}

fn skin_fields(m: &SkinMetrics) -> Vec<f64> {
    vec![m.l1, m.precision, m.recall, m.deformation, m.unweighted]
}

impl Table {
    pub fn summaries(&self) -> Vec<CategoryMetrics> {
        let mut by_category: BTreeMap<&str, Vec<&Row>> = BTreeMap::new();
        for row in &self.rows {
            by_category.entry(&row.category).or_default().push(row);
        }
        let mut out: Vec<CategoryMetrics> =
            by_category.into_iter().map(|(c, rows)| aggregate(c, &rows)).collect();
        let all: Vec<&Row> = self.rows.iter().collect();
        out.push(aggregate("overall", &all));
        out
    }

    /// The paper's Table 1 layout (IoU, Prec., Rec., CD-J2J, CD-J2B, CD-B2B in %), as Markdown,
    /// plus the fixed-tolerance columns and the mean joint counts of prediction and ground truth.
    pub fn skeleton_markdown(&self) -> String {
        let mut s = String::from(
            "| category | ok / all | failed | IoU | Prec. | Rec. | CD-J2J | CD-J2B | CD-B2B | IoU@0.05 | Prec.@0.05 | Rec.@0.05 | joints | GT joints |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for sum in self.summaries() {
            let _ = write!(
                s,
                "| {} | {}/{} | {} |",
                sum.category,
                sum.models - sum.failed,
                sum.models,
                sum.failed
            );
            match sum.skeleton {
                Some(m) => {
                    let f = skeleton_fields(&m);
                    for i in [0, 1, 2, 6, 7, 8, 3, 4, 5] {
                        let _ = write!(s, " {:.2} |", 100.0 * f[i]);
                    }
                    let _ = write!(s, " {:.1} | {:.1} |", m.joints, m.gt_joints);
                }
                None => s.push_str(" – | – | – | – | – | – | – | – | – | – | – |"),
            }
            s.push('\n');
        }
        s
    }

    /// docs/protocol §3 figures per category, as Markdown.
    pub fn skin_markdown(&self) -> String {
        let mut s = String::from(
            "| category | ok / all | L1 | infl. prec. % | infl. rec. % | deform % | unweighted % |\n|---|---|---|---|---|---|---|\n",
        );
        for sum in self.summaries() {
            let _ = write!(s, "| {} | {}/{} |", sum.category, sum.models - sum.failed, sum.models);
            match sum.skin {
                Some(m) => {
                    let _ = write!(
                        s,
                        " {:.3} | {:.1} | {:.1} | {:.2} | {:.1} |",
                        m.l1,
                        100.0 * m.precision,
                        100.0 * m.recall,
                        100.0 * m.deformation,
                        100.0 * m.unweighted
                    );
                }
                None => s.push_str(" – | – | – | – | – |"),
            }
            s.push('\n');
        }
        s
    }
}

fn aggregate(category: &str, rows: &[&Row]) -> CategoryMetrics {
    let skeletons: Vec<SkeletonMetrics> = rows.iter().filter_map(|r| r.skeleton).collect();
    let skins: Vec<SkinMetrics> = rows.iter().filter_map(|r| r.skin).collect();
    CategoryMetrics {
        category: category.to_string(),
        models: rows.len(),
        failed: rows.iter().filter(|r| r.error.is_some()).count(),
        skeleton: mean(&skeletons, skeleton_fields, |m| SkeletonMetrics {
            iou: m[0],
            precision: m[1],
            recall: m[2],
            iou_fixed: m[3],
            precision_fixed: m[4],
            recall_fixed: m[5],
            cd_j2j: m[6],
            cd_j2b: m[7],
            cd_b2b: m[8],
            joints: m[9],
            gt_joints: m[10],
        }),
        skin: mean(&skins, skin_fields, |m| SkinMetrics {
            l1: m[0],
            precision: m[1],
            recall: m[2],
            deformation: m[3],
            unweighted: m[4],
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(category: &str, skeleton: Option<SkeletonMetrics>) -> Row {
        let error = skeleton.is_none().then(|| "no output".to_string());
        Row { id: category.into(), category: category.into(), skeleton, skin: None, error }
    }

    #[test]
    fn every_markdown_row_has_the_header_columns_and_counts_are_means() {
        let metrics = |joints| SkeletonMetrics { joints, gt_joints: 10.0, ..SkeletonMetrics::default() };
        let table = Table {
            rows: vec![row("bird", Some(metrics(8.0))), row("bird", Some(metrics(12.0))), row("plant", None)],
        };
        let markdown = table.skeleton_markdown();
        let lines: Vec<&str> = markdown.lines().collect();
        let columns = |line: &str| line.matches('|').count();
        assert!(lines.iter().all(|l| columns(l) == columns(lines[0])), "{markdown}");
        let bird = table.summaries().into_iter().find(|s| s.category == "bird").unwrap().skeleton.unwrap();
        assert_eq!((bird.joints, bird.gt_joints), (10.0, 10.0));
        assert!(
            lines.iter().any(|l| l.starts_with("| bird |") && l.ends_with("| 10.0 | 10.0 |")),
            "{markdown}"
        );
    }
}
