//! **Importing a user's own run** (`granshear import`): a peer's output file (for LAMMPS and
//! LIGGGHTS the log of a deck whose shear-run thermo columns are those the generated decks
//! print; for Yade the `yade.csv` of a generated script, [`crate::yade::check_import`]) read
//! into a run directory that `compare`, `critical`, `report` and suites accept.
//!
//! The file is checked first ([`crate::Peer::check_import`]: the program, the scene and its
//! conventions, the columns, see [`crate::log::check_lammps_family_import`]), then parsed by the
//! peer's own parser with the scene's dimensionless time step and rate, sampled as granshear
//! samples (every `sample_every` steps and the last), and written as `series.csv` and
//! `run.json`. Nothing is written unless the whole file is accepted.
//!
//! `run.json` is the series format's [`RunMeta`] (code, the version the banner gives, scene,
//! steps, the shear's loop time) with two more keys that readers of the format ignore:
//! `"imported": true` and `"source": {"path", "sha256", "code", "code_version"}`; its notes say
//! the same for the reports.

use crate::{Code, PeerError};
use granshear_scene::Scene;
use granshear_series::RunMeta;
use std::path::{Path, PathBuf};

/// Where an imported run came from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Source {
    /// The file, as an absolute path when it can be resolved.
    pub path: PathBuf,
    /// SHA-256 of its bytes.
    pub sha256: String,
    pub code: String,
    /// The program's version from the file, "unknown" when it does not say.
    pub code_version: String,
}

/// An accepted import, ready to write.
#[derive(Debug, Clone)]
pub struct Imported {
    pub meta: RunMeta,
    pub source: Source,
    pub samples: Vec<granshear_series::Sample>,
}

/// Read and check `file` as `code`'s run of `scene` (nothing is written).
pub fn read(scene: &Scene, code: Code, file: &Path) -> Result<Imported, PeerError> {
    let bytes = std::fs::read(file).map_err(|e| PeerError::Io {
        path: file.to_path_buf(),
        message: format!("cannot read the file to import: {e}"),
    })?;
    let text = String::from_utf8_lossy(&bytes);
    code.check_import(scene, file, &text)?;
    code.check(scene)?;
    let dl = crate::units::dimless(scene);
    let der = scene.derived();
    let mut parsed = code.parse_output(file, &text, dl.dt, dl.rate, true);
    if let Some(p) = &parsed.problem {
        return Err(PeerError::Input(format!("cannot import: {p}")));
    }
    parsed
        .samples
        .retain(|s| s.step % der.sample_every == 0 || s.step == der.shear_steps);
    let last = parsed.samples.last().map(|s| s.step).unwrap_or(0);
    if parsed.samples.len() < 2 || last != der.shear_steps {
        return Err(PeerError::Input(format!(
            "{}: the shear run's samples end at step {last} ({} rows at granshear's sampling of every {} steps): scene `{}` shears for {} steps (shear.strain = {}); the log is of another run length or prints thermo at another interval",
            file.display(),
            parsed.samples.len(),
            der.sample_every,
            scene.name,
            der.shear_steps,
            scene.shear.strain
        )));
    }
    // The deck's contact dump beside the log, as the run wrote it, gives ft_fn and sliding
    // (read, not removed: the file is the user's).
    let dump = file
        .parent()
        .unwrap_or(Path::new("."))
        .join(crate::deck::CONTACTS_NAME);
    let dump_read = crate::contacts::reduce_file(&dump, code, scene, &mut parsed.samples)
        .map_err(|e| PeerError::Input(format!("cannot import: {e}")))?;
    let path = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
    let source = Source {
        path: path.clone(),
        sha256: granshear_series::sha256_hex(&bytes),
        code: code.name().to_string(),
        code_version: parsed.version.clone().unwrap_or_else(|| "unknown".into()),
    };
    let wall = parsed.loop_time_s.unwrap_or(0.0);
    let mut meta = crate::run::meta_for(scene, code, "", &parsed, wall, 1, "");
    meta.notes[0] = format!(
        "imported by `granshear import` from {} (sha256 {}), a {} output not run by granshear",
        path.display(),
        source.sha256,
        code
    );
    meta.notes.remove(1);
    if dump_read {
        meta.notes.push(format!(
            "ft_fn and sliding from the contact dump {} beside it",
            dump.display()
        ));
    }
    Ok(Imported {
        meta,
        source,
        samples: parsed.samples,
    })
}

/// Write an accepted import into `out`: `series.csv` and `run.json` (atomically each).
pub fn write(imp: &Imported, out: &Path) -> Result<(), PeerError> {
    let mut json = serde_json::to_value(&imp.meta).map_err(|e| PeerError::Input(e.to_string()))?;
    if let Some(o) = json.as_object_mut() {
        o.insert("imported".into(), serde_json::Value::Bool(true));
        o.insert(
            "source".into(),
            serde_json::to_value(&imp.source).map_err(|e| PeerError::Input(e.to_string()))?,
        );
    }
    let text = serde_json::to_string_pretty(&json).map_err(|e| PeerError::Input(e.to_string()))?;
    granshear_series::write_series(&out.join("series.csv"), &imp.samples)?;
    granshear_series::atomic_write(&out.join("run.json"), text.as_bytes())?;
    Ok(())
}
