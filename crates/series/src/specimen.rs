//! The **prepared specimen** file (`specimen.json`): the state at the end of the three-step
//! preparation (positions, velocities, spins, contact history), so that shear runs at several
//! rates, and the peer decks, start from exactly the same packing.
//!
//! Conventions: the scene's own units (the shipped scenes: d = rho_p = k_n = 1). The box is
//! orthogonal, `[0, lx) x [0, ly) x [0, lz)`, positions wrapped into it; flow is x, gradient z,
//! vorticity y. `le_offset` is the Lees-Edwards image offset along x of the image above
//! (always 0 at the end of preparation). Tangential springs `shear` are the stored tangential
//! displacement delta_t of contact (i, j), i < j, as a vector in the tangent plane, in the sense
//! that the force on i is -k_t delta_t (before the Coulomb cap).

use crate::{atomic_write, SeriesError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Version of the specimen format.
pub const SPECIMEN_VERSION: u32 = 1;

/// One contact with tangential history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    pub i: u32,
    pub j: u32,
    /// Image shift of j relative to i, in box lengths along x, y, z (-1, 0 or 1 each).
    pub image: [i8; 3],
    pub shear: [f64; 3],
}

/// A prepared specimen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Specimen {
    pub format_version: u32,
    /// `granshear_scene::Scene::preparation_hash` of the scene that produced it.
    pub preparation_hash: String,
    /// Scene name that produced it (information only).
    pub scene_name: String,
    pub seed: u64,
    /// Box edges.
    pub lx: f64,
    pub ly: f64,
    pub lz: f64,
    pub le_offset: f64,
    /// Diameter and mass of each particle.
    pub diameter: Vec<f64>,
    pub mass: Vec<f64>,
    pub pos: Vec<[f64; 3]>,
    pub vel: Vec<[f64; 3]>,
    /// Angular velocities.
    pub omega: Vec<[f64; 3]>,
    pub contacts: Vec<ContactHistory>,
    /// Measured at the end of preparation (dimensionless): Z0 and p0* (paper, Table 1).
    pub z0: f64,
    pub p0: f64,
    /// Kinetic energy per particle at the end, / (k_n d^2).
    pub ke_final: f64,
    /// Preparation time spent in each stage (t*): gas, compression, relaxation.
    pub stage_times: [f64; 3],
    /// Wall seconds the preparation took.
    pub wall_time_s: f64,
}

impl Specimen {
    /// A hand-built specimen of `n` particles at rest at the origin, of one diameter and mass,
    /// in a box of edges `l`, with no contact history and no preparation record (tests and
    /// the peers' conversion checks set the positions and velocities they need).
    pub fn at_rest(scene_name: &str, n: usize, l: [f64; 3], diameter: f64, mass: f64) -> Specimen {
        Specimen {
            format_version: SPECIMEN_VERSION,
            preparation_hash: String::new(),
            scene_name: scene_name.into(),
            seed: 0,
            lx: l[0],
            ly: l[1],
            lz: l[2],
            le_offset: 0.0,
            diameter: vec![diameter; n],
            mass: vec![mass; n],
            pos: vec![[0.0; 3]; n],
            vel: vec![[0.0; 3]; n],
            omega: vec![[0.0; 3]; n],
            contacts: Vec::new(),
            z0: 0.0,
            p0: 0.0,
            ke_final: 0.0,
            stage_times: [0.0; 3],
            wall_time_s: 0.0,
        }
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Write atomically as JSON.
    pub fn write(&self, path: &Path) -> Result<(), SeriesError> {
        let text = serde_json::to_string(self).map_err(|e| SeriesError::Meta {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        atomic_write(path, text.as_bytes())
    }

    /// Read and check consistency (array lengths, version).
    pub fn read(path: &Path) -> Result<Specimen, SeriesError> {
        let err = |message: String| SeriesError::Specimen {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|error| SeriesError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let s: Specimen = serde_json::from_str(&text).map_err(|e| err(e.to_string()))?;
        if s.format_version != SPECIMEN_VERSION {
            return Err(err(format!(
                "specimen format_version {} is not the supported {SPECIMEN_VERSION}",
                s.format_version
            )));
        }
        let n = s.pos.len();
        if s.vel.len() != n || s.omega.len() != n || s.diameter.len() != n || s.mass.len() != n {
            return Err(err("per-particle arrays have different lengths".into()));
        }
        if let Some(c) = s
            .contacts
            .iter()
            .find(|c| c.i as usize >= n || c.j as usize >= n)
        {
            return Err(err(format!(
                "contact ({}, {}) names a particle beyond N = {n}",
                c.i, c.j
            )));
        }
        Ok(s)
    }
}
