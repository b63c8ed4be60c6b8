//! Finding the MCAP files of a bag: a bag directory (through its
//! `metadata.yaml`, or the `.mcap` files in it when that is missing), a
//! `metadata.yaml` path, or a bare `.mcap` file.

use std::path::{Path, PathBuf};

use crate::error::{BagError, MetadataError};
use crate::metadata::BagMetadata;

/// The files of a bag and its parsed `metadata.yaml`, if any.
pub(crate) struct BagLayout {
    pub files: Vec<PathBuf>,
    pub metadata: Option<BagMetadata>,
}

/// Resolves `path` to the MCAP files to read. With `lenient` (recover mode) a missing
/// or unreadable `metadata.yaml` falls back to the `.mcap` files of the directory.
pub(crate) fn resolve(path: &Path, lenient: bool) -> Result<BagLayout, BagError> {
    if !path.exists() {
        return Err(BagError::InvalidPath {
            path: path.to_path_buf(),
            reason: "does not exist".into(),
        });
    }
    if path.is_file() {
        if path.file_name().is_some_and(|n| n == "metadata.yaml") {
            if let Some(dir) = path.parent() {
                return resolve_dir(dir, lenient);
            }
        }
        return Ok(BagLayout {
            files: vec![path.to_path_buf()],
            metadata: None,
        });
    }
    resolve_dir(path, lenient)
}

fn resolve_dir(dir: &Path, lenient: bool) -> Result<BagLayout, BagError> {
    let meta_path = dir.join("metadata.yaml");
    if meta_path.is_file() {
        match from_metadata(dir, &meta_path) {
            Ok(layout) => return Ok(layout),
            Err(e) if !lenient => return Err(e),
            Err(_) => {}
        }
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| BagError::io(dir, e))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(BagError::InvalidPath {
            path: dir.to_path_buf(),
            reason: "is a directory with neither a metadata.yaml nor any .mcap file".into(),
        });
    }
    Ok(BagLayout {
        files,
        metadata: None,
    })
}

fn from_metadata(dir: &Path, meta_path: &Path) -> Result<BagLayout, BagError> {
    let metadata = BagMetadata::read(meta_path)?;
    if metadata.storage_identifier != "mcap" {
        return Err(BagError::Unsupported {
            path: meta_path.to_path_buf(),
            reason: format!(
                "storage plugin {:?}; this reader reads rosbag2 bags stored as mcap",
                metadata.storage_identifier
            ),
        });
    }
    if !metadata.compression_mode.is_empty() || !metadata.compression_format.is_empty() {
        return Err(BagError::Unsupported {
            path: meta_path.to_path_buf(),
            reason: format!(
                "rosbag2 {} compression ({:?}) is not supported; only MCAP chunk compression is",
                metadata.compression_mode, metadata.compression_format
            ),
        });
    }
    if metadata.relative_file_paths.is_empty() {
        return Err(BagError::Metadata {
            path: meta_path.to_path_buf(),
            source: MetadataError::NoFiles,
        });
    }
    let mut files = Vec::new();
    for rel in &metadata.relative_file_paths {
        let direct = dir.join(rel);
        // Old rosbag2 versions wrote the paths with the bag directory's name in front.
        let by_name = Path::new(rel).file_name().map(|n| dir.join(n));
        let found = if direct.is_file() {
            direct
        } else if let Some(p) = by_name.filter(|p| p.is_file()) {
            p
        } else {
            return Err(BagError::InvalidPath {
                path: direct,
                reason: "is listed in metadata.yaml but missing".into(),
            });
        };
        files.push(found);
    }
    Ok(BagLayout {
        files,
        metadata: Some(metadata),
    })
}
