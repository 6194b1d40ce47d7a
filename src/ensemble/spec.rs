//! The ensemble spec (`flip ensemble SPEC.json`): a base scene, the
//! parameters drawn per member and where each lands in the scene, the
//! fixed overrides, what each member keeps and which maps the reduction
//! writes. Read once, checked whole, every error naming its field.

use super::EnsembleError;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Most members one ensemble plans (a folder per member).
pub const MAX_MEMBERS: u32 = 100_000;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    pub version: u32,
    /// Base scene, relative to the spec file.
    pub scene: PathBuf,
    pub members: u32,
    /// Seeds the draws: the same seed gives the same members.
    pub seed: u64,
    #[serde(default)]
    pub sampling: Sampling,
    pub parameters: Vec<Parameter>,
    /// Fixed overrides for every member: JSON pointer -> value.
    #[serde(default)]
    pub set: BTreeMap<String, Value>,
    #[serde(default)]
    pub keep: Keep,
    #[serde(default)]
    pub maps: Maps,
}

/// How the members' points in parameter space are drawn.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Independent draws.
    MonteCarlo,
    /// One draw per stratum of 1/members probability in every parameter
    /// (McKay et al. 1979): covers each range evenly with few members.
    #[default]
    LatinHypercube,
}

/// What a finished member keeps on disk.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Keep {
    /// Its `flood/` folder and its record; the cache's frames are freed.
    #[default]
    Flood,
    /// Its whole cache.
    Cache,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    pub name: String,
    /// JSON pointer (RFC 6901) into the scene: `/physics/manning_n`.
    pub path: String,
    pub distribution: Distribution,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    Uniform {
        min: f64,
        max: f64,
    },
    /// Normal, optionally truncated to [min, max] (drawn inside it, not
    /// clipped to it).
    Normal {
        mean: f64,
        sd: f64,
        #[serde(default)]
        min: Option<f64>,
        #[serde(default)]
        max: Option<f64>,
    },
    /// Listed values (any JSON), with relative weights (equal by default).
    Discrete {
        values: Vec<Value>,
        #[serde(default)]
        weights: Option<Vec<f64>>,
    },
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Maps {
    /// P(max depth > d) is mapped for each d, m.
    #[serde(default = "default_depths")]
    pub depths: Vec<f64>,
    /// Quantiles of max depth and arrival time, each in (0, 1).
    #[serde(default = "default_quantiles")]
    pub quantiles: Vec<f64>,
}

fn default_depths() -> Vec<f64> {
    vec![0.1, 0.5, 1.0]
}

fn default_quantiles() -> Vec<f64> {
    vec![0.05, 0.5, 0.95]
}

impl Default for Maps {
    fn default() -> Self {
        Maps {
            depths: default_depths(),
            quantiles: default_quantiles(),
        }
    }
}

impl Spec {
    /// Reads, parses and checks the spec file.
    pub fn load(path: &Path) -> Result<Spec, EnsembleError> {
        let text = std::fs::read_to_string(path).map_err(|source| EnsembleError::Io {
            path: path.to_owned(),
            source,
        })?;
        let de = &mut serde_json::Deserializer::from_str(&text);
        let spec: Spec = serde_path_to_error::deserialize(de).map_err(|e| {
            let field = e.path().to_string();
            EnsembleError::Spec {
                path: path.to_owned(),
                field: if field == "." {
                    "(top level)".into()
                } else {
                    field
                },
                message: e.into_inner().to_string(),
            }
        })?;
        spec.check(path)?;
        Ok(spec)
    }

    /// What the types cannot say: counts, ranges, weights, names, pointers.
    pub fn check(&self, path: &Path) -> Result<(), EnsembleError> {
        let bad = |field: String, message: String| EnsembleError::Spec {
            path: path.to_owned(),
            field,
            message,
        };
        if self.version != 1 {
            return Err(bad(
                "version".into(),
                format!("{} is not a known version (1)", self.version),
            ));
        }
        if self.members == 0 || self.members > MAX_MEMBERS {
            return Err(bad(
                "members".into(),
                format!("{} is outside 1..={MAX_MEMBERS}", self.members),
            ));
        }
        let mut names = std::collections::BTreeSet::new();
        let mut paths = std::collections::BTreeSet::new();
        for (i, p) in self.parameters.iter().enumerate() {
            let at = |f: &str| format!("parameters[{i}].{f}");
            if p.name.is_empty()
                || !p
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(bad(
                    at("name"),
                    format!("{:?} must be letters, digits, _ or -", p.name),
                ));
            }
            if !names.insert(p.name.clone()) {
                return Err(bad(at("name"), format!("{:?} is named twice", p.name)));
            }
            if !p.path.starts_with('/') {
                return Err(bad(
                    at("path"),
                    format!("{:?} is not a JSON pointer (it starts with /)", p.path),
                ));
            }
            if !paths.insert(p.path.clone()) || self.set.contains_key(&p.path) {
                return Err(bad(at("path"), format!("{} is set twice", p.path)));
            }
            check_distribution(&p.distribution).map_err(|m| bad(at("distribution"), m))?;
        }
        for k in self.set.keys() {
            if !k.starts_with('/') {
                return Err(bad(
                    format!("set.{k}"),
                    "is not a JSON pointer (it starts with /)".into(),
                ));
            }
        }
        for (i, d) in self.maps.depths.iter().enumerate() {
            if !(d.is_finite() && *d >= 0.0) {
                return Err(bad(
                    format!("maps.depths[{i}]"),
                    format!("{d} is not a depth >= 0"),
                ));
            }
        }
        for (i, q) in self.maps.quantiles.iter().enumerate() {
            if !(*q > 0.0 && *q < 1.0) {
                return Err(bad(
                    format!("maps.quantiles[{i}]"),
                    format!("{q} is not inside (0, 1)"),
                ));
            }
        }
        Ok(())
    }
}

fn check_distribution(d: &Distribution) -> Result<(), String> {
    let finite = |v: f64, name: &str| {
        if v.is_finite() {
            Ok(())
        } else {
            Err(format!("{name} {v} is not a finite number"))
        }
    };
    match d {
        Distribution::Uniform { min, max } => {
            finite(*min, "min")?;
            finite(*max, "max")?;
            if min > max {
                return Err(format!("min {min} is above max {max}"));
            }
        }
        Distribution::Normal { mean, sd, min, max } => {
            finite(*mean, "mean")?;
            if !(sd.is_finite() && *sd > 0.0) {
                return Err(format!("sd {sd} is not > 0"));
            }
            let lo = min.unwrap_or(f64::NEG_INFINITY);
            let hi = max.unwrap_or(f64::INFINITY);
            if lo >= hi {
                return Err(format!("min {lo} is not below max {hi}"));
            }
            let (a, b) = super::sample::normal_mass(*mean, *sd, lo, hi);
            if b - a < 1e-9 {
                return Err(format!(
                    "[{lo}, {hi}] holds no probability of a normal of mean {mean} and sd {sd}"
                ));
            }
        }
        Distribution::Discrete { values, weights } => {
            if values.is_empty() {
                return Err("values is empty".into());
            }
            if let Some(w) = weights {
                if w.len() != values.len() {
                    return Err(format!("{} weights for {} values", w.len(), values.len()));
                }
                if w.iter().any(|x| !(x.is_finite() && *x >= 0.0)) || w.iter().sum::<f64>() <= 0.0 {
                    return Err("weights must be >= 0 with a positive sum".into());
                }
            }
        }
    }
    Ok(())
}
