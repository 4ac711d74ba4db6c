//! The foamdem handshake over the intercommunicator: OpenFOAM's hello (version, mesh, rank
//! layout, coupling interval, model) checked against the DEM side, the mesh assembled in the
//! global numbering. Split from the link's module; the exchange stays in `mod.rs`.
//!
//! May import: mpi, the coupling's mesh and dictionary readers.

use super::*;

impl Link {
    /// The foamdem handshake over the intercommunicator.
    pub(super) fn hello(
        local: &SimpleCommunicator,
        inter: &InterCommunicator,
        dem: &DemSide,
    ) -> Result<(Handshake, FluidMesh)> {
        if local.size() != 1 {
            bail!(
                "{} DEM ranks: the link serves one DEM rank for now; launch `-np 1 foamdem run`",
                local.size()
            );
        }
        let n_ranks = inter.remote_size() as usize;
        let (limit, source) = (dem.timeouts.start, dem.timeouts.source);
        let late = |msg: String| move |w: Duration| waiting_for(&msg, w, limit, source);

        // Hellos from every OpenFOAM rank, in rank order.
        let mut rank_offsets = vec![0usize];
        let mut of_version = 0i64;
        let mut first: Option<([i64; HELLO_INT_LEN], [f64; HELLO_REAL_LEN])> = None;
        for r in 0..n_ranks {
            let mut hi = [0i64; HELLO_INT_LEN];
            let mut hr = [0f64; HELLO_REAL_LEN];
            // OpenFOAM sends it once it has read its mesh and fields
            let mut req = unsafe { ffi::RSMPI_REQUEST_NULL };
            unsafe {
                ffi::MPI_Irecv(
                    hi.as_mut_ptr() as *mut std::ffi::c_void,
                    HELLO_INT_LEN as i32,
                    ffi::RSMPI_INT64_T,
                    r as i32,
                    TAG_HELLO_INT,
                    inter.as_raw(),
                    &mut req,
                )
            };
            poll(&mut req, limit, &late(format!("the hello (tag {TAG_HELLO_INT}) of OpenFOAM rank {r}, sent once it has read its mesh")));
            if hi[0] != MAGIC {
                bail!("OpenFOAM rank {r} did not send the foamdem hello (is it demPimpleFoam with the foamdemCoupling function object?)");
            }
            // Before any message whose layout another version may change.
            of_version = hi[1];
            if of_version != dem.protocol_version {
                bail!(
                    "protocol version mismatch: OpenFOAM side speaks {of_version}, DEM side {}; \
                     rebuild both from the same checkout (of-coupling/Allwmake, cargo build)",
                    dem.protocol_version
                );
            }
            recv_f64(
                inter,
                r,
                TAG_HELLO_REAL,
                &mut hr[..],
                limit,
                &late(format!(
                    "the hello (tag {TAG_HELLO_REAL}) of OpenFOAM rank {r}"
                )),
            );
            if hi[2] != r as i64 || hi[3] != n_ranks as i64 {
                bail!(
                    "OpenFOAM rank {r} calls itself rank {} of {}, the intercommunicator has {n_ranks} ranks",
                    hi[2],
                    hi[3]
                );
            }
            let n = usize::try_from(hi[4])
                .map_err(|_| anyhow!("OpenFOAM rank {r} reports {} cells", hi[4]))?;
            rank_offsets.push(rank_offsets[r] + n);
            match &first {
                None => first = Some((hi, hr)),
                Some((h0, r0)) => {
                    if h0[5..] != hi[5..] || r0[..3] != hr[..3] {
                        bail!("OpenFOAM ranks 0 and {r} disagree on the coupling settings");
                    }
                }
            }
        }
        let (hi, hr) = first.ok_or_else(|| anyhow!("no OpenFOAM ranks"))?;
        let case_path = {
            let p = inter.process_at_rank(0);
            let st = p.probe_with_tag(TAG_CASE_PATH);
            let mut bytes = vec![0u8; st.count(u8::equivalent_datatype()) as usize];
            p.receive_into_with_tag(&mut bytes[..], TAG_CASE_PATH);
            PathBuf::from(String::from_utf8_lossy(&bytes).into_owned())
        };
        let n_cells = *rank_offsets.last().unwrap();
        let mut centres = Vec::with_capacity(n_cells);
        let mut volumes = Vec::with_capacity(n_cells);
        for r in 0..n_ranks {
            let n = rank_offsets[r + 1] - rank_offsets[r];
            let mut g = vec![0f64; 4 * n];
            let got = recv_f64(
                inter,
                r,
                TAG_CELL_GEOMETRY,
                &mut g[..],
                limit,
                &late(format!(
                    "the cell geometry (tag {TAG_CELL_GEOMETRY}) of OpenFOAM rank {r}"
                )),
            );
            if got != 4 * n {
                bail!("OpenFOAM rank {r} sent cell geometry for the wrong number of cells");
            }
            for c in g.chunks_exact(4) {
                centres.push([c[0], c[1], c[2]]);
                volumes.push(c[3]);
            }
        }

        let checked = Self::check(
            dem,
            of_version,
            &hi,
            &hr,
            &case_path,
            &rank_offsets,
            &centres,
        );
        let status = if checked.is_ok() {
            STATUS_OK
        } else {
            STATUS_REJECTED
        };
        let dem_model = match dem.model {
            Some(PressureModel::A) => MODEL_A,
            Some(PressureModel::B) => MODEL_B,
            None => MODEL_UNCHECKED,
        };
        let reply: [i64; HELLO_REPLY_LEN] = [
            MAGIC,
            dem.protocol_version,
            status,
            local.size() as i64,
            dem_model,
            if dem.dust { REPLY_FLAG_DUST } else { 0 },
        ];
        for r in 0..n_ranks {
            send_raw(
                inter,
                r,
                TAG_HELLO_REPLY,
                &reply[..],
                unsafe { ffi::RSMPI_INT64_T },
                limit,
                &late(format!(
                    "OpenFOAM rank {r} to take the handshake reply (tag {TAG_HELLO_REPLY})"
                )),
            );
        }
        if checked.is_err() {
            // OpenFOAM prints its side of a refusal (a model mismatch) on the reply: give it a
            // moment before the caller aborts the job
            std::thread::sleep(Duration::from_secs(1));
        }
        let (mesh, dem_steps) = checked?;

        let handshake = Handshake {
            case: case_path,
            n_of_ranks: n_ranks,
            rank_offsets,
            fluid_dt: hr[0],
            coupling_time: hr[1],
            fluid_steps_per_coupling: hi[5] as usize,
            dem_steps_per_coupling: dem_steps,
            rho: hr[2],
            start_time: hr[3],
            end_time: hr[7],
            gravity: [hr[4], hr[5], hr[6]],
            model: if hi[6] == MODEL_A {
                PressureModel::A
            } else {
                PressureModel::B
            },
            ddt_alpha: hi[7] & FLAG_DDT_ALPHA != 0,
            explicit_source: hi[7] & FLAG_EXPLICIT_SOURCE != 0,
            resolved: hi[7] & FLAG_RESOLVED != 0,
            centres,
            volumes,
        };
        Ok((handshake, mesh))
    }

    /// The DEM side's checks of OpenFOAM's hello; returns the mesh and DEM steps per coupling.
    fn check(
        dem: &DemSide,
        of_version: i64,
        hi: &[i64; HELLO_INT_LEN],
        hr: &[f64; HELLO_REAL_LEN],
        of_case: &Path,
        rank_offsets: &[usize],
        of_centres: &[[f64; 3]],
    ) -> Result<(FluidMesh, usize)> {
        debug_assert_eq!(of_version, dem.protocol_version, "checked on receipt");
        let same_case = match (of_case.canonicalize(), dem.case.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        if !same_case {
            bail!(
                "OpenFOAM runs case {} but the DEM was started for {}; start both from the \
                 case folder",
                of_case.display(),
                dem.case.display()
            );
        }
        if let Some(m) = dem.model {
            let of = match hi[6] {
                MODEL_A => "A",
                MODEL_B => "B",
                _ => "unknown",
            };
            let mine = match m {
                PressureModel::A => "A",
                PressureModel::B => "B",
            };
            if of != mine {
                bail!(
                    "model type mismatch: OpenFOAM's {} has `model {of};` but the DEM's {} has \
                     `coupling.forces.model_type` \"{mine}\": both sides must use the same \
                     formulation (A: the fluid carries -alpha grad p and the particles get the \
                     pressure-gradient force; B: the fluid carries -grad p), else the pressure \
                     gradient is counted twice or not at all",
                    of_case
                        .join("constant")
                        .join("couplingProperties")
                        .display(),
                    dem.input.display()
                );
            }
        }
        if let Some(mine) = dem.resolved {
            let of = hi[7] & FLAG_RESOLVED != 0;
            if of != mine {
                let name = |r: bool| if r { "resolved" } else { "unresolved" };
                bail!(
                    "coupling mode mismatch: OpenFOAM's {} has `mode {};` but the DEM's {} has \
                     `coupling.mode` \"{}\": both sides must use the same mode (resolved: \
                     demIBFoam imposes the particles' velocity in the cells they cover; \
                     unresolved: demPimpleFoam solves the volume-averaged equations)",
                    of_case
                        .join("constant")
                        .join("couplingProperties")
                        .display(),
                    name(of),
                    dem.input.display(),
                    name(mine)
                );
            }
        }
        let (fluid_dt, coupling_time) = (hr[0], hr[1]);
        let rel = (coupling_time - dem.coupling_time).abs() / coupling_time.abs().max(1e-300);
        if !(rel <= 1e-9) {
            bail!(
                "coupling interval mismatch: OpenFOAM couplingTime {coupling_time} s \
                 (constant/couplingProperties, {} fluid steps of {fluid_dt} s), DEM coupling \
                 time {} s",
                hi[5],
                dem.coupling_time
            );
        }
        let dem_steps = whole_ratio(coupling_time, dem.dem_dt).ok_or_else(|| {
            anyhow!(
                "DEM time step {} s does not divide the coupling time {coupling_time} s \
                 (ratio {}); choose dt = coupling time / N",
                dem.dem_dt,
                coupling_time / dem.dem_dt
            )
        })?;
        if let Some((now, end)) = dem.span {
            crate::coupling::case_check::compare_spans(
                hr[3],
                hr[7],
                &of_case.join("system").join("controlDict"),
                now,
                end,
                &dem.input,
                dem.dem_dt,
            )?;
        }
        let n_ranks = rank_offsets.len() - 1;
        // `mpirun -np N demPimpleFoam` without -parallel: N serial copies of the whole mesh
        if n_ranks > 1
            && rank_offsets
                .windows(2)
                .all(|w| w[1] - w[0] == rank_offsets[1])
        {
            if let Ok(serial) = FluidMesh::read_serial(&dem.case) {
                if serial.n_cells() == rank_offsets[1] {
                    bail!(
                        "{n_ranks} OpenFOAM processes each run the whole mesh ({} cells): \
                         they were started without -parallel; launch \
                         `mpirun -np {n_ranks} demPimpleFoam -parallel : -np 1 foamdem run` \
                         (after decomposePar), or `-np 1 demPimpleFoam` for a serial fluid side",
                        rank_offsets[1]
                    );
                }
            }
        }
        let mesh = if n_ranks == 1 {
            FluidMesh::read_serial(&dem.case)
        } else {
            FluidMesh::read_decomposed(&dem.case, n_ranks)
        }
        .with_context(|| {
            format!("the DEM side reads the mesh of the case OpenFOAM runs on {n_ranks} rank(s)")
        })?;
        if mesh.rank_offsets() != rank_offsets {
            bail!(
                "cells per rank differ: OpenFOAM has offsets {rank_offsets:?}, the mesh read \
                 from {} has {:?} (a decomposed fluid side needs `demPimpleFoam -parallel` and \
                 processor folders from the same decomposePar as the mesh)",
                dem.case.display(),
                mesh.rank_offsets()
            );
        }
        // Same numbering: OpenFOAM's centres must be the mesh's, cell by cell.
        let size = (mesh.bounds().max - mesh.bounds().min).norm().max(1e-300);
        for (g, (a, b)) in of_centres.iter().zip(mesh.cell_centres()).enumerate() {
            let d = ((a[0] - b.x).powi(2) + (a[1] - b.y).powi(2) + (a[2] - b.z).powi(2)).sqrt();
            if d > 1e-9 * size {
                bail!(
                    "cell {g}: OpenFOAM's centre {a:?} differs from the mesh read by the DEM \
                     ({:?}); the cell numbering contract is broken",
                    [b.x, b.y, b.z]
                );
            }
        }
        Ok((mesh, dem_steps))
    }
}
