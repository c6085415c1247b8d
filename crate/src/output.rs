//! Writing results: nothing lost on write. A command checks its `--out` before it runs
//! ([`OutputDir::check`], [`OutputFile::check`]), computes, then hands every file at once to
//! `commit`, which writes them into a hidden folder (or file) beside `--out`, flushed to disk,
//! and moves it into place only when all are complete. Existing results are replaced only with
//! `--force`, and never a folder that also holds files the command does not write.
//!
//! The hidden names are `.<name>.kneeload-partial-<pid>` (the new results) and
//! `.<name>.kneeload-old-<pid>` (the previous ones, removed once the new ones are in place), in
//! `--out`'s parent so that the moves are renames on one file system.

use crate::error::{Error, Result};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The kinds of results folder, one per command that writes one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Results {
    /// `kneeload run`.
    Run,
    /// `kneeload analyse`.
    Analyse,
    /// `kneeload sensitivity grf`.
    GrfSensitivity,
    /// `kneeload sensitivity mas`.
    MasSensitivity,
    /// `kneeload whatif`.
    WhatIf,
    /// `kneeload validate --out`.
    Validate,
    /// `kneeload curves`: the model's knee moment-arm curves.
    Curves,
    /// `kneeload demo`: the demo child's input files ([`crate::demo::FILES`]).
    Demo,
    /// `kneeload to-c3d`: a trial's input files as C3D ([`crate::files::C3D_TRIAL_FILES`]).
    ToC3d,
    /// `kneeload batch`: the session's files and, per trial, `<trial>.frames.csv`,
    /// `<trial>.muscles.csv` and `<trial>.summary.json` ([`BATCH_TRIAL_FILES`]).
    Batch,
}

/// The per-trial files of `kneeload batch`, each after the trial's name and a dot.
pub const BATCH_TRIAL_FILES: [&str; 3] = ["frames.csv", "muscles.csv", "summary.json"];

impl Results {
    /// The analyses' results; demo's files are inputs, never another command's results.
    const ANALYSES: [Results; 8] = [
        Results::Run,
        Results::Analyse,
        Results::GrfSensitivity,
        Results::MasSensitivity,
        Results::WhatIf,
        Results::Validate,
        Results::Curves,
        Results::Batch,
    ];

    /// The command as typed.
    pub fn command(self) -> &'static str {
        match self {
            Results::Run => "kneeload run",
            Results::Analyse => "kneeload analyse",
            Results::GrfSensitivity => "kneeload sensitivity grf",
            Results::MasSensitivity => "kneeload sensitivity mas",
            Results::WhatIf => "kneeload whatif",
            Results::Validate => "kneeload validate",
            Results::Curves => "kneeload curves",
            Results::Demo => "kneeload demo",
            Results::Batch => "kneeload batch",
            Results::ToC3d => "kneeload to-c3d",
        }
    }

    /// Every file the command may write (analyse writes its sEMG files only for a trial with sEMG,
    /// the squat files for a squat and the gait files for a walk). `commit` refuses any other name,
    /// so this list cannot fall behind the commands.
    pub fn files(self) -> Vec<String> {
        match self {
            Results::Run => ["frames.csv", "muscles.csv", "summary.json"].map(String::from).to_vec(),
            Results::Analyse => [
                "table_3_2.csv",
                "repetitions.csv",
                "emg_agreement.csv",
                "curves_angle_moments.svg",
                "curves_knee_jcf.svg",
                "jcf_vs_angle.svg",
                "emg_agreement.svg",
                "gait_events.csv",
                "gait_cycles.csv",
                "gait_table.csv",
                "gait_curves.csv",
                "gait_muscles.csv",
                "gait_angle_moments.svg",
                "gait_knee_jcf.svg",
                "gait_hip_ankle_jcf.svg",
            ]
            .map(String::from)
            .to_vec(),
            Results::GrfSensitivity => vec!["grf_sensitivity.csv".into()],
            Results::MasSensitivity => std::iter::once("mas_sensitivity.csv".to_string())
                .chain(crate::analysis::sensitivity::JCF_COMPONENTS.iter().map(|c| format!("mas_{c}.svg")))
                .collect(),
            Results::WhatIf => {
                ["baseline_frames.csv", "whatif_frames.csv", "whatif_comparison.csv", "whatif_database.json", "whatif_knee.svg"]
                    .map(String::from)
                    .to_vec()
            }
            Results::Validate => ["frames.csv", "muscles.csv", "summary.json", "validation.json"].map(String::from).to_vec(),
            Results::Curves => ["knee_moment_arms.csv", "knee_moment_arms.svg"].map(String::from).to_vec(),
            Results::Demo => crate::demo::FILES.map(String::from).to_vec(),
            Results::ToC3d => crate::files::C3D_TRIAL_FILES.map(String::from).to_vec(),
            Results::Batch => [
                "session_summary.csv",
                "session_gait_table.csv",
                "session_gait_curves.csv",
                "session_gait_cycles.csv",
                "session_gait_events.csv",
                "session_gait_angle_moments.svg",
                "session_gait_knee_jcf.svg",
            ]
            .map(String::from)
            .to_vec(),
        }
    }

    /// Whether the command writes a file called `name`: one of [`Results::files`] or, for
    /// `batch`, a trial's `<trial>.frames.csv` ... ([`BATCH_TRIAL_FILES`]).
    pub fn owns(self, name: &str) -> bool {
        self.files().iter().any(|f| f == name)
            || (self == Results::Batch
                && BATCH_TRIAL_FILES.iter().any(|f| {
                    name.strip_suffix(f)
                        .and_then(|stem| stem.strip_suffix('.'))
                        .is_some_and(|trial| !trial.is_empty() && !trial.starts_with('.'))
                }))
    }

    /// Another command whose results include `name`, if any.
    fn other_owner(self, name: &str) -> Option<Results> {
        if self == Results::Demo {
            return None;
        }
        Results::ANALYSES.into_iter().find(|r| *r != self && r.owns(name))
    }
}

/// An error about `out`.
fn error(out: &Path, message: impl Into<String>) -> Error {
    Error::Output { path: out.display().to_string(), message: message.into() }
}

/// The first few names, then how many more.
fn list(names: &[String]) -> String {
    const SHOWN: usize = 5;
    let mut s = names.iter().take(SHOWN).cloned().collect::<Vec<_>>().join(", ");
    if names.len() > SHOWN {
        s += &format!(" and {} more", names.len() - SHOWN);
    }
    s
}

/// `out`'s last component and its parent (`.` for a bare name).
fn split(out: &Path) -> Result<(String, PathBuf)> {
    let name = out.file_name().ok_or_else(|| error(out, "names no folder or file; give one such as out/run"))?;
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((name.to_string_lossy().into_owned(), parent))
}

/// Remove a hidden folder or file left by a crashed run that had the same process id (no
/// running process can own it: the id is ours).
fn remove_leftover(p: &Path) -> std::io::Result<()> {
    match fs::symlink_metadata(p) {
        Ok(m) if m.is_dir() => fs::remove_dir_all(p),
        Ok(_) => fs::remove_file(p),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

/// Write `bytes` to a new file and flush it to disk.
fn write_synced(p: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = fs::File::create_new(p)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Flush a folder's entries (the renames) to disk; folders cannot be opened for this on Windows.
fn sync_dir(p: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    fs::File::open(p)?.sync_all()?;
    #[cfg(not(unix))]
    let _ = p;
    Ok(())
}

/// Whether `out` may receive `results`: absent, an empty folder, or (with `force`) a folder of
/// only `results`' own files.
fn inspect(out: &Path, force: bool, results: Results) -> Result<()> {
    let meta = match fs::symlink_metadata(out) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(error(out, format!("cannot read it: {e}"))),
    };
    if meta.file_type().is_symlink() {
        return Err(error(out, "is a symbolic link; give the folder it points to"));
    }
    if !meta.is_dir() {
        return Err(error(out, "is a file; give a folder"));
    }
    let mut entries = Vec::new();
    for e in fs::read_dir(out).map_err(|e| error(out, format!("cannot read the folder: {e}")))? {
        let e = e.map_err(|e| error(out, format!("cannot read the folder: {e}")))?;
        let mut name = e.file_name().to_string_lossy().into_owned();
        if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            name.push('/'); // never a result's name, so always foreign
        }
        entries.push(name);
    }
    if entries.is_empty() {
        return Ok(());
    }
    entries.sort();
    let cmd = results.command();
    let (mine, rest): (Vec<String>, Vec<String>) = entries.into_iter().partition(|n| results.owns(n));
    let (others, foreign): (Vec<String>, Vec<String>) = rest.into_iter().partition(|n| results.other_owner(n).is_some());
    if !foreign.is_empty() {
        return Err(error(
            out,
            format!("holds files {cmd} does not write ({}); --force never replaces such a folder: choose another --out", list(&foreign)),
        ));
    }
    if !others.is_empty() {
        let named: Vec<String> = others.iter().map(|n| format!("{n} of {}", results.other_owner(n).map_or("", Results::command))).collect();
        return Err(error(
            out,
            format!(
                "holds results of another command ({}), which {cmd} does not write; \
                 --force replaces only {cmd}'s own results: choose another --out",
                list(&named)
            ),
        ));
    }
    if !force {
        return Err(error(out, format!("already holds results ({}); add --force to replace them, or choose another --out", list(&mine))));
    }
    Ok(())
}

/// A results folder checked before the run; [`OutputDir::commit`] writes it. Dropped without a
/// commit (the run failed), it removes its hidden folder and leaves `--out` as it was.
#[derive(Debug)]
pub struct OutputDir {
    out: PathBuf,
    parent: PathBuf,
    name: String,
    force: bool,
    results: Results,
    /// The hidden folder the files are written into; `None` once moved into place.
    partial: Option<PathBuf>,
}

impl OutputDir {
    /// Check `out` before any computation: refused when it is a file, when it already holds
    /// results and `force` is false, and always when it holds files `results` does not write
    /// (another command's results, or anything else). Creates `out`'s parent and the hidden
    /// folder beside `out`, so an unwritable place fails now, not after the run.
    pub fn check(out: &Path, force: bool, results: Results) -> Result<OutputDir> {
        let (name, parent) = split(out)?;
        inspect(out, force, results)?;
        fs::create_dir_all(&parent).map_err(|e| error(out, format!("cannot create its parent folder {}: {e}", parent.display())))?;
        let partial = parent.join(format!(".{name}.kneeload-partial-{}", std::process::id()));
        remove_leftover(&partial)
            .and_then(|()| fs::create_dir(&partial))
            .map_err(|e| error(out, format!("cannot create {}: {e}", partial.display())))?;
        Ok(OutputDir { out: out.to_path_buf(), parent, name, force, results, partial: Some(partial) })
    }

    /// The hidden folder the files are written into before the move.
    pub fn partial(&self) -> &Path {
        self.partial.as_deref().expect("not yet committed")
    }

    /// Write every file (name, contents) into the hidden folder, flushed to disk, then move it
    /// into place: the previous results, if any, are replaced as a whole. On any error the
    /// hidden folder is removed, `--out` is left as it was, and the error names the file and
    /// the system's reason.
    pub fn commit<N: AsRef<str>, C: AsRef<[u8]>>(mut self, files: &[(N, C)]) -> Result<()> {
        if let Some((n, _)) = files.iter().find(|(n, _)| !self.results.owns(n.as_ref())) {
            return Err(error(
                &self.out,
                format!("{} does not write {} (a KneeLoad bug: add it to output::Results::files)", self.results.command(), n.as_ref()),
            ));
        }
        let partial = self.partial().to_path_buf();
        let unchanged = || if self.out.exists() { "; the results already there are unchanged" } else { "; nothing was written" };
        for (name, contents) in files {
            let name = name.as_ref();
            write_synced(&partial.join(name), contents.as_ref())
                .map_err(|e| error(&self.out, format!("cannot write {name}: {e}{}", unchanged())))?;
        }
        sync_dir(&partial).map_err(|e| error(&self.out, format!("cannot flush {}: {e}{}", partial.display(), unchanged())))?;
        // The folder may have changed while the command ran.
        inspect(&self.out, self.force, self.results)?;
        if self.out.exists() {
            let old = self.parent.join(format!(".{}.kneeload-old-{}", self.name, std::process::id()));
            remove_leftover(&old).map_err(|e| error(&self.out, format!("cannot remove {}: {e}{}", old.display(), unchanged())))?;
            fs::rename(&self.out, &old)
                .map_err(|e| error(&self.out, format!("cannot move the previous results aside: {e}{}", unchanged())))?;
            if let Err(e) = fs::rename(&partial, &self.out) {
                let message = match fs::rename(&old, &self.out) {
                    Ok(()) => format!("cannot move the new results into place: {e}; the results already there are unchanged"),
                    Err(_) => format!("cannot move the new results into place: {e}; the previous results are in {}", old.display()),
                };
                return Err(error(&self.out, message));
            }
            self.partial = None;
            // The new results are in place; a failure here only leaves a hidden folder, which
            // the next run with this process id removes.
            let _ = fs::remove_dir_all(&old);
        } else {
            fs::rename(&partial, &self.out)
                .map_err(|e| error(&self.out, format!("cannot move the results into place: {e}; nothing was written")))?;
            self.partial = None;
        }
        let _ = sync_dir(&self.parent);
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if let Some(p) = &self.partial {
            let _ = fs::remove_dir_all(p);
        }
    }
}

/// A single output file (the database converter's `--out FILE`) checked before the work; written to a
/// hidden file beside it and renamed over it by [`OutputFile::commit`].
#[derive(Debug)]
pub struct OutputFile {
    out: PathBuf,
    force: bool,
    /// The hidden file written first; `None` once renamed into place.
    partial: Option<PathBuf>,
}

/// Whether `out` may be written as a file.
fn inspect_file(out: &Path, force: bool) -> Result<()> {
    match fs::metadata(out) {
        Ok(m) if m.is_dir() => Err(error(out, "is a folder; give a file name")),
        Ok(_) if !force => Err(error(out, "already exists; add --force to replace it, or choose another --out")),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(error(out, format!("cannot read it: {e}"))),
    }
}

impl OutputFile {
    /// Check `out` before the work: refused when it is a folder, or exists and `force` is
    /// false. Creates the parent folder and the hidden file, so an unwritable place fails now.
    pub fn check(out: &Path, force: bool) -> Result<OutputFile> {
        let (name, parent) = split(out)?;
        inspect_file(out, force)?;
        fs::create_dir_all(&parent).map_err(|e| error(out, format!("cannot create its parent folder {}: {e}", parent.display())))?;
        let partial = parent.join(format!(".{name}.kneeload-partial-{}", std::process::id()));
        remove_leftover(&partial)
            .and_then(|()| fs::File::create_new(&partial).map(drop))
            .map_err(|e| error(out, format!("cannot create {}: {e}", partial.display())))?;
        Ok(OutputFile { out: out.to_path_buf(), force, partial: Some(partial) })
    }

    /// Write `contents` to the hidden file, flushed to disk, and rename it over `out`. On any
    /// error `out` is left as it was.
    pub fn commit(mut self, contents: impl AsRef<[u8]>) -> Result<()> {
        let partial = self.partial.clone().expect("not yet committed");
        let written = fs::remove_file(&partial).and_then(|()| write_synced(&partial, contents.as_ref()));
        written.map_err(|e| error(&self.out, format!("cannot write it: {e}; it is unchanged")))?;
        inspect_file(&self.out, self.force)?;
        fs::rename(&partial, &self.out)
            .map_err(|e| error(&self.out, format!("cannot move the new file into place: {e}; it is unchanged")))?;
        self.partial = None;
        Ok(())
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        if let Some(p) = &self.partial {
            let _ = fs::remove_file(p);
        }
    }
}
