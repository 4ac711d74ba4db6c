//! Rolling resistance laws. The rolling velocity is the tangential part of the relative angular
//! velocity, w_r = w_rel - (w_rel . n) n (twisting about the normal is not resisted).
//!
//! CDT (constant directional torque):  M_r = -mu_r R* F_n w_r / |w_r|
//! EPSD (elastic-plastic spring-dashpot, Ai et al. 2011, Powder Technol. 206):
//!   k_r = 2.25 k_n mu_r^2 R*^2  (k_n the normal tangent stiffness dF_n/d(dn))
//!   M_k <- M_k - k_r w_r dt,  |M_k| <= mu_r R* F_n  (full mobilisation: plastic)
//!   M_d = -eta_r 2 sqrt(I_r k_r) w_r while not fully mobilised, with I_r ~ (7/5) m* R*^2
//!   M_r = M_k + M_d
//! Torques returned act on i; j receives the opposite.

use super::{rotate_into_plane, ContactInput, V3};
use crate::dem::materials::PairMaterial;
use crate::dem::spec::{non_negative, Registered};
use anyhow::Result;
use serde::Deserialize;

/// `"rolling": {"model": "cdt"}`: no parameters (mu_r from the materials).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CdtSpec {}

/// `"rolling": {"model": "epsd", "damping_ratio": ...}`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpsdSpec {
    /// Viscous damping ratio of the rolling dashpot (0: none).
    #[serde(default)]
    pub damping_ratio: f64,
}

impl CdtSpec {
    fn validate(&self) -> Result<()> {
        Ok(())
    }
    fn build(&self) -> Cdt {
        Cdt
    }
}

impl EpsdSpec {
    fn validate(&self) -> Result<()> {
        non_negative("rolling.damping_ratio", self.damping_ratio)
    }
    fn build(&self) -> Epsd {
        Epsd {
            damping_ratio: self.damping_ratio,
        }
    }
}

/// Declares the registered rolling laws once (as `contact_laws!`): the input spec enum, the
/// run's enum (with `None` for no rolling resistance), their matches, the docs list and
/// `with_rolling_law!`.
macro_rules! rolling_laws {
    ($d:tt $($(#[$doc:meta])* $v:ident($law:ident, $spec:ident) = $json:literal;)*) => {
        /// Rolling resistance of the case.
        #[derive(Debug, Clone, Deserialize)]
        #[serde(tag = "model", deny_unknown_fields)]
        pub enum RollingSpec {
            $($(#[$doc])* #[serde(rename = $json)] $v($spec),)*
        }

        /// The rolling law of a run.
        #[derive(Debug, Clone, Copy)]
        pub enum RollingModel {
            None,
            $($v($law),)*
        }

        impl RollingSpec {
            /// Checks the law's parameters.
            pub fn validate(&self) -> Result<()> {
                match self {
                    $(RollingSpec::$v(s) => s.validate(),)*
                }
            }
            /// The law of a run.
            pub fn build(&self) -> RollingModel {
                match self {
                    $(RollingSpec::$v(s) => RollingModel::$v(s.build()),)*
                }
            }
            /// The law's name in the input.
            pub fn name(&self) -> &'static str {
                match self {
                    $(RollingSpec::$v(_) => $json,)*
                }
            }
        }

        impl RollingModel {
            /// Whether the law keeps a rolling spring per contact.
            pub fn has_history(&self) -> bool {
                match self {
                    RollingModel::None => NoRolling::HISTORY,
                    $(RollingModel::$v(_) => $law::HISTORY,)*
                }
            }
        }

        /// The registered rolling laws (input name, source file).
        pub const ROLLING_LAWS: &[Registered] = &[
            $(Registered { name: $json, file: "src/dem/contact/rolling.rs" },)*
        ];

        /// Runs `body` with `r` bound to the law of a `RollingModel` (by reference).
        #[macro_export]
        #[doc(hidden)]
        macro_rules! with_rolling_law {
            ($d m:expr, |$d r:ident| $d body:expr) => {
                match $d m {
                    $crate::dem::contact::RollingModel::None => {
                        let $d r = &$crate::dem::contact::NoRolling;
                        $d body
                    }
                    $($crate::dem::contact::RollingModel::$v(law) => {
                        let $d r = &law;
                        $d body
                    })*
                }
            };
        }
        pub use with_rolling_law;
    };
}

rolling_laws! { $
    /// Constant directional torque: M = -mu_r R* |Fn| w_rel/|w_rel|.
    Cdt(Cdt, CdtSpec) = "cdt";
    /// Elastic-plastic spring-dashpot (Ai et al. 2011).
    Epsd(Epsd, EpsdSpec) = "epsd";
}

/// A rolling resistance law; `ACTIVE` false compiles it out of the force loop, `HISTORY` says
/// whether it needs the per-contact rolling spring (allocated only then).
pub trait RollingLaw: Sync + Send {
    const ACTIVE: bool;
    const HISTORY: bool;
    /// Rolling torque on i; `kn` is the normal tangent stiffness, `roll` the spring history.
    fn torque(
        &self,
        pm: &PairMaterial,
        c: &ContactInput,
        fn_total: f64,
        kn: f64,
        roll: &mut V3,
        dt: f64,
    ) -> V3;
}

/// No rolling resistance.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoRolling;

impl RollingLaw for NoRolling {
    const ACTIVE: bool = false;
    const HISTORY: bool = false;
    #[inline(always)]
    fn torque(&self, _: &PairMaterial, _: &ContactInput, _: f64, _: f64, _: &mut V3, _: f64) -> V3 {
        V3::zeros()
    }
}

/// Rolling velocity: the tangential part of the relative angular velocity.
#[inline(always)]
pub fn rolling_velocity(c: &ContactInput) -> V3 {
    c.w_rel - c.n * c.w_rel.dot(&c.n)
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
