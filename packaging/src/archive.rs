//! Zipping an `.fmu` (or `.ssp`): deterministic, deflated, relative forward-slash paths.

use std::fs::File;
use std::io::Write;
use std::path::Path;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// One archive entry: its path inside the zip and its bytes.
pub struct Entry {
    /// Relative path with `/` separators.
    pub path: String,
    /// Content.
    pub bytes: Vec<u8>,
}

/// Writes `entries` to `out` in the given order with a fixed timestamp, so the
/// same inputs give the same archive bytes.
pub fn write_zip(out: &Path, entries: &[Entry]) -> Result<(), String> {
    for e in entries {
        if e.path.starts_with('/') || e.path.starts_with("./") || e.path.contains('\\') {
            return Err(format!(
                "archive path '{}' must be relative with '/' separators",
                e.path
            ));
        }
    }
    let file = File::create(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut zip = ZipWriter::new(file);
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let fail = |e: &dyn std::fmt::Display| format!("writing {}: {e}", out.display());
    for e in entries {
        zip.start_file(e.path.as_str(), options)
            .map_err(|x| fail(&x))?;
        zip.write_all(&e.bytes).map_err(|x| fail(&x))?;
    }
    zip.finish().map_err(|x| fail(&x))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_absolute_dot_and_backslash_paths() {
        let dir = std::env::temp_dir().join(format!("riderless-zip-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for bad in ["/a", "./a", "a\\b"] {
            let entries = [Entry {
                path: bad.into(),
                bytes: vec![],
            }];
            assert!(write_zip(&dir.join("x.zip"), &entries).is_err(), "{bad}");
        }
        let entries = [Entry {
            path: "a/b.txt".into(),
            bytes: b"hi".to_vec(),
        }];
        write_zip(&dir.join("ok.zip"), &entries).unwrap();
        let first = std::fs::read(dir.join("ok.zip")).unwrap();
        write_zip(&dir.join("ok.zip"), &entries).unwrap();
        assert_eq!(
            first,
            std::fs::read(dir.join("ok.zip")).unwrap(),
            "not deterministic"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
