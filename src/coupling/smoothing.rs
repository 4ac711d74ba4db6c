//! Smoothing of the exchanged cell fields over a physical length, by implicit diffusion.
//!
//! Cell-based voidage and momentum-exchange fields carry the mesh: with cells of 2-3
//! particle diameters a cell holds a handful of particles, its alpha jumps as one crosses a
//! face, and the drag/pressure feedback locks the bed into cell-sized layers (issue 16). Each
//! exchanged field phi (alpha, Ksl, the drag density Ksl (U - Us), the explicit force density)
//! is filtered by the diffusion equation over a pseudo-time T (Sun & Xiao 2015, "Diffusion-based
//! coarse graining in hybrid continuum-discrete solvers: theoretical formulation and a priori
//! tests", Int. J. Multiphase Flow 77, 142-157; Capecelatro & Desjardins 2013, J. Comput. Phys.
//! 238, 1-31, filter the same way):
//!
//! ```text
//!   d(phi)/d(tau) = lap(phi),  0 < tau < T,  T = b^2 / 4
//! ```
//!
//! whose free-space solution is phi convolved with the Gaussian kernel exp(-r^2/b^2) of
//! bandwidth b (per-axis standard deviation b/sqrt(2)): b is a length in metres, so the filter
//! is the same on any mesh finer than b. Discretised by n backward-Euler steps of T/n,
//!
//! ```text
//!   V_c phi_c' + (T/n) sum_f (|S_f| / |x_o - x_c|) (phi_c' - phi_o') = V_c phi_c,
//! ```
//!
//! with no flux through boundary faces (processor faces are crossed): sum_c V_c phi_c is kept
//! exactly (to the solver tolerance), the matrix is an M-matrix so phi stays within its bounds
//! (0 < alpha <= 1, Ksl >= 0), and a uniform field is unchanged. The same idea as CFDEM's
//! "engineering" smoothing (an implicit diffusion solve of the exchange fields), written here
//! from the equations above. The drag the particles feel uses the smoothed alpha, so both
//! sides of the exchange see one voidage.
//!
//! Switch (read from `constant/couplingProperties`, where the fluid's coupling settings live):
//! `smoothingLength b;` in metres (absent or 0: off), `smoothingSteps n;` (default 2).

use crate::coupling::link::CouplingFields;
use crate::coupling::mesh::FluidMesh;
use crate::dem::particles::V3;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// Default number of backward-Euler steps over the pseudo-time T.
pub const DEFAULT_STEPS: usize = 2;
/// Relative residual at which a smoothing solve stops.
const TOLERANCE: f64 = 1e-12;

/// The smoothing operator of one mesh (a static graph Laplacian) and its work arrays.
pub struct Smoother {
    /// Bandwidth b [m].
    pub length: f64,
    /// Backward-Euler steps over T = b^2/4.
    pub steps: usize,
    volume: Vec<f64>,
    diag: Vec<f64>,
    row: Vec<usize>,
    col: Vec<u32>,
    coef: Vec<f64>,
    alpha: Vec<f64>,
    work: [Vec<f64>; 5],
    field: Vec<f64>,
}

/// `key value;` of an OpenFOAM dictionary file, comments removed; None when absent.
pub(crate) fn dict_entry(text: &str, key: &str) -> Option<String> {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .find_map(|l| {
            let mut w = l.split_whitespace();
            (w.next() == Some(key)).then(|| {
                w.collect::<Vec<_>>()
                    .join(" ")
                    .trim_end_matches(';')
                    .trim()
                    .to_string()
            })
        })
}

impl Smoother {
    /// The smoother the case asks for in `constant/couplingProperties`, or None (off).
    pub fn from_case(case_dir: &Path, mesh: &FluidMesh) -> Result<Option<Smoother>> {
        let path = case_dir.join("constant").join("couplingProperties");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let num = |key: &str| -> Result<Option<f64>> {
            match dict_entry(&text, key) {
                None => Ok(None),
                Some(v) => match v.parse::<f64>() {
                    Ok(x) if x.is_finite() && x >= 0.0 => Ok(Some(x)),
                    _ => bail!(
                        "{}: {key} is `{v}`: expected a number >= 0 ({})",
                        path.display(),
                        if key == "smoothingLength" {
                            "metres; 0 is off"
                        } else {
                            "a whole count >= 1"
                        }
                    ),
                },
            }
        };
        let length = num("smoothingLength")?.unwrap_or(0.0);
        let steps = num("smoothingSteps")?.unwrap_or(DEFAULT_STEPS as f64);
        if steps < 1.0 || steps.fract() != 0.0 {
            bail!(
                "{}: smoothingSteps is {steps}: expected a whole count >= 1",
                path.display()
            );
        }
        if length == 0.0 {
            return Ok(None);
        }
        eprintln!(
            "coupled: exchange fields smoothed, bandwidth {length:.3e} m in {steps} implicit steps ({})",
            path.display()
        );
        Ok(Some(Smoother::new(mesh, length, steps as usize)))
    }

    /// The operator for bandwidth `length` [m] in `steps` backward-Euler steps.
    pub fn new(mesh: &FluidMesh, length: f64, steps: usize) -> Smoother {
        let n = mesh.n_cells();
        let k = length * length / 4.0 / steps as f64;
        let centres = mesh.cell_centres();
        let areas = mesh.face_areas();
        let volume = mesh.cell_volumes().to_vec();
        let mut diag = volume.clone();
        let (mut row, mut col, mut coef) = (vec![0usize], Vec::new(), Vec::new());
        for c in 0..n {
            for &f in mesh.cell_faces(c) {
                if let Some(o) = mesh.other_cell(f as usize, c as u32) {
                    let w =
                        k * areas[f as usize].norm() / (centres[o as usize] - centres[c]).norm();
                    diag[c] += w;
                    col.push(o);
                    coef.push(w);
                }
            }
            row.push(col.len());
        }
        Smoother {
            length,
            steps,
            volume,
            diag,
            row,
            col,
            coef,
            alpha: vec![1.0; n],
            work: std::array::from_fn(|_| vec![0.0; n]),
            field: vec![0.0; n],
        }
    }

    /// y = M x, M = diag - offdiagonal couplings.
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        for c in 0..x.len() {
            let mut s = self.diag[c] * x[c];
            for j in self.row[c]..self.row[c + 1] {
                s -= self.coef[j] * x[self.col[j] as usize];
            }
            y[c] = s;
        }
    }

    /// Smooths `phi` in place (Jacobi-preconditioned conjugate gradients per step).
    pub fn smooth(&mut self, phi: &mut [f64]) {
        let n = phi.len();
        let mut w = std::mem::take(&mut self.work);
        for _ in 0..self.steps {
            let [b, r, z, p, q] = &mut w;
            for c in 0..n {
                b[c] = self.volume[c] * phi[c];
            }
            let bnorm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
            if bnorm == 0.0 {
                break;
            }
            // start from the unsmoothed field
            self.apply(phi, q);
            for c in 0..n {
                r[c] = b[c] - q[c];
                z[c] = r[c] / self.diag[c];
                p[c] = z[c];
            }
            let mut rz: f64 = r.iter().zip(z.iter()).map(|(a, b)| a * b).sum();
            for _ in 0..500 {
                if r.iter().map(|v| v * v).sum::<f64>().sqrt() <= TOLERANCE * bnorm {
                    break;
                }
                self.apply(p, q);
                let a = rz / p.iter().zip(q.iter()).map(|(a, b)| a * b).sum::<f64>();
                for c in 0..n {
                    phi[c] += a * p[c];
                    r[c] -= a * q[c];
                    z[c] = r[c] / self.diag[c];
                }
                let rz_new: f64 = r.iter().zip(z.iter()).map(|(a, b)| a * b).sum();
                let beta = rz_new / rz;
                rz = rz_new;
                for c in 0..n {
                    p[c] = z[c] + beta * p[c];
                }
            }
        }
        self.work = w;
    }

    /// The smoothed voidage, for the drag and for the fluid (kept until the next call).
    pub fn voidage(&mut self, alpha: &[f64]) -> &[f64] {
        let mut a = std::mem::take(&mut self.alpha);
        a.clear();
        a.extend_from_slice(alpha);
        self.smooth(&mut a);
        // round-off only: the M-matrix keeps 0 < alpha <= 1
        for v in a.iter_mut() {
            *v = v.min(1.0);
        }
        self.alpha = a;
        &self.alpha
    }

    /// Smooths the fields to be sent: alpha (the smoothed voidage of [`Smoother::voidage`]),
    /// Ksl, the drag density Ksl (U - Us) and the explicit force density; Us is rebuilt from
    /// the smoothed drag density at the exchange's fluid velocity `u`, so the momentum given
    /// to the fluid at the exchange is the smoothed drag exactly.
    pub fn exchange(&mut self, out: &mut CouplingFields, u: &[V3]) {
        let n = out.alpha.len();
        out.alpha.copy_from_slice(&self.alpha);
        let mut f = std::mem::take(&mut self.field);
        let mut drag = vec![[0.0; 3]; n];
        for c in 0..n {
            for d in 0..3 {
                drag[c][d] = out.ksl[c] * (u[c][d] - out.us[c][d]);
            }
        }
        let kmax = out.ksl.iter().cloned().fold(0.0, f64::max);
        self.smooth(&mut out.ksl);
        for d in 0..3 {
            f.clear();
            f.extend(drag.iter().map(|v| v[d]));
            self.smooth(&mut f);
            for c in 0..n {
                drag[c][d] = f[c];
            }
            f.clear();
            f.extend(out.f_explicit.iter().map(|v| v[d]));
            self.smooth(&mut f);
            for c in 0..n {
                out.f_explicit[c][d] = f[c];
            }
        }
        for c in 0..n {
            if out.ksl[c] > 1e-12 * kmax {
                for d in 0..3 {
                    out.us[c][d] = u[c][d] - drag[c][d] / out.ksl[c];
                }
            } else {
                // no implicit part left: the drag goes explicit (the fluid gets its opposite)
                out.ksl[c] = 0.0;
                for d in 0..3 {
                    out.us[c][d] = 0.0;
                    out.f_explicit[c][d] -= drag[c][d];
                }
            }
        }
        self.field = f;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dict_entry_reads_values_and_skips_comments() {
        let t = "model A; // x\nsmoothingLength   0.006;   // b\n// smoothingSteps 3;\n";
        assert_eq!(dict_entry(t, "smoothingLength").as_deref(), Some("0.006"));
        assert_eq!(dict_entry(t, "smoothingSteps"), None);
    }
}
