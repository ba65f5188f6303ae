//! Equivalence margins of the comparator, kept as data: `reference/tolerances.toml` (embedded as
//! [`Tolerances::default`]) or a user file of the same shape ([`Tolerances::load`]). Every margin
//! is in the units of its quantity (all dimensionless, see the series crate).

use crate::CompareError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The embedded default tolerances file.
pub const DEFAULT_TOLERANCES: &str = include_str!("../../../reference/tolerances.toml");

/// Names of the steady-state quantities the comparator judges.
pub const STEADY_QUANTITIES: [&str; 6] = ["Z", "p", "T", "mu_eff", "Z_rel_sigma", "p_rel_sigma"];

/// Steady quantities of the contact law the comparator also judges when the tolerances give
/// them a margin (series columns `erot_frac`, `ft_fn`, `sliding`); the tolerances file makes
/// them informational (`required = false`), so they decide a suite's row where the suite lists
/// them and nothing else. Apart from [`STEADY_QUANTITIES`] so that the gate, which judges
/// `sliding` itself (`extra.sliding`), may still name it.
pub const CONTACT_QUANTITIES: [&str; 3] = ["erot_frac", "ft_fn", "sliding"];

/// Equivalence margin of one quantity: max(abs, rel * |reference mean|).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Margin {
    #[serde(default)]
    pub rel: f64,
    #[serde(default)]
    pub abs: f64,
    #[serde(default = "yes")]
    pub required: bool,
}

fn yes() -> bool {
    true
}

fn fluid_rel_sigma_p() -> f64 {
    0.01
}

impl Margin {
    /// The margin for a reference value `mean` (the average of the two sides' means).
    pub fn at(&self, mean: f64) -> f64 {
        self.abs.max(self.rel * mean.abs())
    }
}

/// Solidification-onset settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OnsetTol {
    /// Critical coordination number crossed at the onset.
    pub zc: f64,
    /// Margin on the onset-strain difference (also used for the fluctuation-drop event).
    pub abs: f64,
    /// Window sigma_p/p below which a window counts as solid, for the fluctuation-drop event.
    #[serde(default = "fluid_rel_sigma_p")]
    pub fluid_rel_sigma_p: f64,
    #[serde(default = "yes")]
    pub required: bool,
}

/// Transient-band settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransientTol {
    /// Band half-width in window standard deviations (single run per side).
    pub band_sigmas: f64,
    /// Share of windows that must be within bands for the transient to "agree".
    pub min_share: f64,
    #[serde(default)]
    pub required: bool,
}

/// All comparator tolerances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// Level of each one-sided test, in (0, 0.5).
    pub alpha: f64,
    pub steady: BTreeMap<String, Margin>,
    pub onset: OnsetTol,
    pub transient: TransientTol,
}

impl Default for Tolerances {
    /// The embedded `reference/tolerances.toml`.
    fn default() -> Self {
        Tolerances::parse(
            Path::new("reference/tolerances.toml (embedded)"),
            DEFAULT_TOLERANCES,
        )
        .expect("embedded reference/tolerances.toml is valid (checked by a test)")
    }
}

impl Tolerances {
    /// Read and validate a tolerances file.
    pub fn load(path: &Path) -> Result<Tolerances, CompareError> {
        let text = std::fs::read_to_string(path).map_err(|e| CompareError::Tolerances {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Tolerances::parse(path, &text)
    }

    /// Parse and validate tolerances text; `path` only names the source in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Tolerances, CompareError> {
        let err = |message: String| CompareError::Tolerances {
            path: path.to_path_buf(),
            message,
        };
        let t: Tolerances = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        if !(t.alpha > 0.0 && t.alpha < 0.5) {
            return Err(err(format!(
                "field `alpha` = {}: allowed range is (0, 0.5)",
                t.alpha
            )));
        }
        for (name, m) in &t.steady {
            if !STEADY_QUANTITIES.contains(&name.as_str())
                && !CONTACT_QUANTITIES.contains(&name.as_str())
            {
                return Err(err(format!(
                    "table `steady.{name}`: unknown quantity; allowed: {}, {}",
                    STEADY_QUANTITIES.join(", "),
                    CONTACT_QUANTITIES.join(", ")
                )));
            }
            for (f, v) in [("rel", m.rel), ("abs", m.abs)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(err(format!(
                        "field `steady.{name}.{f}` = {v}: allowed range is [0, inf)"
                    )));
                }
            }
            if m.rel == 0.0 && m.abs == 0.0 {
                return Err(err(format!(
                    "table `steady.{name}`: `rel` and `abs` are both 0; a margin must be positive"
                )));
            }
        }
        for name in ["Z", "p"] {
            if !t.steady.contains_key(name) {
                return Err(err(format!("table `steady.{name}` is missing (required)")));
            }
        }
        if !(t.onset.zc.is_finite() && t.onset.zc > 0.0 && t.onset.zc < 12.0) {
            return Err(err(format!(
                "field `onset.zc` = {}: allowed range is (0, 12)",
                t.onset.zc
            )));
        }
        if !(t.onset.abs.is_finite() && t.onset.abs > 0.0) {
            return Err(err(format!(
                "field `onset.abs` = {}: allowed range is (0, inf)",
                t.onset.abs
            )));
        }
        if !(t.onset.fluid_rel_sigma_p.is_finite() && t.onset.fluid_rel_sigma_p > 0.0) {
            return Err(err(format!(
                "field `onset.fluid_rel_sigma_p` = {}: allowed range is (0, inf)",
                t.onset.fluid_rel_sigma_p
            )));
        }
        if !(t.transient.band_sigmas.is_finite() && t.transient.band_sigmas >= 0.0) {
            return Err(err(format!(
                "field `transient.band_sigmas` = {}: allowed range is [0, inf)",
                t.transient.band_sigmas
            )));
        }
        if !(t.transient.min_share > 0.0 && t.transient.min_share <= 1.0) {
            return Err(err(format!(
                "field `transient.min_share` = {}: allowed range is (0, 1]",
                t.transient.min_share
            )));
        }
        Ok(t)
    }

    /// Margin of a steady quantity, if configured.
    pub fn margin(&self, name: &str) -> Option<&Margin> {
        self.steady.get(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_defaults_parse() {
        let t = Tolerances::default();
        assert_eq!(t.alpha, 0.05);
        assert!(t.steady["Z"].required);
        assert!((t.onset.zc - 4.6).abs() < 1e-12);
        assert!((t.steady["Z"].at(4.6) - 0.092).abs() < 1e-12);
        assert_eq!(t.steady["Z"].at(0.1), 0.02);
    }

    #[test]
    fn bad_values_name_field_value_and_range() {
        let p = Path::new("t.toml");
        let e = Tolerances::parse(
            p,
            &DEFAULT_TOLERANCES.replace("alpha = 0.05", "alpha = 0.7"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("t.toml") && e.contains("`alpha` = 0.7") && e.contains("(0, 0.5)"),
            "{e}"
        );
        let e = Tolerances::parse(p, &DEFAULT_TOLERANCES.replace("[steady.T]", "[steady.Q]"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("steady.Q") && e.contains("allowed"), "{e}");
        let e = Tolerances::parse(p, "alpha = ").unwrap_err().to_string();
        assert!(e.contains("t.toml"), "{e}");
    }
}
