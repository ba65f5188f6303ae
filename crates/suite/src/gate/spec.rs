//! The gate file (`decks/gate/gate.toml`): which scenes, which seeds, where the baselines live,
//! the margins of the gate's own quantities and the trajectory horizon. Paths in the file are
//! relative to the file's directory. Validation names the field, the value and the allowed range.

use super::GateError;
use granshear_compare::tolerances::{Margin, STEADY_QUANTITIES};
use granshear_compare::Tolerances;
use granshear_scene::Scene;
use granshear_series::Quantity;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The comparator's steady quantities judged with its margins on the ensembles.
pub const COMPARATOR_QUANTITIES: [&str; 4] = ["Z", "p", "T", "mu_eff"];

/// Quantities of the prepared state a scene's `[scene.prepared]` can judge: the coordination
/// number Z0 and pressure p0* of the prepared packing, and stage (iii)'s duration t* (the
/// relaxation until the kinetic energy falls below `ke_threshold`).
pub const PREPARED_QUANTITIES: [&str; 3] = ["z0", "p0", "relax_time"];

/// The gate file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateFile {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Directory of the baselines, relative to the gate file.
    pub baselines: PathBuf,
    /// Comparator tolerances file (relative to the gate file); default: the comparator's
    /// embedded `reference/tolerances.toml`.
    #[serde(default)]
    pub tolerances: Option<PathBuf>,
    /// Runs executed at the same time (each run is single-threaded, so results do not depend
    /// on this number).
    #[serde(default = "two")]
    pub workers: usize,
    pub scene: Vec<GateScene>,
    /// Margins of the gate's own steady quantities (names of `granshear_series::Quantity` that
    /// the comparator does not judge, e.g. `sliding`, `eel`, `ekin`), in their own
    /// (dimensionless) units: margin = max(abs, rel * |mean of the two sides|).
    #[serde(default)]
    pub extra: BTreeMap<String, Margin>,
    pub trajectory: TrajectorySpec,
}

fn two() -> usize {
    2
}

fn yes() -> bool {
    true
}

/// One gate scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateScene {
    /// Scene file, relative to the gate file.
    pub file: PathBuf,
    /// Seeds of the ensemble (the scene's own `seed` is replaced by each of these).
    pub seeds: Vec<u64>,
    /// Peer codes whose stored ensembles (if present) are compared too.
    #[serde(default)]
    pub peers: Vec<String>,
    /// Whether a peer disagreement fails the gate (default true); false reports it only.
    #[serde(default = "yes")]
    pub peers_required: bool,
    /// Strain from which the scene is steady (a property of the scene's design, checked every
    /// run by MSER-5 on the ensemble-mean Z and p*): steady means are taken from here on.
    pub steady_from: f64,
    /// Steady quantities not judged for this scene (e.g. Z of a dilute gas, where the
    /// comparator's absolute margin of 0.02 is below what 8 seeds resolve); say why in the file.
    #[serde(default)]
    pub skip: Vec<String>,
    /// Steady margins of this scene (`[scene.margins]`) that replace the comparator's margin
    /// (Z, p, T, mu_eff) or the gate's `[extra]` margin of the same quantity in the scene's
    /// steady means, against the baseline and against its peers: margin = max(abs, rel * |mean
    /// of the two sides|), `required` as in the tolerances file (default true). Set from the
    /// scene's measured between-seed spread; say in the file where each comes from.
    #[serde(default)]
    pub margins: BTreeMap<String, Margin>,
    /// The paired transient: the baseline's specimens of some seeds re-sheared by the current
    /// engine over a short strain window and judged seed by seed against the baseline's series.
    #[serde(default)]
    pub paired: Option<PairedSpec>,
    /// Margins of the prepared-state layer (`[scene.prepared]`): the current engine's prepared
    /// specimens of the scene's seeds against the baseline's, per quantity of
    /// [`PREPARED_QUANTITIES`], TOST on the seed values as the steady means (seed-paired when
    /// both sides hold the same seeds), margin = max(abs, rel * |mean of the two sides|).
    /// Set from the baselines' per-seed scatter; say in the file where each comes from. The
    /// layer's exact checks (packing fraction, stage times, relaxation ended by its threshold)
    /// run whether or not this table is given.
    #[serde(default)]
    pub prepared: BTreeMap<String, Margin>,
}

/// The paired transient of a gate scene (`[scene.paired]`): the baseline's stored specimens of
/// `seeds` are sheared by the current engine to strain `to`; for each quantity the per-run mean
/// over strain [`from`, `to`] is compared with the baseline series' mean over the same window,
/// paired by specimen (TOST at the comparator's alpha on the per-seed differences, df = seeds -
/// 1), margin `rel` times |the baseline ensemble's window mean|. Before the dynamics has
/// decorrelated the two runs of one specimen, a change of round-off leaves these means
/// unchanged to ~1e-10 %, so the margin can be a small physics tolerance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairedSpec {
    /// Seeds whose specimens are stored with the baseline (a subset of the scene's seeds).
    pub seeds: Vec<u64>,
    /// Strain window of the means.
    pub from: f64,
    pub to: f64,
    /// Series quantities judged (names of `granshear_series::Quantity`).
    pub quantities: Vec<String>,
    /// Relative margin of every quantity.
    pub rel: f64,
}

/// Short-horizon trajectory check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// Seed whose prepared specimen is stored with the baseline and re-sheared.
    pub seed: u64,
    /// Shear steps re-run from the stored specimen.
    pub steps: u64,
    /// Largest accepted |current - baseline| / max|baseline| over the horizon, per quantity.
    pub rel_tol: f64,
    /// Quantities compared sample by sample.
    #[serde(default = "traj_q")]
    pub quantities: Vec<String>,
}

fn traj_q() -> Vec<String> {
    ["p", "sxz", "T", "eel", "ekin"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// A loaded and validated gate.
#[derive(Debug, Clone)]
pub struct GateSpec {
    pub path: PathBuf,
    pub file: GateFile,
    /// Scenes as loaded (seed as in the file), parallel to `file.scene`.
    pub scenes: Vec<Scene>,
    pub baselines: PathBuf,
    pub tolerances: Tolerances,
}

/// None when the gate judges `q` (a comparator quantity or an `[extra]` one); otherwise what is
/// allowed, for the error message.
fn unjudged(file: &GateFile, q: &str) -> Option<String> {
    if COMPARATOR_QUANTITIES.contains(&q) || file.extra.contains_key(q) {
        return None;
    }
    Some(format!(
        "allowed one of the judged quantities ({}, or an [extra] quantity: {})",
        COMPARATOR_QUANTITIES.join(", "),
        file.extra.keys().cloned().collect::<Vec<_>>().join(", ")
    ))
}

/// None for a usable margin (finite rel and abs, both >= 0, not both 0); otherwise the values
/// and what is allowed, for the error message.
fn bad_margin(m: &Margin) -> Option<String> {
    let ok = m.rel.is_finite() && m.rel >= 0.0 && m.abs.is_finite() && m.abs >= 0.0;
    (!ok || (m.rel == 0.0 && m.abs == 0.0)).then(|| {
        format!(
            "rel = {}, abs = {}: allowed finite values >= 0, not both 0",
            m.rel, m.abs
        )
    })
}

impl GateSpec {
    /// The default gate file: `decks/gate/gate.toml` under the current directory, else under
    /// the source tree this binary was built from.
    pub fn default_path() -> PathBuf {
        let local = PathBuf::from("decks/gate/gate.toml");
        if local.is_file() {
            return local;
        }
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../decks/gate/gate.toml")
    }

    pub fn load(path: &Path) -> Result<GateSpec, GateError> {
        let err = |message: String| GateError::Spec {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let file: GateFile = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        if file.scene.is_empty() {
            return Err(err("no [[scene]]: a gate needs at least one scene".into()));
        }
        if !(1..=64).contains(&file.workers) {
            return Err(err(format!(
                "field `workers` = {}: allowed 1 ..= 64",
                file.workers
            )));
        }
        let mut scenes = Vec::new();
        let mut names = Vec::new();
        for (i, gs) in file.scene.iter().enumerate() {
            if gs.seeds.len() < 3 {
                return Err(err(format!(
                    "field `scene[{i}].seeds` has {} seed(s): allowed at least 3 (the ensemble spread sets the standard errors)",
                    gs.seeds.len()
                )));
            }
            let mut s = gs.seeds.clone();
            s.sort_unstable();
            s.dedup();
            if s.len() != gs.seeds.len() {
                return Err(err(format!(
                    "field `scene[{i}].seeds` = {:?}: allowed distinct seeds only",
                    gs.seeds
                )));
            }
            for p in &gs.peers {
                if granshear_peers::Code::from_name(p).is_none() {
                    return Err(err(format!(
                        "field `scene[{i}].peers` has {p:?}: allowed \"lammps\", \"liggghts\""
                    )));
                }
            }
            let scene = Scene::load(&dir.join(&gs.file))?;
            if !(gs.steady_from.is_finite()
                && gs.steady_from >= 0.0
                && gs.steady_from <= 0.8 * scene.shear.strain)
            {
                return Err(err(format!(
                    "field `scene[{i}].steady_from` = {}: allowed [0, 0.8 * shear.strain = {}] (at least a fifth of the run must be steady)",
                    gs.steady_from,
                    0.8 * scene.shear.strain
                )));
            }
            for (k, q) in gs.skip.iter().enumerate() {
                if let Some(allowed) = unjudged(&file, q) {
                    return Err(err(format!(
                        "field `scene[{i}].skip[{k}]` = {q:?}: {allowed}"
                    )));
                }
            }
            if names.contains(&scene.name) {
                return Err(err(format!(
                    "scene name {:?} appears twice: baselines are stored by scene name",
                    scene.name
                )));
            }
            if !gs.seeds.contains(&file.trajectory.seed) {
                return Err(err(format!(
                    "field `trajectory.seed` = {}: allowed one of scene[{i}].seeds {:?}",
                    file.trajectory.seed, gs.seeds
                )));
            }
            if let Some(pd) = &gs.paired {
                let field = |f: &str| format!("field `scene[{i}].paired.{f}`");
                if pd.seeds.len() < 3 || pd.seeds.iter().any(|s| !gs.seeds.contains(s)) {
                    return Err(err(format!(
                        "{} = {:?}: allowed at least 3 distinct seeds of scene[{i}].seeds {:?}",
                        field("seeds"),
                        pd.seeds,
                        gs.seeds
                    )));
                }
                let mut s = pd.seeds.clone();
                s.sort_unstable();
                s.dedup();
                if s.len() != pd.seeds.len() {
                    return Err(err(format!(
                        "{} = {:?}: allowed distinct seeds only",
                        field("seeds"),
                        pd.seeds
                    )));
                }
                if !(pd.from.is_finite()
                    && pd.to.is_finite()
                    && pd.from >= 0.0
                    && pd.from < pd.to
                    && pd.to <= scene.shear.strain)
                {
                    return Err(err(format!(
                        "{} = {}, {} = {}: allowed 0 <= from < to <= shear.strain = {}",
                        field("from"),
                        pd.from,
                        field("to"),
                        pd.to,
                        scene.shear.strain
                    )));
                }
                if !(pd.rel.is_finite() && pd.rel > 0.0 && pd.rel < 1.0) {
                    return Err(err(format!(
                        "{} = {}: allowed (0, 1)",
                        field("rel"),
                        pd.rel
                    )));
                }
                if pd.quantities.is_empty() {
                    return Err(err(format!(
                        "{} is empty: allowed one or more series quantities",
                        field("quantities")
                    )));
                }
                for q in &pd.quantities {
                    if Quantity::from_name(q).is_none() {
                        return Err(err(format!(
                            "{} has {q:?}: allowed {}",
                            field("quantities"),
                            Quantity::ALL
                                .iter()
                                .map(|q| q.name())
                                .collect::<Vec<_>>()
                                .join(", ")
                        )));
                    }
                }
            }
            names.push(scene.name.clone());
            scenes.push(scene);
        }
        for (name, m) in &file.extra {
            if STEADY_QUANTITIES.contains(&name.as_str()) || Quantity::from_name(name).is_none() {
                return Err(err(format!(
                    "table `extra.{name}`: allowed a series quantity the comparator does not judge ({})",
                    Quantity::ALL
                        .iter()
                        .map(|q| q.name())
                        .filter(|n| !STEADY_QUANTITIES.contains(n))
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            if let Some(allowed) = bad_margin(m) {
                return Err(err(format!("table `extra.{name}`: {allowed}")));
            }
        }
        for (i, gs) in file.scene.iter().enumerate() {
            for (q, m) in &gs.prepared {
                let field = format!("table `scene[{i}].prepared.{q}`");
                if !PREPARED_QUANTITIES.contains(&q.as_str()) {
                    return Err(err(format!(
                        "{field}: {q:?} is not a prepared-state quantity: allowed {}",
                        PREPARED_QUANTITIES.join(", ")
                    )));
                }
                if let Some(allowed) = bad_margin(m) {
                    return Err(err(format!("{field}: {allowed}")));
                }
            }
            for (q, m) in &gs.margins {
                let field = format!("table `scene[{i}].margins.{q}`");
                if let Some(allowed) = unjudged(&file, q) {
                    return Err(err(format!("{field}: {allowed}")));
                }
                if gs.skip.contains(q) {
                    return Err(err(format!(
                        "{field}: {q:?} is in scene[{i}].skip: allowed a margin only for a quantity the scene judges"
                    )));
                }
                if let Some(allowed) = bad_margin(m) {
                    return Err(err(format!("{field}: {allowed}")));
                }
            }
        }
        let t = &file.trajectory;
        if t.steps == 0 || t.steps > 100_000 {
            return Err(err(format!(
                "field `trajectory.steps` = {}: allowed 1 ..= 100000",
                t.steps
            )));
        }
        if !(t.rel_tol.is_finite() && t.rel_tol > 0.0 && t.rel_tol < 1.0) {
            return Err(err(format!(
                "field `trajectory.rel_tol` = {}: allowed (0, 1)",
                t.rel_tol
            )));
        }
        for q in &t.quantities {
            if Quantity::from_name(q).is_none() {
                return Err(err(format!(
                    "field `trajectory.quantities` has {q:?}: allowed {}",
                    Quantity::ALL
                        .iter()
                        .map(|q| q.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        }
        let tolerances = match &file.tolerances {
            Some(p) => Tolerances::load(&dir.join(p))?,
            None => Tolerances::default(),
        };
        Ok(GateSpec {
            path: path.to_path_buf(),
            baselines: dir.join(&file.baselines),
            file,
            scenes,
            tolerances,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_gate_file_is_valid() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../decks/gate/gate.toml");
        let g = GateSpec::load(&p).unwrap();
        assert!(!g.scenes.is_empty());
        assert!(g.file.scene.iter().all(|s| s.seeds.len() >= 3));
    }

    #[test]
    fn bad_gate_files_name_field_value_and_range() {
        let dir = tempfile::tempdir().unwrap();
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../decks/gate");
        for f in std::fs::read_dir(&src).unwrap() {
            let f = f.unwrap().path();
            if f.extension().is_some_and(|e| e == "toml") {
                std::fs::copy(&f, dir.path().join(f.file_name().unwrap())).unwrap();
            }
        }
        let good = std::fs::read_to_string(src.join("gate.toml")).unwrap();
        let check = |text: String, want: &[&str]| {
            let p = dir.path().join("bad.toml");
            std::fs::write(&p, text).unwrap();
            let e = GateSpec::load(&p).unwrap_err().to_string();
            for w in want {
                assert!(e.contains(w), "{e:?} lacks {w:?}");
            }
        };
        check(
            good.replace("workers = 2", "workers = 0"),
            &["bad.toml", "`workers` = 0", "1 ..= 64"],
        );
        check(
            good.replace("rel_tol = ", "rel_tol = 7 #"),
            &["`trajectory.rel_tol` = 7", "(0, 1)"],
        );
        check(
            good.replace("[extra.sliding]", "[extra.Z]"),
            &["extra.Z", "allowed"],
        );
        check(good.replace("[[scene]]", "[[scenes]]"), &["bad.toml"]);
        check(
            good.replacen("seeds = [1, 2, 3, 4]", "seeds = [1, 2, 99]", 1),
            &[
                "`scene[0].paired.seeds` = [1, 2, 99]",
                "at least 3 distinct seeds",
            ],
        );
        check(
            good.replacen("to = 0.2", "to = 9.0", 1),
            &["`scene[0].paired.to` = 9", "shear.strain = 2"],
        );
        check(
            good.replacen(
                "\n[scene.margins]\n",
                "\n[scene.margins]\nonset = { rel = 0.1 }\n",
                1,
            ),
            &[
                "`scene[0].margins.onset`",
                "allowed one of the judged quantities",
            ],
        );
        check(
            good.replacen(
                "\n[scene.margins]\n",
                "\n[scene.margins]\nZ = { rel = 0.1 }\n",
                2,
            )
            .replacen(
                "\n[scene.margins]\nZ = { rel = 0.1 }\n",
                "\n[scene.margins]\n",
                1,
            ),
            &["`scene[1].margins.Z`", "\"Z\" is in scene[1].skip"],
        );
        check(
            good.replacen("T = { rel = 0.20,", "T = { rel = -1,", 1),
            &[
                "`scene[0].margins.T`: rel = -1",
                "allowed finite values >= 0",
            ],
        );
        check(
            good.replacen("rel = 0.001", "rel = 0", 1),
            &["`scene[0].paired.rel` = 0", "(0, 1)"],
        );
        check(
            good.replacen(
                "\n[scene.prepared]\n",
                "\n[scene.prepared]\nZ = { rel = 0.1 }\n",
                1,
            ),
            &[
                "`scene[0].prepared.Z`",
                "\"Z\" is not a prepared-state quantity",
                "allowed z0, p0, relax_time",
            ],
        );
        check(
            good.replacen("z0 = { rel = 0.076", "z0 = { rel = -0.5", 1),
            &[
                "`scene[0].prepared.z0`: rel = -0.5",
                "allowed finite values >= 0, not both 0",
            ],
        );
        check(
            good.replacen("relax_time = { rel = 0.014", "relax_time = { rel = nan", 1),
            &[
                "`scene[1].prepared.relax_time`: rel = NaN",
                "allowed finite",
            ],
        );
        check(
            good.replacen("\"eel\", \"ekin\"]", "\"eel\", \"bogus\"]", 1),
            &["`scene[0].paired.quantities` has \"bogus\"", "allowed"],
        );
    }
}
