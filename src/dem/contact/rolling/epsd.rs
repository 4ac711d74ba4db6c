//! EPSD (elastic-plastic spring-dashpot, Ai et al. 2011, Powder Technol. 206) rolling
//! resistance:
//!   k_r = 2.25 k_n mu_r^2 R*^2  (k_n the normal tangent stiffness dF_n/d(dn))
//!   M_k <- M_k - k_r w_r dt,  |M_k| <= mu_r R* F_n  (full mobilisation: plastic)
//!   M_d = -eta_r 2 sqrt(I_r k_r) w_r while not fully mobilised, with I_r ~ (7/5) m* R*^2
//!   M_r = M_k + M_d

use super::cdt::cdt_torque_magnitude;
use super::{rolling_velocity, RollingLaw};
use crate::dem::contact::{rotate_into_plane, ContactInput, V3};
use crate::dem::materials::PairMaterial;
use crate::dem::spec::non_negative;
use anyhow::Result;
use serde::Deserialize;

/// `"rolling": {"model": "epsd", "damping_ratio": ...}`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpsdSpec {
    /// Viscous damping ratio of the rolling dashpot (0: none).
    #[serde(default)]
    pub damping_ratio: f64,
}

impl EpsdSpec {
    pub(super) fn validate(&self) -> Result<()> {
        non_negative("rolling.damping_ratio", self.damping_ratio)
    }
    pub(super) fn build(&self) -> Epsd {
        Epsd {
            damping_ratio: self.damping_ratio,
        }
    }
}

/// Elastic-plastic spring-dashpot rolling resistance.
#[derive(Debug, Clone, Copy, Default)]
pub struct Epsd {
    /// Viscous damping ratio eta_r of the rolling dashpot.
    pub damping_ratio: f64,
}

/// EPSD rolling stiffness k_r = 2.25 k_n mu_r^2 R*^2.
#[inline(always)]
pub fn epsd_stiffness(kn: f64, mu_r: f64, r_eff: f64) -> f64 {
    2.25 * kn * mu_r * mu_r * r_eff * r_eff
}

impl RollingLaw for Epsd {
    const ACTIVE: bool = true;
    const HISTORY: bool = true;
    #[inline(always)]
    fn torque(
        &self,
        pm: &PairMaterial,
        c: &ContactInput,
        fn_total: f64,
        kn: f64,
        roll: &mut V3,
        dt: f64,
    ) -> V3 {
        let wr = rolling_velocity(c);
        let kr = epsd_stiffness(kn, pm.mu_r, c.r_eff);
        // rotate the spring torque with the contact frame, then load it
        rotate_into_plane(roll, &c.n);
        *roll -= wr * (kr * dt);
        let mmax = cdt_torque_magnitude(pm.mu_r, c.r_eff, fn_total);
        let m2 = roll.norm_squared();
        if m2 > mmax * mmax {
            // full mobilisation: plastic, no dashpot
            *roll *= mmax / m2.sqrt();
            *roll
        } else {
            let i_r = 1.4 * c.m_eff * c.r_eff * c.r_eff;
            let cr = self.damping_ratio * 2.0 * (i_r * kr).sqrt();
            *roll - wr * cr
        }
    }
}
