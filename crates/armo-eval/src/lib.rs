//! armo-eval owns how armo measures rigs, exactly as docs/protocol §2–3 fix it so numbers compare with
//! RigNet, MagicArticulate, UniRig and ARMO: [`skeleton_metrics`] (IoU, precision, recall with
//! RigNet's ray-cast tolerance and the fixed 0.05 variant; CD-J2J/J2B/B2B; the joint counts of both sides), [`skin_metrics`]
//! (L1, influence precision/recall, LBS deformation error) and [`Table`], which averages them per
//! category with failures counted apart; [`compare`] pairs two evaluations model by model.

mod compare;
mod skeleton;
mod skin;
mod table;

pub use compare::{Comparison, Difference, compare, model_id, posed_id, seeded_id};
pub use skeleton::{
    JointGraph, SkeletonMetrics, bone_samples, joint_chamfer, merge_close_joints, skeleton_metrics,
    tolerances,
};
pub use skin::{SkinMetrics, random_pose, skin_metrics};
pub use table::{CategoryMetrics, Row, Table};
