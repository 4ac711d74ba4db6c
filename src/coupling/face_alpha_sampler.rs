//! Fluid velocity for the drag that sees a cell's own voidage: U_c abar_c / alpha_c.
//!
//! The fluid's continuity and pressure work with face values alpha_f = linear interpolation of
//! the two cells. A voidage that alternates from one cell to the next (dense, loose, dense...)
//! gives every face the same alpha_f, so the pressure, the face fluxes and the cell velocity U_c
//! do not see it: a dense cell gets no faster interstitial flow, its particles no more drag than
//! a loose cell's, and nothing undoes the alternation (cases/liquidBed, cells of 3 d, issue 16).
//! The volume flux through the cell is carried at its faces, abar_c U_c with abar_c the area
//! mean of the cell's face alphas; the interstitial velocity in the cell is that flux over the
//! cell's own alpha:
//!
//! ```text
//!   u_f,c = U_c abar_c / alpha_c,   abar_c = sum_f |S_f| alpha_f / sum_f |S_f|,
//!   alpha_f = (l_o alpha_c + l_c alpha_o) / (l_c + l_o)   (l: centre-to-face distances)
//! ```
//!
//! (alpha_f = alpha_c on boundary faces). On a uniform bed abar_c = alpha_c and nothing changes.
//! The drag's eps stays the cell's alpha; momentum is still exchanged as the particles' drag.
//!
//! Switch: `dragVelocityFromFaces on;` in `constant/couplingProperties`, used when the DEM's
//! forces have `"fluid_velocity": "interpolated"`.

use crate::coupling::forces::FluidSampler;
use crate::coupling::mesh::FluidMesh;
use crate::dem::particles::V3;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// Per cell: its faces' (other cell or none, weight of the other cell, area share).
pub struct FaceAlphaSampler {
    faces: Vec<Vec<(Option<u32>, f64, f64)>>,
    ratio: Vec<f64>,
    u_ptr: usize,
}

impl FaceAlphaSampler {
    /// The sampler the case asks for in `constant/couplingProperties`, or None (off).
    pub fn from_case(case_dir: &Path, mesh: &FluidMesh) -> Result<Option<FaceAlphaSampler>> {
        let path = case_dir.join("constant").join("couplingProperties");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let v = text
            .lines()
            .map(|l| l.split("//").next().unwrap_or(""))
            .find_map(|l| {
                let mut w = l.split_whitespace();
                (w.next() == Some("dragVelocityFromFaces"))
                    .then(|| w.next().unwrap_or("").trim_end_matches(';').to_string())
            });
        match v.as_deref() {
            None | Some("off") | Some("false") | Some("no") => return Ok(None),
            Some("on") | Some("true") | Some("yes") => {}
            Some(o) => bail!(
                "{}: dragVelocityFromFaces is `{o}`: expected on or off",
                path.display()
            ),
        }
        eprintln!(
            "coupled: drag velocity U_c abar_c / alpha_c (face alphas; {})",
            path.display()
        );
        let c = mesh.cell_centres();
        let fc = mesh.face_centres();
        let areas = mesh.face_areas();
        let faces = (0..mesh.n_cells())
            .map(|i| {
                let list: Vec<(Option<u32>, f64, f64)> = mesh
                    .cell_faces(i)
                    .iter()
                    .map(|&f| {
                        let f = f as usize;
                        let a = areas[f].norm();
                        match mesh.other_cell(f, i as u32) {
                            Some(o) => {
                                let lc = (fc[f] - c[i]).norm();
                                let lo = (fc[f] - c[o as usize]).norm();
                                (Some(o), lc / (lc + lo), a)
                            }
                            None => (None, 0.0, a),
                        }
                    })
                    .collect();
                let total: f64 = list.iter().map(|e| e.2).sum();
                list.into_iter()
                    .map(|(o, w, a)| (o, w, a / total))
                    .collect()
            })
            .collect();
        Ok(Some(FaceAlphaSampler {
            faces,
            ratio: Vec::new(),
            u_ptr: 0,
        }))
    }

    /// abar_c / alpha_c of every cell for this exchange's `alpha`; `u` the cell velocities.
    pub fn compute(&mut self, alpha: &[f64], u: &[V3]) {
        self.ratio.clear();
        self.ratio
            .extend(self.faces.iter().enumerate().map(|(i, list)| {
                let abar: f64 = list
                    .iter()
                    .map(|&(o, w, s)| match o {
                        Some(o) => s * ((1.0 - w) * alpha[i] + w * alpha[o as usize]),
                        None => s * alpha[i],
                    })
                    .sum();
                abar / alpha[i]
            }));
        self.u_ptr = u.as_ptr() as usize;
    }
}

impl FluidSampler for FaceAlphaSampler {
    fn vector(&self, _particle: usize, cell: usize, field: &[V3]) -> V3 {
        if field.as_ptr() as usize == self.u_ptr {
            field[cell] * self.ratio[cell]
        } else {
            field[cell]
        }
    }
    fn scalar(&self, _particle: usize, cell: usize, field: &[f64]) -> f64 {
        field[cell]
    }
}
