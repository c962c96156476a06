//! armo-dataset owns armo's data sets: [`build`] makes one from a pile of rigged files (filters
//! with reason codes, model space, labels, the 20:1 split; the paper's OmniRig pipeline), and this
//! module stores many rigged models: Parquet files with one model per row, so
//! a data set is a few large files instead of thousands of small ones, and training reads them
//! column by column.
//!
//! Schema (every list is flattened; `parents` uses −1 for a root; skins hold exactly
//! [`INFLUENCES`] slots per vertex, unused slots joint 0 weight 0):
//!
//! | column | type |
//! |---|---|
//! | `id`, `category`, `source` | utf8 |
//! | `vertices` | list<f32> (x, y, z per vertex) |
//! | `triangles` | list<u32> (3 per triangle) |
//! | `joint_names` | list<utf8> |
//! | `joints` | list<f32> (x, y, z per joint) |
//! | `parents` | list<i32> |
//! | `skin_joints` | list<u16> (4 per vertex) |
//! | `skin_weights` | list<f32> (4 per vertex) |

pub mod build;

use std::path::Path;
use std::sync::Arc;

use armo_core::{Influence, LabelledModel, Mesh, Model, Rig, Skeleton, Skin, Vec3, top_k_of};
use arrow_array::builder::{
    ArrayBuilder, Float32Builder, Int32Builder, ListBuilder, StringBuilder, UInt16Builder, UInt32Builder,
};
use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Int32Type, UInt16Type, UInt32Type};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{ArrowError, DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use thiserror::Error;

/// Skin slots stored per vertex.
pub const INFLUENCES: usize = 4;

#[derive(Debug, Error)]
pub enum DataError {
    #[error(transparent)]
    Io(#[from] armo_io::IoError),
    #[error("{path}: {message}")]
    Format { path: String, message: String },
}

fn schema() -> Arc<Schema> {
    let list = |name: &str, item: DataType| Field::new_list(name, Field::new_list_field(item, true), false);
    Arc::new(Schema::new(vec![
        Field::new("id", DataType::Utf8, false),
        Field::new("category", DataType::Utf8, false),
        Field::new("source", DataType::Utf8, false),
        list("vertices", DataType::Float32),
        list("triangles", DataType::UInt32),
        list("joint_names", DataType::Utf8),
        list("joints", DataType::Float32),
        list("parents", DataType::Int32),
        list("skin_joints", DataType::UInt16),
        list("skin_weights", DataType::Float32),
    ]))
}

fn batch(records: &[LabelledModel]) -> Result<RecordBatch, ArrowError> {
    let mut id = StringBuilder::new();
    let mut category = StringBuilder::new();
    let mut source = StringBuilder::new();
    let mut vertices = ListBuilder::new(Float32Builder::new());
    let mut triangles = ListBuilder::new(UInt32Builder::new());
    let mut names = ListBuilder::new(StringBuilder::new());
    let mut joints = ListBuilder::new(Float32Builder::new());
    let mut parents = ListBuilder::new(Int32Builder::new());
    let mut skin_joints = ListBuilder::new(UInt16Builder::new());
    let mut skin_weights = ListBuilder::new(Float32Builder::new());
    for r in records {
        id.append_value(&r.id);
        category.append_value(&r.category);
        source.append_value(&r.source);
        let mesh = &r.model.mesh;
        vertices.values().append_slice(&mesh.positions.iter().flat_map(|p| p.to_array()).collect::<Vec<_>>());
        vertices.append(true);
        triangles.values().append_slice(&mesh.triangles.iter().flatten().copied().collect::<Vec<_>>());
        triangles.append(true);
        if let Some(rig) = &r.model.rig {
            let s = &rig.skeleton;
            for n in &s.names {
                names.values().append_value(n);
            }
            joints.values().append_slice(&s.positions.iter().flat_map(|p| p.to_array()).collect::<Vec<_>>());
            parents
                .values()
                .append_slice(&s.parents.iter().map(|p| p.map_or(-1, |p| p as i32)).collect::<Vec<_>>());
            for list in &rig.skin.influences {
                let top = top_k_of(list, INFLUENCES);
                for k in 0..INFLUENCES {
                    let inf = top.get(k).copied().unwrap_or(Influence { joint: 0, weight: 0.0 });
                    skin_joints.values().append_value(inf.joint as u16);
                    skin_weights.values().append_value(inf.weight);
                }
            }
        }
        for b in [
            &mut names as &mut dyn ListAppend,
            &mut joints,
            &mut parents,
            &mut skin_joints,
            &mut skin_weights,
        ] {
            b.close_row();
        }
    }
    let columns: Vec<ArrayRef> = vec![
        Arc::new(id.finish()),
        Arc::new(category.finish()),
        Arc::new(source.finish()),
        Arc::new(vertices.finish()),
        Arc::new(triangles.finish()),
        Arc::new(names.finish()),
        Arc::new(joints.finish()),
        Arc::new(parents.finish()),
        Arc::new(skin_joints.finish()),
        Arc::new(skin_weights.finish()),
    ];
    RecordBatch::try_new(schema(), columns)
}

/// Closing a list row, whatever the item type.
trait ListAppend {
    fn close_row(&mut self);
}

impl<T: ArrayBuilder> ListAppend for ListBuilder<T> {
    fn close_row(&mut self) {
        self.append(true);
    }
}

/// Writes `records` to one Parquet file (zstd), `rows_per_group` models per row group,
/// atomically (temporary file, then rename).
pub fn write_parquet(path: &Path, records: &[LabelledModel], rows_per_group: usize) -> Result<(), DataError> {
    let props = WriterProperties::builder().set_compression(Compression::ZSTD(ZstdLevel::default())).build();
    armo_io::write_atomic(path, |w| {
        let mut writer = ArrowWriter::try_new(w, schema(), Some(props)).map_err(std::io::Error::other)?;
        for chunk in records.chunks(rows_per_group.max(1)) {
            let b = batch(chunk).map_err(std::io::Error::other)?;
            writer.write(&b).map_err(std::io::Error::other)?;
        }
        writer.close().map_err(std::io::Error::other)?;
        Ok(())
    })?;
    Ok(())
}

/// Reads every record of a Parquet file written by [`write_parquet`]; each model is validated.
pub fn read_parquet(path: &Path) -> Result<Vec<LabelledModel>, DataError> {
    let fail = |message: String| DataError::Format { path: path.display().to_string(), message };
    let file =
        std::fs::File::open(path).map_err(|e| armo_io::IoError::Io { path: path.to_owned(), source: e })?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .and_then(|b| b.build())
        .map_err(|e| fail(e.to_string()))?;
    let mut out = Vec::new();
    for b in reader {
        let b = b.map_err(|e| fail(e.to_string()))?;
        let column = |name: &str| b.column_by_name(name).ok_or_else(|| fail(format!("no column {name}")));
        let strings = |name: &str| column(name).map(|c| c.as_string::<i32>().clone());
        let (ids, categories, sources) = (strings("id")?, strings("category")?, strings("source")?);
        let lists: Vec<_> =
            ["vertices", "triangles", "joint_names", "joints", "parents", "skin_joints", "skin_weights"]
                .iter()
                .map(|n| column(n).map(|c| c.as_list::<i32>().clone()))
                .collect::<Result<_, _>>()?;
        for row in 0..b.num_rows() {
            let f32s = |k: usize| lists[k].value(row).as_primitive::<Float32Type>().values().to_vec();
            let points =
                |v: Vec<f32>| v.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect::<Vec<_>>();
            let tri = lists[1].value(row).as_primitive::<UInt32Type>().values().to_vec();
            let mesh = Mesh::new(points(f32s(0)), tri.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect());
            let names: Vec<String> =
                lists[2].value(row).as_string::<i32>().iter().map(|s| s.unwrap_or("").to_string()).collect();
            let rig = (!names.is_empty()).then(|| {
                let parents = lists[4].value(row).as_primitive::<Int32Type>().values().to_vec();
                let slots = lists[5].value(row).as_primitive::<UInt16Type>().values().to_vec();
                let weights = f32s(6);
                let influences = slots
                    .chunks_exact(INFLUENCES)
                    .zip(weights.chunks_exact(INFLUENCES))
                    .map(|(j, w)| {
                        j.iter()
                            .zip(w)
                            .filter(|(_, w)| **w > 0.0)
                            .map(|(&joint, &weight)| Influence { joint: joint as u32, weight })
                            .collect()
                    })
                    .collect();
                Rig::new(
                    Skeleton {
                        names,
                        positions: points(f32s(3)),
                        parents: parents.iter().map(|&p| usize::try_from(p).ok()).collect(),
                    },
                    Skin { influences },
                )
            });
            let model = Model { mesh, rig };
            model.validate().map_err(|e| fail(format!("row {row} ({}): {e}", ids.value(row))))?;
            out.push(LabelledModel {
                id: ids.value(row).to_string(),
                category: categories.value(row).to_string(),
                source: sources.value(row).to_string(),
                model,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_models() {
        let tube = armo_testkit::rigged_tube(1.0, 5, 3);
        let bare = Model::unrigged(tube.mesh.clone());
        let records = vec![
            LabelledModel { id: "a".into(), category: "other".into(), source: "test".into(), model: tube },
            LabelledModel { id: "b".into(), category: "plant".into(), source: "test".into(), model: bare },
        ];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("shard.parquet");
        write_parquet(&path, &records, 1).unwrap();
        let back = read_parquet(&path).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!((back[1].id.as_str(), back[1].category.as_str()), ("b", "plant"));
        assert_eq!(back[1].model, records[1].model);
        assert_eq!(back[0].model.mesh, records[0].model.mesh);
        let (a, b) = (records[0].model.rig.as_ref().unwrap(), back[0].model.rig.as_ref().unwrap());
        assert_eq!(a.skeleton, b.skeleton);
        for v in 0..records[0].model.mesh.vertex_count() {
            for j in 0..3 {
                assert_eq!(a.skin.weight(v, j), b.skin.weight(v, j));
            }
        }
        std::fs::write(&path, b"PAR1 not really").unwrap();
        assert!(read_parquet(&path).unwrap_err().to_string().contains("shard.parquet"));
    }
}
