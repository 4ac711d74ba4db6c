//! CDT (constant directional torque) rolling resistance:
//!   M_r = -mu_r R* F_n w_r / |w_r|
//! with w_r the rolling velocity (`rolling_velocity`).

use super::{rolling_velocity, RollingLaw};
use crate::dem::contact::{ContactInput, V3};
use crate::dem::materials::PairMaterial;
use anyhow::Result;
use serde::Deserialize;

/// `"rolling": {"model": "cdt"}`: no parameters (mu_r from the materials).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CdtSpec {}

impl CdtSpec {
    pub(super) fn validate(&self) -> Result<()> {
        Ok(())
    }
    pub(super) fn build(&self) -> Cdt {
        Cdt
    }
}

/// Constant directional torque.
#[derive(Debug, Clone, Copy, Default)]
pub struct Cdt;

/// CDT torque magnitude mu_r R* F_n.
#[inline(always)]
pub fn cdt_torque_magnitude(mu_r: f64, r_eff: f64, fn_total: f64) -> f64 {
    mu_r * r_eff * fn_total.max(0.0)
}

impl RollingLaw for Cdt {
    const ACTIVE: bool = true;
    const HISTORY: bool = false;
    #[inline(always)]
    fn torque(
        &self,
        pm: &PairMaterial,
        c: &ContactInput,
        fn_total: f64,
        _: f64,
        _: &mut V3,
        _: f64,
    ) -> V3 {
        let wr = rolling_velocity(c);
        let w = wr.norm();
        if w > 0.0 {
            -wr * (cdt_torque_magnitude(pm.mu_r, c.r_eff, fn_total) / w)
        } else {
            V3::zeros()
        }
    }
}
