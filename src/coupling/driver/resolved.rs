//! The resolved exchange's state and stages (the coupled run's resolved mode; the driver's
//! `exchange` calls them in order). A child of the driver: it works on the driver's
//! `Coupling` and reads its fields.

use super::*;
use crate::coupling::resolved::MeshGeometry;

/// The resolved exchange (OpenFOAM's couplingProperties `mode resolved`, solver demIBFoam):
/// particles larger than the cells. Every exchange, in named stages:
///   resolved force: the force and torque on each sphere from the fluid fields just received
///     (plus buoyancy, -rho V_p g: demIBFoam's p excludes the hydrostatic part),
///     the momentum-exchange integral over the cells it covered in the interval just solved,
///     F_p = sum_c phi_pc V_c fIB_c, T_p = sum_c phi_pc V_c (x_c - x_p) x fIB_c, plus the rate
///     of change of the momentum of the fluid inside it, rho sum_c phi_pc V_c U_c (and its
///     angular momentum), between two exchanges; handed to the particle through the virtual-mass
///     stabilisation below and held on it over the next interval as an external force and
///     torque (contacts stay the DEM's);
///   coverage: which cells each sphere covers and how much, phi_pc (`resolved::Coverage`);
///   resolved fields: the solid fraction lambda_c = sum_p phi_pc and the spheres' rigid-body
///     velocity v + w x (x_c - x_p) per cell, in the covered cells and in a band of UP_BAND
///     cells beyond them (the nearest sphere's, for demIBFoam's sub-cell forcing);
///   exchange: lambda and Up to OpenFOAM, which imposes them after every fluid step.
/// A sphere whose centre lies on a symmetry plane of the mesh (patch type symmetryPlane or
/// symmetry) is cut by it: the mesh holds one half (or a quarter, on two planes), and its force
/// and torque are those of the whole sphere, the mirror images added (the half's force twice
/// its in-plane part, no normal part).
///
/// Virtual-mass stabilisation (Schwarz, Kempe & Froehlich 2015, J. Comput. Phys. 281,
/// 591-613, read for ideas only). The force of an exchange answers the sphere's velocity two
/// intervals back (the fluid solves an interval with the Up sent before it, while the DEM
/// advances with the force of the interval before), and a part of it is the reaction of the
/// fluid the sphere drags along, -m_a dv/dt: the explicit loop then multiplies a velocity
/// kick by about m_a/m_p per exchange and more, unstable once the fluid mass moved with the
/// sphere (its inner fluid not cancelled within the same interval, the partly covered cells'
/// fluid, the added mass) is about the sphere's own at a density ratio of 1.17 (tenCate E4).
/// With m_s = C_V rho V_p added on both sides of the sphere's equation of its non-contact
/// motion (the fluid force F, the weight m_p g),
///
/// ```text
/// (m_p + m_s) a_k = F_k + m_p g + m_s a_(k-1),     F_DEM = m_p (a_k - g),
/// ```
///
/// a_(k-1) the non-contact acceleration of the interval before, the kick's feedback is divided
/// by m_p + m_s: stable for m_a up to about 2 m_s (the three-level recursion of the lagged
/// force). In a steady motion a_k = a_(k-1) and F_DEM = F: the terminal speed is unchanged;
/// while the force changes, the sphere follows it within a few exchanges (the factor
/// m_s/(m_p + m_s) per exchange). Contacts stay out of a, so a bounce is not fed back as fluid
/// force. post/resolved.csv keeps the measured F.
pub(super) struct Resolved {
    torque: Prop<V3>,
    /// What the forcing of the interval just solved used: the spheres (positions at the last
    /// exchange), their particle ids and coverage.
    spheres: Vec<Sphere>,
    ids: Vec<u64>,
    cov: Coverage,
    /// The mesh's cell and face bounding spheres and planarity, made once for the coverage.
    geom: MeshGeometry,
    /// Per particle id: the momentum and angular momentum of the fluid inside it at the last
    /// exchange [kg m/s, kg m^2/s].
    inner: HashMap<u64, (V3, V3)>,
    /// Per particle id: its non-contact acceleration over the interval just advanced, a_(k-1)
    /// of the virtual-mass stabilisation [m/s^2].
    accel: HashMap<u64, V3>,
    lambda: Vec<f64>,
    up: Vec<[f64; 3]>,
    /// Symmetry planes of the mesh: unit normal and offset (n . x = offset on the plane).
    mirrors: Vec<(V3, f64)>,
    /// post/resolved.csv: per exchange the summed force and torque on the particles, the
    /// stress-density integral beside it and the mean fluid velocity (superficial, over the mesh).
    csv: std::fs::File,
    csv_path: std::path::PathBuf,
}

impl Resolved {
    pub(super) fn new(
        sim: &mut Simulation,
        props: &dem_api::CouplingProps,
        mesh: &FluidMesh,
        case: &std::path::Path,
    ) -> Result<Self> {
        let torque = dem_api::register_resolved(sim, props)?;
        let mut mirrors = Vec::new();
        for p in mesh.patches() {
            if (p.kind == "symmetryPlane" || p.kind == "symmetry") && p.size > 0 {
                let a = mesh.face_areas()[p.start];
                let n = a / a.norm();
                let off = n.dot(&mesh.face_centres()[p.start]);
                if !mirrors
                    .iter()
                    .any(|(m, o): &(V3, f64)| (m - n).norm() < 1e-9 && (o - off).abs() < 1e-12)
                {
                    mirrors.push((n, off));
                }
            }
        }
        let post = case.join("post");
        std::fs::create_dir_all(&post)
            .with_context(|| format!("{}: cannot create", post.display()))?;
        let csv_path = post.join("resolved.csv");
        let mut csv = std::fs::File::create(&csv_path)
            .with_context(|| format!("{}: cannot write", csv_path.display()))?;
        use std::io::Write;
        csv.write_all(
            b"time,Fx,Fy,Fz,Tx,Ty,Tz,Fstress_x,Fstress_y,Fstress_z,Ux,Uy,Uz,solid_volume\n",
        )
        .with_context(|| format!("{}: cannot write", csv_path.display()))?;
        Ok(Resolved {
            torque,
            spheres: Vec::new(),
            ids: Vec::new(),
            geom: MeshGeometry::new(mesh),
            cov: Coverage::default(),
            inner: HashMap::new(),
            accel: HashMap::new(),
            lambda: Vec::new(),
            up: Vec::new(),
            mirrors,
            csv,
            csv_path,
        })
    }

    /// The whole sphere's force and torque from the part the mesh holds: mirrored across
    /// every symmetry plane through its centre.
    fn unmirror(&self, x: &V3, r: f64, mut f: V3, mut t: V3) -> (V3, V3) {
        for (n, off) in &self.mirrors {
            if (n.dot(x) - off).abs() <= 1e-6 * r {
                // the mirror image of a force: f - 2 (f.n) n; of a torque (axial): -(t - 2 (t.n) n)
                f = 2.0 * (f - f.dot(n) * n);
                t = 2.0 * t.dot(n) * n;
            }
        }
        (f, t)
    }
}

/// How far beyond a sphere's surface Up carries its rigid-body velocity, in cell sizes:
/// demIBFoam's sub-cell forcing interpolates U - Up at points one and two cells off the
/// surface, from the cells around them (cell-point interpolation: cells up to about 3.7
/// cells off).
const UP_BAND: f64 = 4.0;

/// The virtual-mass coefficient C_V of the stabilisation (see [`Resolved`]): m_s = C_V rho V_p.
/// 1.5: the recursion of the lagged force stays stable for a dragged fluid mass m_a up to
/// about 3 rho V_p at m_p = 1.17 rho V_p (at 1.0: up to about 2), and decays by a factor of
/// about 0.8-0.9 an exchange.
const VIRTUAL_MASS: f64 = 1.5;

/// The force handed to the DEM under the virtual-mass stabilisation (see [`Resolved`]): the
/// sphere of mass m_p with the fluid force f and the weight m_p g, its non-contact acceleration
/// of the interval before a_prev, m_s the virtual mass; returns the force and the new
/// non-contact acceleration. A particle of infinite mass (prescribed motion) takes f.
pub(crate) fn virtual_mass_force(f: V3, m_p: f64, m_s: f64, g: V3, a_prev: V3) -> (V3, V3) {
    if !(m_p.is_finite() && m_p > 0.0) {
        return (f, V3::zeros());
    }
    let a = (f + m_p * g + m_s * a_prev) / (m_p + m_s);
    (m_p * (a - g), a)
}

impl<'a> Coupling<'a> {
    /// resolved force: the force and torque on each sphere from the interval just solved
    /// (see [`Resolved`]), handed to the DEM for the next interval; a line of post/resolved.csv.
    pub(super) fn resolved_force(&mut self, sim: &mut Simulation, time: f64) -> Result<()> {
        let t = Instant::now();
        let rho = self.rho;
        let mesh = &self.link.mesh;
        let r = self.resolved.as_mut().expect("resolved mode");
        let fl = &self.fluid;
        let to_v3 = |a: &[[f64; 3]], s: f64| -> Vec<V3> {
            a.iter().map(|v| V3::new(v[0], v[1], v[2]) * s).collect()
        };
        let f_ib = to_v3(&fl.f_ib, 1.0);
        let f_stress = to_v3(&fl.f_stress, 1.0);
        let rho_u = to_v3(&fl.u, rho);
        let (fi, ti) = r.cov.integrate(&r.spheres, mesh, &f_ib);
        let (fs, _) = r.cov.integrate(&r.spheres, mesh, &f_stress);
        let (mi, li) = r.cov.integrate(&r.spheres, mesh, &rho_u);
        let dt = self.spec.coupling_time;
        let gravity = sim.gravity;
        let slot: HashMap<u64, usize> = dem_api::ids_and_spins(sim)
            .0
            .iter()
            .enumerate()
            .map(|(i, id)| (*id, i))
            .collect();
        let mass: HashMap<u64, f64> = {
            let (ids, _) = dem_api::ids_and_spins(sim);
            let p = dem_api::view(sim);
            ids.iter().zip(p.mass).map(|(id, m)| (*id, *m)).collect()
        };
        let mut inner = HashMap::with_capacity(r.ids.len());
        let mut accel = HashMap::with_capacity(r.ids.len());
        let (mut f_sum, mut t_sum, mut fs_sum) = (V3::zeros(), V3::zeros(), V3::zeros());
        for (k, id) in r.ids.iter().enumerate() {
            let s = &r.spheres[k];
            // the inner fluid's momentum change, from the fluid's own velocity (Kempe &
            // Froehlich 2012): its jitter as the covered shares move from cell to cell partly
            // cancels the forcing's. A sphere moved at 0.12 m/s through tenCate's mesh (t =
            // 0.03-0.08 s) took a drag of 3.61 mN with an rms jitter of 1.10 mN from exchange
            // to exchange; with the rigid-body inner momentum (Uhlmann 2005, Up as sent)
            // instead, 3.56 mN with 2.28 mN
            let (df, dt_) = match r.inner.get(id) {
                Some((m0, l0)) => ((mi[k] - m0) / dt, (li[k] - l0) / dt),
                None => (V3::zeros(), V3::zeros()),
            };
            inner.insert(*id, (mi[k], li[k]));
            let (f, tq) = r.unmirror(&s.x, s.r, fi[k] + df, ti[k] + dt_);
            // the fluid's p excludes the hydrostatic part (demIBFoam has no g): buoyancy here
            let f = f - rho * crate::formulas::sphere_volume(s.r) * gravity;
            let (fsm, _) = r.unmirror(&s.x, s.r, fs[k], V3::zeros());
            f_sum += f;
            t_sum += tq;
            fs_sum += fsm;
            if let (Some(&i), Some(&m_p)) = (slot.get(id), mass.get(id)) {
                let m_s = VIRTUAL_MASS * rho * crate::formulas::sphere_volume(s.r);
                let a_prev = r.accel.get(id).copied().unwrap_or_else(V3::zeros);
                let (f_dem, a) = virtual_mass_force(f, m_p, m_s, gravity, a_prev);
                accel.insert(*id, a);
                dem_api::write_resolved(sim, &self.props, r.torque, i, f_dem, tq);
            }
        }
        r.inner = inner;
        r.accel = accel;
        // the superficial velocity: the mean of U over the mesh's volume
        let vol: f64 = self.volumes.iter().sum();
        let um: V3 =
            fl.u.iter()
                .zip(&self.volumes)
                .map(|(u, v)| V3::new(u[0], u[1], u[2]) * *v)
                .sum::<V3>()
                / vol.max(1e-300);
        let solid: f64 = r.lambda.iter().zip(&self.volumes).map(|(l, v)| l * v).sum();
        let line = format!(
            "{time:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}\n",
            f_sum[0], f_sum[1], f_sum[2], t_sum[0], t_sum[1], t_sum[2], fs_sum[0], fs_sum[1],
            fs_sum[2], um[0], um[1], um[2], solid
        );
        use std::io::Write;
        r.csv
            .write_all(line.as_bytes())
            .with_context(|| format!("{}: cannot write", r.csv_path.display()))?;
        sim.timers.add("resolved force", t.elapsed());
        Ok(())
    }

    /// coverage: which cells each sphere covers and how much, at the particles' positions now.
    pub(super) fn coverage(&mut self, sim: &mut Simulation) {
        let t = Instant::now();
        let r = self.resolved.as_mut().expect("resolved mode");
        let p = dem_api::view(sim);
        let (ids, w) = dem_api::ids_and_spins(sim);
        r.spheres.clear();
        r.spheres.extend((0..p.x.len()).map(|i| Sphere {
            x: p.x[i],
            v: p.v[i],
            w: w[i],
            r: p.radius[i],
        }));
        r.ids.clear();
        r.ids.extend_from_slice(ids);
        r.cov = Coverage::compute_with(&r.geom, &self.locator, &r.spheres);
        sim.timers.add("coverage", t.elapsed());
    }

    /// resolved fields: the solid fraction and the spheres' velocity per cell (covered cells,
    /// and the nearest sphere's in a band of UP_BAND cells around it).
    pub(super) fn resolved_fields(&mut self, sim: &mut Simulation) {
        let t = Instant::now();
        let n = self.link.handshake.n_cells();
        let r = self.resolved.as_mut().expect("resolved mode");
        r.lambda = r.cov.solid_fraction(n);
        r.up.clear();
        r.up.extend(
            r.cov
                .particle_velocity_band(&r.spheres, &self.link.mesh, UP_BAND)
                .iter()
                .map(|u| [u[0], u[1], u[2]]),
        );
        sim.timers.add("resolved fields", t.elapsed());
    }

    /// exchange: lambda and Up to OpenFOAM, which then solves the interval while the DEM
    /// advances.
    pub(super) fn send_resolved(&mut self, sim: &mut Simulation) -> Result<()> {
        let t = Instant::now();
        let r = self.resolved.as_ref().expect("resolved mode");
        self.link.send_resolved(&r.lambda, &r.up)?;
        sim.timers.add("resolved exchange", t.elapsed());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stabilisation leaves a steady motion's force as it is (a_k = a_(k-1): F_DEM = F,
    /// exact to round-off), and a prescribed sphere (infinite mass) takes the measured force.
    #[test]
    fn virtual_mass_keeps_a_steady_force() {
        let (rho, vp) = (960.0, crate::formulas::sphere_volume(0.0075));
        let (m_p, m_s) = (1120.0 * vp, VIRTUAL_MASS * rho * vp);
        let g = V3::new(0.0, 0.0, -9.81);
        // terminal: the fluid force balances the weight, no acceleration
        let f = -m_p * g;
        let (f_dem, a) = virtual_mass_force(f, m_p, m_s, g, V3::zeros());
        assert!(
            (f_dem - f).norm() <= 1e-15 * f.norm(),
            "F_DEM {f_dem:?}, F {f:?}"
        );
        assert!(a.norm() <= 1e-15, "a {a:?}");
        // a steady acceleration a0 (the force m_p (a0 + ... ) that gives it): F_DEM = F
        let a0 = V3::new(0.0, 0.0, -2.0);
        let f = m_p * (a0 - g);
        let (f_dem, a) = virtual_mass_force(f, m_p, m_s, g, a0);
        assert!(
            (f_dem - f).norm() <= 1e-14 * f.norm(),
            "F_DEM {f_dem:?}, F {f:?}"
        );
        assert!((a - a0).norm() <= 1e-14, "a {a:?}, expected {a0:?}");
        let (f_dem, _) = virtual_mass_force(f, f64::INFINITY, m_s, g, a0);
        assert_eq!(f_dem, f);
    }

    /// The lagged-force loop of a sphere at the density ratio of tenCate E4 (1120/960) that
    /// drags a fluid mass m_a = 2 rho V_p along: the fluid force of exchange k answers the
    /// acceleration two intervals back, F_k = -m_a a_(k-2). Explicitly (F_DEM = F) a kick grows
    /// (1 % of it after 200 exchanges is exceeded many times over); under the stabilisation it
    /// decays below 1e-6 of itself within 200 exchanges.
    #[test]
    fn virtual_mass_damps_the_lagged_added_mass() {
        let (rho, vp) = (960.0, crate::formulas::sphere_volume(0.0075));
        let m_p = 1120.0 * vp;
        let m_a = 2.0 * rho * vp;
        let g = V3::zeros();
        let run = |m_s: f64| -> f64 {
            // non-contact accelerations, a kick of 1 m/s^2 at the start
            let mut a = vec![V3::new(0.0, 0.0, 1.0), V3::zeros()];
            let mut a_prev = a[1];
            for k in 2..202 {
                let f = -m_a * a[k - 2];
                let (f_dem, a_new) = virtual_mass_force(f, m_p, m_s, g, a_prev);
                a_prev = a_new;
                a.push(f_dem / m_p + g);
            }
            a[a.len() - 20..]
                .iter()
                .map(|x| x.norm())
                .fold(0.0, f64::max)
        };
        let explicit = run(0.0);
        let stabilised = run(VIRTUAL_MASS * rho * vp);
        assert!(
            explicit > 1.0,
            "explicit loop: last kick {explicit} m/s^2, expected growth"
        );
        assert!(
            stabilised < 1e-6,
            "stabilised loop: last kick {stabilised} m/s^2, expected < 1e-6"
        );
    }
}
