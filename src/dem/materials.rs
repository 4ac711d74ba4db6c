//! Material pair constants, precomputed once per pair of materials:
//!
//! 1/Y* = (1-nu1^2)/E1 + (1-nu2^2)/E2,  1/G* = 2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2,
//! beta = ln(e) / sqrt(ln^2(e) + pi^2)  (restitution e of the pair),
//! friction and rolling friction of the pair: the mean of the two, unless overridden.

use anyhow::Result;
use serde::Deserialize;
use std::collections::BTreeMap;

/// A material of the case (`materials.<name>`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E [Pa].
    pub youngs_modulus: f64,
    /// Poisson ratio nu [-].
    pub poisson_ratio: f64,
    /// Coefficient of normal restitution e in (0, 1].
    pub restitution: f64,
    /// Coulomb sliding friction mu.
    pub friction: f64,
    /// Rolling friction coefficient mu_r (used only when a rolling model is configured).
    #[serde(default)]
    pub rolling_friction: f64,
    /// Density [kg/m^3] (walls may leave it out).
    #[serde(default)]
    pub density: Option<f64>,
}

/// Restitution/friction for a particular material pair, overriding the mixing rule.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairOverride {
    pub materials: [String; 2],
    #[serde(default)]
    pub restitution: Option<f64>,
    #[serde(default)]
    pub friction: Option<f64>,
    #[serde(default)]
    pub rolling_friction: Option<f64>,
}

/// Constants of one material pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairMaterial {
    /// Effective Young's modulus Y* [Pa].
    pub y_eff: f64,
    /// Effective shear modulus G* [Pa].
    pub g_eff: f64,
    /// Restitution of the pair.
    pub restitution: f64,
    /// beta = ln(e)/sqrt(ln^2 e + pi^2) (<= 0).
    pub beta: f64,
    /// Sliding friction coefficient.
    pub mu: f64,
    /// Rolling friction coefficient.
    pub mu_r: f64,
    /// sqrt(St / Sn) = sqrt(4 G* / Y*): Hertz-Mindlin's tangential damping is the normal one
    /// times this (both scale with sqrt(R* dn)), which saves a square root per contact.
    pub st_sn_sqrt: f64,
}

/// 1/Y* = (1-nu1^2)/E1 + (1-nu2^2)/E2 (VALIDATION.md, contact mechanics).
pub fn effective_youngs(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)
}

/// 1/G* = 2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2.
pub fn effective_shear(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    1.0 / (2.0 * (2.0 - nu1) * (1.0 + nu1) / e1 + 2.0 * (2.0 - nu2) * (1.0 + nu2) / e2)
}

/// beta = ln(e) / sqrt(ln^2(e) + pi^2): the damping factor that reproduces restitution e.
pub fn restitution_beta(e: f64) -> f64 {
    let l = e.ln();
    l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

/// An n x n table of pair constants, materials indexed in the order of `names`.
#[derive(Debug, Clone)]
pub struct MaterialTable {
    pub names: Vec<String>,
    pub density: Vec<Option<f64>>,
    n: usize,
    pairs: Vec<PairMaterial>,
}

impl MaterialTable {
    /// The table of the case's materials (names in `BTreeMap` order) and pair overrides
    /// (validated: every name exists).
    pub fn new(
        materials: &BTreeMap<String, Material>,
        overrides: &[PairOverride],
    ) -> Result<MaterialTable> {
        let names: Vec<String> = materials.keys().cloned().collect();
        let mats: Vec<_> = materials.values().collect();
        let n = names.len();
        let mut pairs = Vec::with_capacity(n * n);
        for a in &mats {
            for b in &mats {
                let e = 0.5 * (a.restitution + b.restitution);
                let y_eff = effective_youngs(
                    a.youngs_modulus,
                    a.poisson_ratio,
                    b.youngs_modulus,
                    b.poisson_ratio,
                );
                let g_eff = effective_shear(
                    a.youngs_modulus,
                    a.poisson_ratio,
                    b.youngs_modulus,
                    b.poisson_ratio,
                );
                pairs.push(PairMaterial {
                    y_eff,
                    g_eff,
                    st_sn_sqrt: (4.0 * g_eff / y_eff).sqrt(),
                    restitution: e,
                    beta: restitution_beta(e),
                    mu: 0.5 * (a.friction + b.friction),
                    mu_r: 0.5 * (a.rolling_friction + b.rolling_friction),
                });
            }
        }
        let mut t = MaterialTable {
            density: mats.iter().map(|m| m.density).collect(),
            names,
            n,
            pairs,
        };
        for o in overrides {
            let i = t.index(&o.materials[0]).expect("validated");
            let j = t.index(&o.materials[1]).expect("validated");
            for (p, q) in [(i, j), (j, i)] {
                let pm = &mut t.pairs[p * n + q];
                if let Some(e) = o.restitution {
                    pm.restitution = e;
                    pm.beta = restitution_beta(e);
                }
                if let Some(mu) = o.friction {
                    pm.mu = mu;
                }
                if let Some(mur) = o.rolling_friction {
                    pm.mu_r = mur;
                }
            }
        }
        Ok(t)
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    #[inline(always)]
    pub fn pair(&self, a: usize, b: usize) -> &PairMaterial {
        &self.pairs[a * self.n + b]
    }
}
