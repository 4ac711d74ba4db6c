//! Rolling resistance laws: one file per law (`cdt.rs`, `epsd.rs`), registered in
//! `rolling_laws!` below. The rolling velocity is the tangential part of the relative angular
//! velocity, w_r = w_rel - (w_rel . n) n (twisting about the normal is not resisted).
//! Torques returned act on i; j receives the opposite.

pub mod cdt;
pub mod epsd;

pub use cdt::{Cdt, CdtSpec};
pub use epsd::{Epsd, EpsdSpec};

use super::{ContactInput, V3};
use crate::dem::materials::PairMaterial;
use crate::dem::spec::Registered;
use anyhow::Result;
use serde::Deserialize;

/// Declares the registered rolling laws once (as `contact_laws!`): the input spec enum, the
/// run's enum (with `None` for no rolling resistance), their matches, the docs list and
/// `with_rolling_law!`.
macro_rules! rolling_laws {
    ($d:tt $($(#[$doc:meta])* $v:ident($module:ident :: $law:ident, $spec:ident) = $json:literal;)*) => {
        /// Rolling resistance of the case.
        #[derive(Debug, Clone, Deserialize)]
        #[serde(remote = "Self", deny_unknown_fields)]
        pub enum RollingSpec {
            $($(#[$doc])* #[serde(rename = $json)] $v($spec),)*
        }
        crate::internally_tagged!(RollingSpec, "model");

        /// The rolling law of a run.
        #[derive(Debug, Clone, Copy)]
        pub enum RollingModel {
            None,
            $($v($module::$law),)*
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
                    $(RollingModel::$v(_) => $module::$law::HISTORY,)*
                }
            }
        }

        /// The registered rolling laws (input name, source file).
        pub const ROLLING_LAWS: &[Registered] = &[
            $(Registered { name: $json, file: concat!("src/dem/contact/rolling/", stringify!($module), ".rs") },)*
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
    Cdt(cdt::Cdt, CdtSpec) = "cdt";
    /// Elastic-plastic spring-dashpot (Ai et al. 2011).
    Epsd(epsd::Epsd, EpsdSpec) = "epsd";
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
