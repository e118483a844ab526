//! Output files: CSV tables written atomically, run directories, summaries.
//!
//! Every file is written under a temporary name and renamed into place when complete, so a
//! file that exists under its real name is whole.
pub mod ms;
pub mod vtk;

use crate::error::{bail, Context, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A CSV table being written; becomes visible under its name on [`finish`](Self::finish).
pub struct CsvOut {
    tmp: PathBuf,
    path: PathBuf,
    writer: csv::Writer<BufWriter<File>>,
}

impl CsvOut {
    /// Start `path` with the given header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        let tmp = temp_name(path);
        let file =
            File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut writer = csv::Writer::from_writer(BufWriter::new(file));
        writer.write_record(header)?;
        Ok(Self {
            tmp,
            path: path.to_path_buf(),
            writer,
        })
    }

    /// Go on with a table started by [`create`](Self::create) whose temporary file was cut
    /// short: the file is truncated to `len` bytes (a length [`flushed_len`](Self::flushed_len)
    /// returned) and rows are appended after it.
    pub fn resume(path: &Path, len: u64) -> Result<Self> {
        use std::io::{Seek, SeekFrom};
        let tmp = temp_name(path);
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .open(&tmp)
            .with_context(|| format!("cannot reopen {}", tmp.display()))?;
        if file.metadata()?.len() < len {
            bail!(
                "{} is shorter than its checkpoint says ({len} bytes)",
                tmp.display()
            );
        }
        file.set_len(len)?;
        file.seek(SeekFrom::End(0))?;
        Ok(Self {
            tmp,
            path: path.to_path_buf(),
            writer: csv::Writer::from_writer(BufWriter::new(file)),
        })
    }

    /// Flush and sync what is written; its length in bytes.
    pub fn flushed_len(&mut self) -> Result<u64> {
        self.writer.flush()?;
        let f = self.writer.get_ref().get_ref();
        f.sync_data()?;
        Ok(f.metadata()?.len())
    }

    /// Append one row of already formatted fields.
    pub fn row<I, S>(&mut self, fields: I) -> Result<()>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<[u8]>,
    {
        self.writer.write_record(fields)?;
        Ok(())
    }

    /// Flush, sync and rename into place.
    pub fn finish(self) -> Result<()> {
        let file = self
            .writer
            .into_inner()
            .map_err(|e| crate::input_error!("writing {}: {}", self.tmp.display(), e.error()))?
            .into_inner()
            .map_err(|e| crate::input_error!("writing {}: {}", self.tmp.display(), e.error()))?;
        file.sync_all()?;
        std::fs::rename(&self.tmp, &self.path)
            .with_context(|| format!("cannot move {} into place", self.path.display()))
    }
}

/// Write `bytes` to `path` atomically (temporary file, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_name(path);
    {
        let mut f =
            File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
        .with_context(|| format!("cannot move {} into place", path.display()))
}

/// The temporary name a file has while it is written.
pub fn temp_name(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".part");
    path.with_file_name(name)
}

/// Prepare an output directory: refuse a non-empty one unless `force`.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir)
            .with_context(|| format!("cannot read output directory {}", dir.display()))?
            .next()
            .is_some();
        if non_empty && !force {
            bail!(
                "output directory {} already exists and is not empty; pass --force to overwrite it or choose another --out",
                dir.display()
            );
        }
    } else {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    }
    Ok(())
}

/// Format a float for CSV: shortest representation that round-trips.
#[inline]
pub fn num(x: f64) -> String {
    format!("{x:e}")
}
