//! Output files that never look complete when they are not.

use anyhow::Context;
use std::path::{Path, PathBuf};

/// A file written as `NAME.partial` and renamed to `NAME` once complete. A crash (or `kill -9`)
/// leaves only the `.partial` file, which readers still recover as far as it is intact; a file
/// under its own name is always finished.
#[derive(Debug, Clone)]
pub struct PartialFile {
    /// Where the finished file goes.
    pub target: PathBuf,
    /// Where it is written meanwhile.
    pub partial: PathBuf,
}

impl PartialFile {
    /// `target`, written through `target.partial`. Fails at once (before any planning) if
    /// `target` is a directory.
    pub fn new(target: &Path) -> anyhow::Result<Self> {
        if target.is_dir() {
            anyhow::bail!("{}: is a directory; name the recording file to write", target.display());
        }
        let mut partial = target.as_os_str().to_owned();
        partial.push(".partial");
        Ok(PartialFile { target: target.to_path_buf(), partial: PathBuf::from(partial) })
    }

    /// Moves the finished file to its name.
    pub fn commit(&self) -> anyhow::Result<()> {
        std::fs::rename(&self.partial, &self.target).with_context(|| {
            format!(
                "{}: cannot move the finished recording there from {}",
                self.target.display(),
                self.partial.display()
            )
        })
    }
}
