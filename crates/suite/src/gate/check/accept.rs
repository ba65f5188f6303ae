//! Accepting new baselines ([`accept`]): the deliberate act, with its reason and provenance.

use super::*;

/// Result of [`accept`]: per scene, what the gate said before the new baseline was stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Accepted {
    pub scene: String,
    pub dir: String,
    pub gate_before: String,
    pub peers: Vec<String>,
}

/// Store the current runs as the new baselines, recording why. `peers`: also run the scenes'
/// peer codes (from the same prepared specimens) and store their ensembles; otherwise stored
/// peer ensembles are kept when the scene is unchanged.
pub fn accept(
    spec: &GateSpec,
    opts: &GateOptions,
    why: &str,
    who: Option<String>,
    peers: bool,
) -> Result<Vec<Accepted>, GateError> {
    let why = why.trim();
    if why.len() < 8 {
        return Err(GateError::Input(format!(
            "--why {why:?}: allowed a reason of at least 8 characters (what changed and why the new physics is right)"
        )));
    }
    if opts.inject.is_some() {
        return Err(GateError::Input(
            "--inject cannot be used with accept: a deliberate fault is never a baseline".into(),
        ));
    }
    let w = workers(spec, opts)?;
    let who = who.unwrap_or_else(baseline::who);
    let commit = granshear_engine::run::git_commit();
    let build = granshear_series::build::build();
    // The tree the binary was built from; the tree now when the build did not record it.
    let dirty = build.git_dirty.unwrap_or_else(baseline::git_dirty);
    let now = baseline::utc_now();
    let mut out = Vec::new();
    for (gs, scene) in spec.file.scene.iter().zip(&spec.scenes) {
        let ts = Instant::now();
        let results = run_ensemble(scene, &gs.seeds, opts, w);
        let mut dirs = Vec::new();
        for (k, r) in results.iter().enumerate() {
            match r {
                Ok(d) => dirs.push((gs.seeds[k], d.clone())),
                Err(e) => {
                    return Err(GateError::Input(format!(
                        "scene {}: {e}; nothing accepted",
                        scene.name
                    )))
                }
            }
        }
        let previous = baseline::load(&spec.baselines, &scene.name)?;
        let gate_before = match &previous {
            None => "no previous baseline".to_string(),
            Some(b) => match stale_check(gs, scene, b) {
                Err(e) => format!("previous baseline not comparable: {e}"),
                Ok(()) => match judge_scene(spec, gs, scene, b, results.clone(), None, ts, 1) {
                    Ok(r) if r.pass => "pass".into(),
                    Ok(r) => format!("fail: {}", r.failures.join("; ")),
                    // e.g. a baseline stored before the paired transient, without its specimens
                    Err(e @ GateError::Baseline { .. }) => {
                        format!("previous baseline not comparable: {e}")
                    }
                    Err(e) => return Err(e),
                },
            },
        };
        let sdir = baseline::scene_dir(&spec.baselines, &scene.name);
        let meta = read_run(&dirs[0].1)?.meta;
        let mut keep = vec![spec.file.trajectory.seed];
        keep.extend(gs.paired.iter().flat_map(|p| p.seeds.iter().copied()));
        let runs = baseline::store_ensemble(&sdir, "granshear", &dirs, &keep)?;
        let gprov = SourceProvenance {
            code: "granshear".into(),
            code_version: meta
                .as_ref()
                .map(|m| m.code_version.clone())
                .unwrap_or_default(),
            git_commit: commit.clone(),
            git_dirty: dirty,
            build: meta.as_ref().and_then(|m| m.build.clone()),
            accepted_at: now.clone(),
            accepted_by: who.clone(),
            why: why.to_string(),
            runs,
        };
        let mut peer_prov = std::collections::BTreeMap::new();
        let mut peer_names = Vec::new();
        for code_name in &gs.peers {
            let code = granshear_peers::Code::from_name(code_name)
                .ok_or_else(|| GateError::Input(format!("unknown peer {code_name:?}")))?;
            if peers {
                let mut pdirs = Vec::new();
                let mut version = String::new();
                for (seed, gdir) in &dirs {
                    let sc = seed_scene(scene, *seed, None);
                    let pout = opts
                        .work
                        .join(&scene.name)
                        .join(format!("{code_name}-seed-{seed}"));
                    let m = granshear_peers::run_external(
                        &sc,
                        code,
                        &pout,
                        &granshear_peers::ExternalOptions {
                            from: granshear_peers::StartFrom::Specimen(gdir.join("specimen.json")),
                            progress: false,
                            threads: None,
                            timeout: None,
                            ranks: 1,
                        },
                    )?;
                    version = m.code_version.clone();
                    if opts.progress {
                        eprintln!("gate: {} {code_name} seed {seed} done", scene.name);
                    }
                    pdirs.push((*seed, pout));
                }
                let runs = baseline::store_ensemble(&sdir, code_name, &pdirs, &[])?;
                peer_prov.insert(
                    code_name.clone(),
                    SourceProvenance {
                        code: code_name.clone(),
                        code_version: version,
                        git_commit: commit.clone(),
                        git_dirty: dirty,
                        build: Some(build.clone()),
                        accepted_at: now.clone(),
                        accepted_by: who.clone(),
                        why: why.to_string(),
                        runs,
                    },
                );
                peer_names.push(format!("{code_name} (new)"));
            } else if let Some(prev) = previous
                .as_ref()
                .filter(|b| {
                    b.provenance.scene_hash == scene.hash() && b.provenance.seeds == gs.seeds
                })
                .and_then(|b| b.provenance.peers.get(code_name))
            {
                peer_prov.insert(code_name.clone(), prev.clone());
                peer_names.push(format!("{code_name} (kept from {})", prev.accepted_at));
            }
        }
        let prov = Provenance {
            scene: scene.name.clone(),
            scene_file: gs.file.display().to_string(),
            scene_hash: scene.hash(),
            seeds: gs.seeds.clone(),
            trajectory_seed: spec.file.trajectory.seed,
            granshear: gprov,
            peers: peer_prov,
        };
        baseline::write_provenance(&sdir, &prov)?;
        baseline::append_history(
            &sdir,
            &HistoryEntry {
                accepted_at: now.clone(),
                accepted_by: who.clone(),
                why: why.to_string(),
                code: "granshear".into(),
                git_commit: commit.clone(),
                git_dirty: dirty,
                scene_hash: scene.hash(),
                seeds: gs.seeds.clone(),
                gate_before: gate_before.clone(),
            },
        )?;
        out.push(Accepted {
            scene: scene.name.clone(),
            dir: sdir.display().to_string(),
            gate_before,
            peers: peer_names,
        });
    }
    Ok(out)
}
