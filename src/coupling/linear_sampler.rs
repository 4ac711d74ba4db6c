//! Voidage and fluid velocity at the particle for the drag, linear in the cell.
//!
//! With the cell value a particle that crosses a face sees alpha and U jump: at a face between
//! a dense cell and a looser one above it the drag drops as a particle rises through it, so the
//! dense cell keeps its particles and the bed locks into cell-sized slabs. Here each field is
//! reconstructed linearly in the cell from its least-squares gradient (the reconstruction
//! second-order finite-volume schemes use; e.g. Barth & Jespersen 1989, AIAA paper 89-0366, with
//! their limiter):
//!
//! ```text
//!   G_c = (sum_o d d^T)^-1 sum_o d (phi_o - phi_c),  d = x_o - x_c   (face neighbours o)
//!   phi(x) = phi_c + psi G_c . (x - x_c),  psi in [0, 1] the largest factor that keeps phi
//!            at the cell's vertices... here: at its face centres, within the neighbours' range
//! ```
//!
//! Boundary faces act as neighbours with phi_b = phi_c (zero gradient) at the face centre, so
//! the reconstruction is flat across walls. The fields stay continuous to first order across
//! faces, and the momentum given to the fluid is still the sum of the particles' drags.
//!
//! Switch: `linearDragSampling on;` in `constant/couplingProperties`, used when the DEM's forces
//! have `"fluidVelocity": "interpolated"`.

use crate::coupling::forces::FluidSampler;
use crate::coupling::mesh::FluidMesh;
use crate::dem::particles::V3;
use anyhow::{bail, Context, Result};
use nalgebra::Matrix3;
use std::path::Path;

/// Per-cell linear reconstruction of alpha and U.
pub struct LinearSampler {
    inv: Vec<Matrix3<f64>>,
    nbr: Vec<Vec<(Option<u32>, V3)>>,
    centres: Vec<V3>,
    x: Vec<V3>,
    g_alpha: Vec<V3>,
    g_u: Vec<Matrix3<f64>>,
    u_ptr: usize,
    a_ptr: usize,
}

impl LinearSampler {
    /// The sampler the case asks for in `constant/couplingProperties`, or None (off).
    pub fn from_case(case_dir: &Path, mesh: &FluidMesh) -> Result<Option<LinearSampler>> {
        let path = case_dir.join("constant").join("couplingProperties");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let v = text
            .lines()
            .map(|l| l.split("//").next().unwrap_or(""))
            .find_map(|l| {
                let mut w = l.split_whitespace();
                (w.next() == Some("linearDragSampling"))
                    .then(|| w.next().unwrap_or("").trim_end_matches(';').to_string())
            });
        match v.as_deref() {
            None | Some("off") | Some("false") | Some("no") => return Ok(None),
            Some("on") | Some("true") | Some("yes") => {}
            Some(o) => bail!(
                "{}: linearDragSampling is `{o}`: expected on or off",
                path.display()
            ),
        }
        eprintln!(
            "coupled: drag samples alpha and U linearly in the cell ({})",
            path.display()
        );
        let n = mesh.n_cells();
        let c = mesh.cell_centres();
        let fc = mesh.face_centres();
        let mut inv = Vec::with_capacity(n);
        let mut nbr = Vec::with_capacity(n);
        for i in 0..n {
            let mut m = Matrix3::zeros();
            let mut list = Vec::new();
            for &f in mesh.cell_faces(i) {
                let (o, d) = match mesh.other_cell(f as usize, i as u32) {
                    Some(o) => (Some(o), c[o as usize] - c[i]),
                    None => (None, fc[f as usize] - c[i]),
                };
                m += d * d.transpose();
                list.push((o, d));
            }
            inv.push(m.try_inverse().unwrap_or_else(Matrix3::zeros));
            nbr.push(list);
        }
        Ok(Some(LinearSampler {
            inv,
            nbr,
            centres: c.to_vec(),
            x: Vec::new(),
            g_alpha: vec![V3::zeros(); n],
            g_u: vec![Matrix3::zeros(); n],
            u_ptr: 0,
            a_ptr: 0,
        }))
    }

    /// Limited gradients of alpha and U; `x` the particle positions for the sampling.
    pub fn compute(&mut self, alpha: &[f64], u: &[V3], x: &[V3]) {
        for i in 0..alpha.len() {
            let (mut ga, mut gu) = (V3::zeros(), Matrix3::zeros());
            let (mut amin, mut amax) = (alpha[i], alpha[i]);
            let (mut umin, mut umax) = (u[i], u[i]);
            for (o, d) in &self.nbr[i] {
                let (da, du) = match o {
                    Some(o) => (alpha[*o as usize] - alpha[i], u[*o as usize] - u[i]),
                    None => (0.0, V3::zeros()),
                };
                ga += d * da;
                gu += du * d.transpose();
                amin = amin.min(alpha[i] + da);
                amax = amax.max(alpha[i] + da);
                umin = umin.inf(&(u[i] + du));
                umax = umax.sup(&(u[i] + du));
            }
            ga = self.inv[i] * ga;
            gu *= self.inv[i];
            // limiter: at each face centre (half way to the neighbour) within the neighbours' range
            let mut psi_a: f64 = 1.0;
            let mut psi_u = V3::new(1.0, 1.0, 1.0);
            for (_, d) in &self.nbr[i] {
                let h = 0.5 * d;
                let da = ga.dot(&h);
                if da > 1e-300 {
                    psi_a = psi_a.min((amax - alpha[i]) / da);
                } else if da < -1e-300 {
                    psi_a = psi_a.min((amin - alpha[i]) / da);
                }
                let du = gu * h;
                for k in 0..3 {
                    if du[k] > 1e-300 {
                        psi_u[k] = psi_u[k].min((umax[k] - u[i][k]) / du[k]);
                    } else if du[k] < -1e-300 {
                        psi_u[k] = psi_u[k].min((umin[k] - u[i][k]) / du[k]);
                    }
                }
            }
            self.g_alpha[i] = ga * psi_a.max(0.0);
            for k in 0..3 {
                let s = psi_u[k].max(0.0);
                for j in 0..3 {
                    gu[(k, j)] *= s;
                }
            }
            self.g_u[i] = gu;
        }
        self.x.clear();
        self.x.extend_from_slice(x);
        self.u_ptr = u.as_ptr() as usize;
        self.a_ptr = alpha.as_ptr() as usize;
    }
}

impl FluidSampler for LinearSampler {
    fn vector(&self, particle: usize, cell: usize, field: &[V3]) -> V3 {
        if field.as_ptr() as usize == self.u_ptr {
            field[cell] + self.g_u[cell] * (self.x[particle] - self.centres[cell])
        } else {
            field[cell]
        }
    }
    fn scalar(&self, particle: usize, cell: usize, field: &[f64]) -> f64 {
        if field.as_ptr() as usize == self.a_ptr {
            (field[cell] + self.g_alpha[cell].dot(&(self.x[particle] - self.centres[cell])))
                .clamp(1e-3, 1.0)
        } else {
            field[cell]
        }
    }
}
