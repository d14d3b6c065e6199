//! Atomic output files: everything helplab writes goes through [`write_atomic`].
//!
//! The content is written to a temporary file in the same folder and renamed over the target,
//! so an interrupted run (Ctrl-C, a crash) never leaves a half-written result, figure or report.

use anyhow::Context;
use std::io::Write;
use std::path::Path;

/// Writes `contents` to `path` atomically, creating parent folders.
pub fn write_atomic(path: &Path, contents: &[u8]) -> anyhow::Result<()> {
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).with_context(|| format!("cannot create folder {}", parent.display()))?;
    let file_name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let temporary = parent.join(format!(".{file_name}.tmp{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(contents)?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result.with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_whole_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a/b/result.json");
        write_atomic(&target, b"{\"x\": 1}").unwrap();
        write_atomic(&target, b"{\"x\": 2}").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "{\"x\": 2}");
        let names: Vec<_> =
            std::fs::read_dir(target.parent().unwrap()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }
}
