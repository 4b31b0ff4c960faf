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

/// A recording's events with a progress bar over its bytes on a terminal (stderr), cleared when
/// the read ends; plain events elsewhere (a pipe, CI).
pub struct ReadProgress<'a> {
    reader: &'a mut rrtrace::read::McapEvents,
    bar: Option<indicatif::ProgressBar>,
    since: u32,
}

impl<'a> ReadProgress<'a> {
    /// Reads `reader` (opened from `path`), showing progress when stderr is a terminal and the
    /// file is large enough (1 MB) for it to matter.
    pub fn new(reader: &'a mut rrtrace::read::McapEvents, path: &Path) -> Self {
        use std::io::IsTerminal;
        let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        let bar = (std::io::stderr().is_terminal() && size > 1 << 20).then(|| {
            let b = indicatif::ProgressBar::new(size);
            if let Ok(style) = indicatif::ProgressStyle::with_template("{msg} {bar:40} {bytes}/{total_bytes} ({eta})") {
                b.set_style(style);
            }
            b.set_message(format!("reading {}", path.display()));
            b
        });
        ReadProgress { reader, bar, since: 0 }
    }
}

impl Iterator for ReadProgress<'_> {
    type Item = rrtrace::event::Event<Vec<f64>>;
    fn next(&mut self) -> Option<Self::Item> {
        let e = self.reader.next();
        if let Some(b) = &self.bar {
            self.since += 1;
            if self.since >= 4096 || e.is_none() {
                self.since = 0;
                b.set_position(self.reader.offset());
            }
            if e.is_none() {
                b.finish_and_clear();
            }
        }
        e
    }
}
