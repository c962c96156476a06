//! Wavefront `.mtl` material libraries, translated once into glTF materials (armo's material
//! model, [`armo_core::Appearance`]): `Kd` and `d` (or `Tr`) → `baseColorFactor`, `map_Kd` →
//! `baseColorTexture`, `map_Bump`/`bump`/`norm` → `normalTexture`, `Ke`/`map_Ke` → emission,
//! `Ns` → roughness (√(2 / (Ns + 2)), the Blinn–Phong to GGX rule of thumb), metallic 0. Libraries
//! and images are read only from the model's folder ([`crate::resource`]), within the file limit.

use std::collections::HashMap;
use std::path::Path;

use armo_core::{Appearance, Image, MeshGroup};
use serde_json::{Value, json};

use crate::limits::Limits;
use crate::resource::read_uri;

/// The materials of a model's libraries, and the textures and images they use.
#[derive(Default)]
pub(crate) struct Library {
    materials: Vec<Value>,
    by_name: HashMap<String, usize>,
    textures: Vec<Value>,
    images: Vec<Image>,
    /// Texture index of each image file already read.
    texture_of_file: HashMap<String, usize>,
}

pub(crate) fn read_libraries(
    names: &[String],
    folder: &Path,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Library {
    let mut library = Library::default();
    for name in names {
        match read_uri(name, Some(folder), limits) {
            Ok(bytes) => library.parse(&String::from_utf8_lossy(&bytes), folder, limits, warnings),
            Err(e) => warnings.push(format!("material library {name:?}: {e}; its materials are grey")),
        }
    }
    library
}

impl Library {
    fn parse(&mut self, text: &str, folder: &Path, limits: &Limits, warnings: &mut Vec<String>) {
        let mut current: Option<usize> = None;
        for line in text.lines() {
            let mut words = line.split_whitespace();
            let Some(key) = words.next() else { continue };
            let rest: Vec<&str> = words.collect();
            let numbers: Vec<f32> = rest.iter().filter_map(|w| w.parse().ok()).collect();
            if key == "newmtl" {
                let name = rest.join(" ");
                let material = json!({
                    "name": name,
                    "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
                });
                self.materials.push(material);
                self.by_name.insert(name, self.materials.len() - 1);
                current = Some(self.materials.len() - 1);
                continue;
            }
            let Some(m) = current else { continue };
            // A map's file is its last word (options such as `-s 1 1 1` come first).
            let file = rest.last().copied();
            match key {
                "Kd" if numbers.len() >= 3 => {
                    for (k, &c) in numbers[..3].iter().enumerate() {
                        self.materials[m]["pbrMetallicRoughness"]["baseColorFactor"][k] =
                            json!(c.clamp(0.0, 1.0));
                    }
                }
                "d" | "Tr" if !numbers.is_empty() => {
                    let alpha = if key == "d" { numbers[0] } else { 1.0 - numbers[0] }.clamp(0.0, 1.0);
                    self.materials[m]["pbrMetallicRoughness"]["baseColorFactor"][3] = json!(alpha);
                    if alpha < 1.0 {
                        self.materials[m]["alphaMode"] = json!("BLEND");
                    }
                }
                "Ns" if !numbers.is_empty() => {
                    let roughness = (2.0 / (numbers[0].max(0.0) + 2.0)).sqrt();
                    self.materials[m]["pbrMetallicRoughness"]["roughnessFactor"] = json!(roughness);
                }
                "Ke" if numbers.len() >= 3 => {
                    let emission: Vec<f32> = numbers[..3].iter().map(|c| c.clamp(0.0, 1.0)).collect();
                    self.materials[m]["emissiveFactor"] = json!(emission);
                }
                "map_Kd" | "map_Bump" | "bump" | "norm" | "map_Ke" => {
                    let Some(file) = file else { continue };
                    let Some(texture) = self.texture(file, folder, limits, warnings) else { continue };
                    match key {
                        "map_Kd" => {
                            self.materials[m]["pbrMetallicRoughness"]["baseColorTexture"] =
                                json!({ "index": texture })
                        }
                        "map_Ke" => self.materials[m]["emissiveTexture"] = json!({ "index": texture }),
                        _ => self.materials[m]["normalTexture"] = json!({ "index": texture }),
                    }
                }
                _ => {}
            }
        }
    }

    /// The texture of image `file` (read once), or `None` with a warning if it cannot be read.
    fn texture(
        &mut self,
        file: &str,
        folder: &Path,
        limits: &Limits,
        warnings: &mut Vec<String>,
    ) -> Option<usize> {
        if let Some(&t) = self.texture_of_file.get(file) {
            return Some(t);
        }
        let bytes = match read_uri(file, Some(folder), limits) {
            Ok(bytes) => bytes,
            Err(e) => {
                warnings.push(format!("texture {file:?}: {e}; left out"));
                return None;
            }
        };
        let Some(mime) = Image::sniff_mime_type(&bytes) else {
            warnings.push(format!("texture {file:?}: not a PNG, JPEG, WebP or KTX2 image; left out"));
            return None;
        };
        self.images.push(Image { name: Some(file.to_owned()), mime_type: mime.to_owned(), bytes });
        self.textures.push(json!({ "source": self.images.len() - 1 }));
        self.texture_of_file.insert(file.to_owned(), self.textures.len() - 1);
        Some(self.textures.len() - 1)
    }

    /// The appearance and the mesh's groups for `runs` (first triangle, `usemtl` name) of a
    /// mesh of `triangles`: triangles before the first run have no material; a name no library
    /// defines gets a plain grey material of that name.
    pub(crate) fn assign(
        mut self,
        runs: &[(usize, String)],
        triangles: usize,
    ) -> (Appearance, Vec<MeshGroup>) {
        let mut groups = Vec::new();
        let first = runs.first().map_or(triangles, |r| r.0);
        if first > 0 {
            groups.push(MeshGroup { triangles: first, material: None });
        }
        for (k, (start, name)) in runs.iter().enumerate() {
            let end = runs.get(k + 1).map_or(triangles, |r| r.0);
            let material = match self.by_name.get(name) {
                Some(&m) => m,
                None => {
                    self.materials.push(json!({ "name": name }));
                    self.by_name.insert(name.clone(), self.materials.len() - 1);
                    self.materials.len() - 1
                }
            };
            if end > *start {
                groups.push(MeshGroup { triangles: end - start, material: Some(material) });
            }
        }
        (Appearance { materials: self.materials, textures: self.textures, images: self.images }, groups)
    }
}
