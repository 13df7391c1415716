//! Saving and loading models: JSON for people, MessagePack for speed.
//!
//! Only the defining data is stored (name, density, hull vertices, joints, landmarks); masses,
//! volumes, centroids and faces are recomputed and the model re-checked on every load, so a file
//! edited by hand cannot smuggle in a bad model.

use crate::{Error, HandModel, JointSpec, Landmarks, Result};
use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The on-disk form of a [`HandModel`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ModelFile {
    /// Format tag, always `"handpose-model"`.
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// The model's name.
    pub name: String,
    /// Density (g/mm³).
    pub density: f32,
    /// Hull vertices per bone (mm, bone frames), in label order.
    pub hulls: Vec<Vec<Point3<f32>>>,
    /// The joints.
    pub joints: Vec<JointSpec>,
    /// The landmarks.
    pub landmarks: Landmarks,
}

const FORMAT: &str = "handpose-model";
const VERSION: u32 = 1;

impl From<&HandModel> for ModelFile {
    fn from(m: &HandModel) -> ModelFile {
        ModelFile {
            format: FORMAT.into(),
            version: VERSION,
            name: m.name.clone(),
            density: m.density,
            // Only surface vertices: inner ones (Intel's cages have some) change nothing about
            // the body, and a file must hold a convex shape to load.
            hulls: m
                .bones
                .iter()
                .map(|b| {
                    let inner: Vec<usize> = b.inner_vertices().map(|(i, _)| i).collect();
                    b.hull
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| !inner.contains(i))
                        .map(|(_, p)| *p)
                        .collect()
                })
                .collect(),
            joints: m.joints.clone(),
            landmarks: m.landmarks.clone(),
        }
    }
}

impl ModelFile {
    /// Checks the tag and version and builds the model.
    pub fn into_model(self, path: &Path) -> Result<HandModel> {
        if self.format != FORMAT {
            return Err(Error::format(
                path,
                format!("format is {:?}, expected {FORMAT:?}", self.format),
            ));
        }
        if self.version != VERSION {
            return Err(Error::format(
                path,
                format!(
                    "version {} is not supported (expected {VERSION})",
                    self.version
                ),
            ));
        }
        let model = HandModel::new(
            self.name,
            self.hulls,
            self.joints,
            self.landmarks,
            self.density,
        )?;
        model.check_convex()?;
        Ok(model)
    }
}

impl Serialize for HandModel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        ModelFile::from(self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for HandModel {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        ModelFile::deserialize(d)?
            .into_model(Path::new("<serde>"))
            .map_err(serde::de::Error::custom)
    }
}

impl HandModel {
    /// The model as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&ModelFile::from(self)).expect("a model serialises")
    }

    /// A model from JSON text (`path` only names the source in errors).
    pub fn from_json(text: &str, path: &Path) -> Result<HandModel> {
        let file: ModelFile = serde_json::from_str(text)
            .map_err(|e| Error::format(path, format!("line {}: {e}", e.line())))?;
        file.into_model(path).map_err(|e| e.in_file(path))
    }

    /// The model as MessagePack bytes.
    pub fn to_msgpack(&self) -> Vec<u8> {
        rmp_serde::to_vec_named(&ModelFile::from(self)).expect("a model serialises")
    }

    /// A model from MessagePack bytes (`path` only names the source in errors).
    pub fn from_msgpack(bytes: &[u8], path: &Path) -> Result<HandModel> {
        let file: ModelFile = rmp_serde::from_slice(bytes).map_err(|e| {
            Error::format(
                path,
                format!(
                    "not a MessagePack model: {e} (decoding stops at byte {})",
                    failing_offset(bytes)
                ),
            )
        })?;
        file.into_model(path).map_err(|e| e.in_file(path))
    }

    /// Saves the model: MessagePack if the path ends in `.msgpack` or `.mpk`, else JSON.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let bytes = if is_msgpack(path) {
            self.to_msgpack()
        } else {
            self.to_json().into_bytes()
        };
        std::fs::write(path, bytes).map_err(|e| Error::io(path, e))
    }

    /// Loads a model saved by [`HandModel::save`] (format chosen by the extension as there).
    pub fn load(path: impl AsRef<Path>) -> Result<HandModel> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        if is_msgpack(path) {
            HandModel::from_msgpack(&bytes, path)
        } else {
            let text = std::str::from_utf8(&bytes)
                .map_err(|e| Error::format(path, format!("not UTF-8 text: {e}")))?;
            HandModel::from_json(text, path)
        }
    }
}

/// Where MessagePack decoding of a model file stops: decoded again from a reader, whose unread
/// rest gives the position (only on the error path).
fn failing_offset(bytes: &[u8]) -> usize {
    let mut rest = bytes;
    let mut de = rmp_serde::Deserializer::new(&mut rest);
    let _ = ModelFile::deserialize(&mut de);
    drop(de);
    bytes.len() - rest.len()
}

fn is_msgpack(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()),
        Some("msgpack" | "mpk")
    )
}
