//! Particle templates: the case's `templates.<name>` (material, a radius or a size
//! distribution, coarse graining, motion, dust behaviour) and the sampling-ready [`Template`].

use crate::dem::materials::MaterialTable;
use crate::dem::particles::{Particles, V3};
use crate::dem::rng::Rng;
use crate::formulas::sphere_volume;
use anyhow::Result;
use serde::Deserialize;
use std::collections::BTreeMap;

/// A particle template of the case (`templates.<name>`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TemplateSpec {
    pub material: String,
    /// A fixed radius [m] ...
    #[serde(default)]
    pub radius: Option<f64>,
    /// ... or a size distribution.
    #[serde(default)]
    pub distribution: Option<Distribution>,
    /// Real particles per parcel (coarse_grain.rs); `radius`/`distribution` are the real size.
    #[serde(default)]
    pub coarse_grain: Option<f64>,
    /// Particle-particle contacts (false: dust, only walls see them; `dust.rs`).
    #[serde(default)]
    pub pair_contacts: Option<bool>,
    /// What the particles do at walls: `rebound` (default) or `deposit` (`dust.rs`).
    #[serde(default)]
    pub wall: Option<crate::dem::dust::WallBehaviour>,
    /// `two_way` (default) or `one_way`: whether the fluid gets the drag back (`dust.rs`).
    #[serde(default)]
    pub fluid_coupling: Option<crate::dem::dust::FluidCoupling>,
    /// `{"type": "prescribed", "velocity": [..], "angular_velocity": [..]}`: the particles
    /// keep these velocities whatever acts on them (a held sphere; see `Motion`).
    #[serde(default)]
    pub motion: Option<Motion>,
}

/// How a template's particles move: `prescribed` holds the velocity and angular velocity at
/// the given values (default 0: fixed in place) whatever the forces and torques. Contacts and
/// the fluid still see them and compute their forces; only the kicks leave them alone (the
/// inverse mass and inertia are 0, `integration::kicks_of`), like LAMMPS' and LIGGGHTS' fix
/// freeze but with a velocity kept.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum Motion {
    /// Velocity [m/s] and angular velocity [rad/s] held from insertion on.
    Prescribed {
        #[serde(default)]
        velocity: [f64; 3],
        #[serde(default)]
        angular_velocity: [f64; 3],
    },
}

impl Motion {
    /// Holds the particle just pushed (the last of `parts`) at this motion.
    pub fn hold_last(&self, parts: &mut Particles) {
        let Motion::Prescribed {
            velocity,
            angular_velocity,
        } = *self;
        let i = parts.x.len() - 1;
        parts.v[i] = V3::from(velocity);
        parts.w[i] = V3::from(angular_velocity);
        parts.inv_mass[i] = 0.0;
        parts.inv_inertia[i] = 0.0;
    }
}

impl TemplateSpec {
    /// The size as one value (validated: exactly one of radius or distribution).
    pub fn size(&self) -> SizeSpec {
        match (&self.radius, &self.distribution) {
            (Some(r), _) => SizeSpec::Radius { radius: *r },
            (None, Some(d)) => SizeSpec::Distribution {
                distribution: d.clone(),
            },
            (None, None) => SizeSpec::Radius { radius: 0.0 },
        }
    }

    /// What the template's particles do (defaults: pair contacts, rebound, two-way).
    pub fn behaviour(&self) -> crate::dem::dust::Behaviour {
        let d = crate::dem::dust::Behaviour::default();
        crate::dem::dust::Behaviour {
            pair_contacts: self.pair_contacts.unwrap_or(d.pair_contacts),
            wall: self.wall.unwrap_or(d.wall),
            fluid: self.fluid_coupling.unwrap_or(d.fluid),
        }
    }
}

/// A fixed radius or a size distribution.
#[derive(Debug, Clone)]
pub enum SizeSpec {
    Radius { radius: f64 },
    Distribution { distribution: Distribution },
}

/// A size distribution.
#[derive(Debug, Clone, Deserialize)]
#[serde(remote = "Self", rename_all = "camelCase", deny_unknown_fields)]
pub enum Distribution {
    /// Radius uniform in [min, max].
    Uniform { min: f64, max: f64 },
    /// Normal radius, truncated to [mean - 3 sd, mean + 3 sd] and to positive values.
    Normal { mean: f64, std_dev: f64 },
    /// Discrete radii with their mass fractions (LIGGGHTS' fix particledistribution/discrete).
    Discrete {
        radii: Vec<f64>,
        mass_fractions: Vec<f64>,
    },
}

/// A particle template ready for sampling.
#[derive(Debug, Clone)]
pub struct Template {
    pub name: String,
    pub material: u16,
    pub density: f64,
    /// The real size (the parcels' is `scale` times it).
    pub size: SizeSpec,
    /// Real particles per parcel (1: none), coarse_grain.rs.
    pub coarse_grain: f64,
    /// Parcel length over real length, k^(1/3).
    pub scale: f64,
    /// Pair contacts, wall behaviour, fluid coupling (`dust.rs`).
    pub behaviour: crate::dem::dust::Behaviour,
    /// A prescribed motion (None: free).
    pub motion: Option<Motion>,
}

impl Template {
    /// Applies the template's prescribed motion, if any, to the particle just pushed.
    pub fn place(&self, parts: &mut Particles) {
        if let Some(m) = &self.motion {
            m.hold_last(parts);
        }
    }
}

impl Template {
    /// The case's templates (validated: materials exist and have a density).
    pub fn all(specs: &BTreeMap<String, TemplateSpec>, mats: &MaterialTable) -> Vec<Template> {
        specs
            .iter()
            .map(|(name, t)| {
                let m = mats.index(&t.material).expect("validated");
                Template {
                    name: name.clone(),
                    material: m as u16,
                    density: mats.density[m].expect("validated"),
                    size: t.size(),
                    coarse_grain: t.coarse_grain.unwrap_or(1.0),
                    scale: crate::dem::coarse_grain::length_scale(t.coarse_grain.unwrap_or(1.0)),
                    behaviour: t.behaviour(),
                    motion: t.motion,
                }
            })
            .collect()
    }

    /// Largest radius this template can produce (a parcel's when coarse-grained).
    pub fn max_radius(&self) -> f64 {
        self.scale * self.real_max_radius()
    }

    /// Largest radius of the real particles.
    pub fn real_max_radius(&self) -> f64 {
        match &self.size {
            SizeSpec::Radius { radius } => *radius,
            SizeSpec::Distribution { distribution } => match distribution {
                Distribution::Uniform { max, .. } => *max,
                Distribution::Normal { mean, std_dev } => mean + 3.0 * std_dev,
                Distribution::Discrete { radii, .. } => radii.iter().cloned().fold(0.0, f64::max),
            },
        }
    }

    /// Smallest radius this template can produce (a parcel's when coarse-grained).
    pub fn min_radius(&self) -> f64 {
        self.scale * self.real_min_radius()
    }

    /// Smallest radius of the real particles.
    pub fn real_min_radius(&self) -> f64 {
        match &self.size {
            SizeSpec::Radius { radius } => *radius,
            SizeSpec::Distribution { distribution } => match distribution {
                Distribution::Uniform { min, .. } => *min,
                Distribution::Normal { mean, std_dev } => (mean - 3.0 * std_dev).max(0.1 * mean),
                Distribution::Discrete { radii, .. } => {
                    radii.iter().cloned().fold(f64::INFINITY, f64::min)
                }
            },
        }
    }

    /// Draws one radius (a parcel's when coarse-grained).
    pub fn sample_radius(&self, rng: &mut Rng) -> f64 {
        self.scale * self.real_sample_radius(rng)
    }

    /// Draws one real radius. Discrete radii are drawn with number probability proportional
    /// to mass fraction / r^3, so the mass fractions hold.
    fn real_sample_radius(&self, rng: &mut Rng) -> f64 {
        match &self.size {
            SizeSpec::Radius { radius } => *radius,
            SizeSpec::Distribution { distribution } => match distribution {
                Distribution::Uniform { min, max } => rng.range(*min, *max),
                Distribution::Normal { mean, std_dev } => loop {
                    let r = mean + std_dev * rng.normal();
                    if r >= self.real_min_radius() && r <= self.real_max_radius() {
                        break r;
                    }
                },
                Distribution::Discrete {
                    radii,
                    mass_fractions,
                } => {
                    let w: Vec<f64> = radii
                        .iter()
                        .zip(mass_fractions)
                        .map(|(r, f)| f / r.powi(3))
                        .collect();
                    let s: f64 = w.iter().sum();
                    let mut u = rng.uniform() * s;
                    for (k, wk) in w.iter().enumerate() {
                        if u < *wk {
                            return radii[k];
                        }
                        u -= wk;
                    }
                    *radii.last().unwrap()
                }
            },
        }
    }

    /// Mean particle volume (by sampling for distributions; exact for a fixed radius).
    pub fn mean_volume(&self) -> f64 {
        match &self.size {
            SizeSpec::Radius { radius } => sphere_volume(self.scale * *radius),
            _ => {
                let mut rng = Rng::new(7);
                (0..20000)
                    .map(|_| sphere_volume(self.sample_radius(&mut rng)))
                    .sum::<f64>()
                    / 20000.0
            }
        }
    }
}

// `{"type": ...}` objects whose errors keep the path of the bad field
crate::internally_tagged!(Distribution, "type");
